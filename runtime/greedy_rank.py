"""Priority rules of the constructive planner: which candidate step to take next.

A rule maps a candidate (runtime.greedy_steps.Option) and a `Look` at the
plan so far to a sort key; lower comes first. Every rule ranks last the steps
that destroy a fact a waiting step needs now (runtime.greedy_deadends), and
every rule delays a step that only positions a robot for a later step of a
Split-Join whose other branch ends much later ("just in time": a tray robot
that drives to the bar long before the arm robot picks there stands idle, and
must not leave). Rules are registered in RULES and tried in that order.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from compiler import model as m
from compiler.world import AT
from runtime.greedy_deadends import clobbers, needed_now, perform_atoms
from runtime.greedy_steps import Option
from runtime.program import Program
from runtime.timeline import Timeline, step_env


@dataclass(frozen=True)
class Joins:
    """Static facts about Split-Joins: whose child each construct is, which Performs position a robot."""

    parent: dict[str, str]  # construct URI -> URI of the Split-Join it is a direct child of
    positioning: frozenset[str]  # Performs that drive a robot where a later step of the body needs it

    def get(self, uri: str) -> str | None:
        return self.parent.get(uri)

    def __contains__(self, uri: str) -> bool:
        return uri in self.parent


def _drives_to(model: m.ProcessModel, p: m.Perform) -> tuple[m.Term, m.Term] | None:
    """The (robot, target) terms of a travelling atomic Perform."""
    proc = model.processes.get(p.process)
    if not isinstance(proc, m.AtomicProcess) or proc.agent is None or proc.duration.travel_to is None:
        return None
    args = dict(p.args)
    return args.get(proc.agent), args.get(proc.duration.travel_to)  # type: ignore[return-value]


def _positioning(model: m.ProcessModel, body: m.Construct) -> set[str]:
    performs = [c for c in m.walk(body) if isinstance(c, m.Perform)]
    needs = {(p.uri, a.args) for p in performs for a in _atoms(model, p) if a.predicate == AT}
    return {p.uri for p in performs if (d := _drives_to(model, p)) is not None
            and any(args == d and uri != p.uri for uri, args in needs)}


def _atoms(model: m.ProcessModel, p: m.Perform) -> list[m.Atom]:
    proc = model.processes.get(p.process)
    return perform_atoms(proc, p, {}) if isinstance(proc, m.AtomicProcess) else []


def join_facts(model: m.ProcessModel) -> Joins:
    """The Split-Join facts of every composite body of the model."""
    parent: dict[str, str] = {}
    positioning: set[str] = set()
    for proc in model.composite:
        if proc.body is None:
            continue
        positioning |= _positioning(model, proc.body)
        for c in m.walk(proc.body):
            if isinstance(c, m.SplitJoin):
                parent.update({child.uri: c.uri for child in c.children})
    return Joins(parent, frozenset(positioning))


def _vars(p: m.Perform) -> set[m.Var]:
    return {t for _, t in p.args if isinstance(t, m.Var)}


@dataclass
class Look:
    """What rules see besides the option: the plan so far and all options of this step."""

    model: m.ProcessModel
    program: Program
    timeline: Timeline
    found: list[Option]
    joins: Joins
    robot_rank: dict[str, int] = field(init=False)
    best_end: dict[tuple[int, m.Perform], int] = field(default_factory=dict)
    _bound: dict[int, set[m.Var]] = field(default_factory=dict)
    _needed: dict[tuple[int, int], list[tuple[m.Perform, m.Atom]]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.robot_rank = {uri: i for i, uri in enumerate(self.model.world.robots)}
        for o in self.found:
            key = (id(o.config), o.waiting.perform)
            self.best_end[key] = min(self.best_end.get(key, o.step.end), o.step.end)

    def partners_end(self, o: Option) -> int:
        """The earliest end of the other branches of the option's Split-Join (same instance), or 0."""
        join = self.joins.get(o.waiting.perform.uri)
        mine = _vars(o.waiting.perform)
        ends = [end for (cfg, p), end in self.best_end.items()
                if cfg == id(o.config) and p != o.waiting.perform and join is not None
                and self.joins.get(p.uri) == join and _vars(p) & mine]
        return max(ends, default=0)

    def wait(self, o: Option) -> int:
        """Ticks the option's robot would stand waiting for its Split-Join partners."""
        if o.waiting.perform.uri not in self.joins:
            return 0
        slack = self.partners_end(o) - o.step.end
        return slack if slack > 0 and o.waiting.perform.uri in self.joins.positioning else 0

    def continues(self, o: Option) -> bool:
        """Whether the option's Perform belongs to a part already begun (a variable of it is bound)."""
        env = o.config[1]
        return any(isinstance(t, m.Var) and t in self.bound(env) for _, t in o.waiting.perform.args)

    def bound(self, env: frozenset) -> set[m.Var]:
        key = id(env)
        if key not in self._bound:
            self._bound[key] = {v for v, _ in env}
        return self._bound[key]

    def clobbers(self, o: Option) -> bool:
        """Whether the option destroys a fact another must-run step needs now (runtime.greedy_deadends)."""
        proc = self.model.processes[o.step.process]
        if not isinstance(proc, m.AtomicProcess):
            return False
        key = (id(o.config), o.step.start)
        if key not in self._needed:
            self._needed[key] = needed_now(self.model, o.config[0], dict(o.config[1]),
                                           self.timeline.state_at(o.step.start))
        return clobbers(proc, step_env(proc, o.step), o.step.robot, o.waiting.perform, self._needed[key])


def _resolved(term: m.Term, env: dict[m.Var, m.Const]) -> m.Term:
    return env.get(term, term) if isinstance(term, m.Var) else term


Rule = Callable[[Option, Look], tuple]


def _tail(o: Option, look: Look) -> tuple:
    """A deterministic tie-break: robot order, process, arguments."""
    return (look.robot_rank.get(o.step.robot or "", -1), o.step.process, repr(o.step.args))


def earliest_start(o: Option, look: Look) -> tuple:
    """Non-delay scheduling: the step that can start first, then the one that ends first."""
    return (o.step.start + look.wait(o), not look.continues(o), o.step.end) + _tail(o, look)


def earliest_finish(o: Option, look: Look) -> tuple:
    """The step that ends first."""
    return (o.step.end + look.wait(o), not look.continues(o), o.step.start) + _tail(o, look)


RULES: dict[str, Rule] = {
    "earliest-start": earliest_start,
    "earliest-finish": earliest_finish,
}


def rank(found: list[Option], program: Program, timeline: Timeline, rule: Rule,
         model: m.ProcessModel, joins: Joins) -> list[Option]:
    """The options best first under `rule`, steps that clobber a waiting step's needs last."""
    look = Look(model, program, timeline, found, joins)
    return sorted(found, key=lambda o: (look.clobbers(o), rule(o, look)))
