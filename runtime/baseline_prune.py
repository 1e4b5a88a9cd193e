"""Sound prunes for the baseline search: configurations that can never finish.

A configuration of the interpreter is dead when a step it must still take,
with the bindings made so far,
- is bound to a robot that lacks the step's capability (in the party, a
  PlaceOnTray whose carrier is an arm robot commits the later Deliver to a
  robot without a tray), or
- needs static facts that do not hold (facts no process changes: a PickUp of a
  water can for a guest who ordered cola fails the later Deliver's `ofKind`).
Without these checks the depth-first search explores every ordering of the
steps in between before it backtracks past the binding.
(runtime.deadends' delete-relaxed test was tried per node as well: on the
party it cost four nodes in five and still found no plan for four guests.)

Must-run steps are the atomic Performs already entered (or directly inside an
entered Sequence, Split-Join, Split or Any-Order); Choice, If-Then-Else and
loops not entered yet are skipped, so the check never drops a live configuration.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from compiler.world import AT
from runtime import program as pg
from runtime.timeline import State

Env = dict[m.Var, m.Const]


def _static_musts(c: m.Construct | None, model: m.ProcessModel) -> Iterator[m.Perform]:
    """Atomic Performs a construct not entered yet runs whatever it chooses (a safe subset)."""
    if isinstance(c, m.Perform):
        if isinstance(model.processes.get(c.process), m.AtomicProcess):
            yield c
    elif isinstance(c, (m.Sequence, m.SplitJoin, m.Split, m.AnyOrder)):
        for child in c.children:
            yield from _static_musts(child, model)


def must_performs(node: pg.Node, model: m.ProcessModel) -> Iterator[m.Perform]:
    """Atomic Performs the configuration's node must still execute."""
    return (p for p, _ in timed_musts(node, model))


def timed_musts(node: pg.Node, model: m.ProcessModel) -> Iterator[tuple[m.Perform, int]]:
    """(atomic Perform, earliest start) pairs the node must still run, as far as known now."""
    if isinstance(node, pg.Waiting):
        yield node.perform, node.ready.t
    elif isinstance(node, pg.Pending):
        yield from ((p, node.ready.t) for p in _static_musts(node.construct, model))
    elif isinstance(node, pg.Seq):
        for part in (node.current, *node.detached):
            yield from timed_musts(part, model)
        yield from ((p, 0) for c, _ in node.rest for p in _static_musts(c, model))
    elif isinstance(node, pg.Par):
        for branch in node.branches:
            yield from timed_musts(branch, model)
    elif isinstance(node, pg.AnyOrd):
        if node.current is not None:
            yield from timed_musts(node.current, model)
        yield from ((p, 0) for c in node.pending for p in _static_musts(c, model))
    elif isinstance(node, pg.Guard):  # the reading chose this part: its body must run
        yield from timed_musts(node.body, model)


def static_predicates(model: m.ProcessModel) -> frozenset[str]:
    """Predicates no step changes: what holds of them now holds for ever."""
    changed = {e.atom.predicate for p in model.atomic for r in p.results for e in r.effects}
    return frozenset(_predicates(model) - changed - {AT, m.FINISHED})


def _predicates(model: m.ProcessModel) -> set[str]:
    return {a.predicate for p in model.atomic for a in _positive_atoms(p.preconditions)}


def _positive_atoms(cond: m.Condition) -> Iterator[m.Atom]:
    """The atoms of the top-level conjunction (negations and disjunctions are left out)."""
    if isinstance(cond, m.Atom):
        yield cond
    elif isinstance(cond, m.And):
        for c in cond.args:
            yield from _positive_atoms(c)


@dataclass
class Pruner:
    """Drops dead configurations of one model's programs."""

    model: m.ProcessModel
    statics: frozenset[str] = field(init=False)
    needs: dict[str, m.Condition] = field(init=False)  # process URI -> its static preconditions
    state: State = field(init=False)  # the static facts (the world's; they never change)
    verdicts: dict[tuple, bool] = field(init=False, default_factory=dict)  # dead(), by its inputs

    def __post_init__(self) -> None:
        self.statics = static_predicates(self.model)
        self.needs = {p.uri: m.And(tuple(a for a in _positive_atoms(p.preconditions)
                                         if a.predicate in self.statics)) for p in self.model.atomic}
        self.state = State(frozenset(self.model.world.facts), self.model.world)

    def dead(self, p: m.Perform, env: Env) -> bool:
        """Whether this must-run Perform can never start under `env` (asked once per process and values)."""
        key = (p.process, tuple((uri, env.get(t) if isinstance(t, m.Var) else t) for uri, t in p.args))
        verdict = self.verdicts.get(key)
        if verdict is None:
            verdict = self.verdicts[key] = self._dead(p, env)
        return verdict

    def _dead(self, p: m.Perform, env: Env) -> bool:
        if incapable(p, env, self.model):
            return True
        need = self.needs.get(p.process, m.TRUE)
        return need != m.TRUE and not self.state.holds(need, _param_env(p, env, self.model))

    def live(self, program: pg.Program) -> pg.Program:
        """The program without its dead configurations (possibly none left)."""
        keep = tuple(c for c in program.configs if not self._doomed(c))
        return program if len(keep) == len(program.configs) else replace(program, configs=keep)

    def _doomed(self, config: pg.Config) -> bool:
        """Whether some Perform the configuration must run is dead (its bindings' shared dict view)."""
        node, env = config
        bound = pg.as_dict(env)
        return any(self.dead(p, bound) for p in must_performs(node, self.model))


def _param_env(p: m.Perform, env: Env, model: m.ProcessModel) -> Env:
    """The performed process's parameter variables bound to the values known so far."""
    proc = model.processes[p.process]
    out: Env = {}
    for uri, term in p.args:
        value = env.get(term) if isinstance(term, m.Var) else term
        if value is not None:
            out[proc.parameter(uri).var] = value
    return out


def incapable(p: m.Perform, env: Env, model: m.ProcessModel) -> bool:
    """Whether the Perform's robot is already fixed to one that lacks a required capability."""
    proc = model.processes[p.process]
    if not isinstance(proc, m.AtomicProcess) or proc.agent is None:
        return False
    term = dict(p.args).get(proc.agent)
    value = env.get(term) if isinstance(term, m.Var) else term
    if value is None:
        return False
    robot = model.world.robots.get(str(value.value))
    return robot is None or not all(robot.has_capability(c) for c in proc.requires)


def live_configs(program: pg.Program) -> pg.Program:
    """The program without its dead configurations (a one-off Pruner)."""
    return Pruner(program.model).live(program)
