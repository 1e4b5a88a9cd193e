"""Priority rules of the constructive planner: which candidate step to take next.

A rule is a tuple of feature names; an option's sort key is the tuple of those
features (lower first), then a deterministic tie-break. Features look at the
option and at a `Look` over the plan so far:
- start / end: when the step can start and end, each plus the "just in time"
  delay of a step that only positions its robot for a Split-Join partner
  that ends much later (a tray robot that reaches the bar long before the arm
  robot picks there would stand idle and must not leave);
- fresh: the step begins a part nothing of which has run yet (continuing a
  begun part first keeps robots from waiting on each other);
- leads: the step would begin its part by positioning a robot for a partner
  (a tray robot choosing the storage place before any arm robot has picked
  there commits it to a place and a wait); the partner should lead;
- follow: the work the step's own robot owes the same body afterwards (a
  PickUp read as ServeByTray leaves the arm robot less than as ServeByArm);
- end-shared: the end, plus the step's length when it takes the robot with
  the most work no other can do although another could do it (the one arm
  robot should not take orders that the tray robot can take);
- balance: a weighted sum of the end, the idle time the step forces on other
  robots (more for robots with scarce work), the follow-up work, and the
  step's length when a robot with less scarce work could do it
  (runtime.greedy_rank_blend); balance-open also delays steps that open a
  new part, balance-tail takes steps with much work behind them first
  (runtime.greedy_rank_tail), balance-free spares only steps whose robot
  the part has not fixed yet (a robot that found a guest asks the order
  before it opens more), balance-near charges the drive beyond the nearest
  robot's (big maps): each wins on some instance, so passes differ.
Steps that destroy a fact a waiting step needs now (runtime.greedy_deadends)
are flagged; the search skips or postpones them. Rules are registered in RULES;
ORDER is the pass order measured best (runtime.greedy runs passes in turn).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

from compiler import model as m
from runtime.greedy_deadends import clobbers, needed_now
from runtime.greedy_musts import Musts
from runtime.greedy_rank_blend import Blend
from runtime.greedy_rank_load import Loads, loads_of
from runtime.greedy_rank_tail import tails_of
from runtime.greedy_static import Statics
from runtime.greedy_steps import Option
from runtime.timeline import Timeline, step_env


@dataclass
class Look:
    """What features see besides the option: the plan so far and all options of this step."""

    model: m.ProcessModel
    timeline: Timeline
    found: list[Option]
    statics: Statics
    musts: Musts
    robot_rank: dict[str, int] = field(init=False)
    by_perform: dict[tuple[int, m.Perform], list[Option]] = field(default_factory=dict)
    _bound: dict[int, set[m.Var]] = field(default_factory=dict)
    _values: dict[int, dict[m.Var, m.Const]] = field(default_factory=dict)
    _needed: dict[tuple[int, int], list[tuple[m.Perform, m.Atom]]] = field(default_factory=dict)
    by_join: dict[tuple[int, str], list[m.Perform]] = field(default_factory=dict)
    _partners: dict[tuple, tuple[tuple[m.Var, ...], dict[tuple, int], int]] = field(default_factory=dict)
    _wait: dict[int, int] = field(default_factory=dict)
    loads: Loads = field(init=False)
    tails: dict[str, int] = field(init=False)  # Perform URI -> ticks behind it (runtime.greedy_rank_tail)
    _firsts: dict[str, int] | None = None  # robot -> earliest start of any of its options
    _nearest: dict[tuple[int, m.Perform], int] = field(default_factory=dict)  # shortest drive per Perform

    def __post_init__(self) -> None:
        self.loads = loads_of(self.model)
        self.tails = tails_of(self.model)
        self.robot_rank = {uri: i for i, uri in enumerate(self.model.world.robots)}
        for o in self.found:
            self.by_perform.setdefault((id(o.config), o.waiting.perform), []).append(o)
        for cfg, p in self.by_perform:
            join = self.statics.join_of(p.uri)
            if join is not None:
                self.by_join.setdefault((cfg, join), []).append(p)

    def values(self, o: Option) -> dict[m.Var, m.Const]:
        """The values the option gives its Perform's variables (computed once per option)."""
        if id(o) not in self._values:
            args = dict(o.step.args)
            self._values[id(o)] = {t: args[u] for u, t in o.waiting.perform.args
                                   if isinstance(t, m.Var) and u in args}
        return self._values[id(o)]

    def partners_end(self, o: Option) -> int:
        """When the option's Split-Join partners (same instance) can end at the earliest, given its values."""
        join = self.statics.join_of(o.waiting.perform.uri)
        mine, latest = self.values(o), 0
        for p in self.by_join.get((id(o.config), join), ()):
            if p == o.waiting.perform:
                continue
            shared, ends, worst = self.partner_ends(o, p)
            if shared:  # else a partner of another instance
                latest = max(latest, ends.get(tuple(mine.get(v) for v in shared), worst))
        return latest

    def partner_ends(self, o: Option, p: m.Perform) -> tuple[tuple[m.Var, ...], dict[tuple, int], int]:
        """The variables shared with partner `p`, p's earliest end per their values, and p's latest end."""
        key = (id(o.config), o.waiting.perform, p)
        if key not in self._partners:
            group = self.by_perform[(id(o.config), p)]
            shared = tuple(sorted(set(self.values(o)) & set(self.values(group[0])), key=lambda v: v.id))
            ends: dict[tuple, int] = {}
            for x in group:
                k = tuple(self.values(x).get(v) for v in shared)
                ends[k] = min(ends.get(k, x.step.end), x.step.end)
            self._partners[key] = (shared, ends, max(x.step.end for x in group))
        return self._partners[key]

    def wait(self, o: Option) -> int:
        """Ticks the option's robot would stand waiting for its Split-Join partners (computed once)."""
        if o.waiting.perform.uri not in self.statics.positioning:
            return 0
        if id(o) not in self._wait:
            self._wait[id(o)] = max(0, self.partners_end(o) - o.step.end)
        return self._wait[id(o)]

    def bound(self, o: Option) -> set[m.Var]:
        """The variables the option's configuration has bound (computed once per configuration)."""
        env = o.config[1]
        if id(env) not in self._bound:
            self._bound[id(env)] = {v for v, _ in env}
        return self._bound[id(env)]

    def fresh(self, o: Option) -> bool:
        """Whether nothing of the option's part has run yet (no variable of its Perform is bound)."""
        bound = self.bound(o)
        return not any(isinstance(t, m.Var) and t in bound for _, t in o.waiting.perform.args)

    def excess(self, o: Option) -> int:
        """Ticks the option drives beyond the shortest drive of any option of the same Perform."""
        key = (id(o.config), o.waiting.perform)
        if key not in self._nearest:
            self._nearest[key] = min(self.drive(x) for x in self.by_perform[key])
        return self.drive(o) - self._nearest[key]

    def drive(self, o: Option) -> int:
        """Ticks of the option's step spent driving (its length beyond the process's fixed time)."""
        proc = self.model.processes[o.step.process]
        return o.step.duration - proc.duration.ticks if isinstance(proc, m.AtomicProcess) else 0

    def hogs(self, o: Option) -> int:
        """The step's ticks if it takes the robot with the most work no other can do, and another could."""
        ex = self.statics.exclusive
        robot = o.step.robot
        if robot is None or ex.get(robot, 0) < max(ex.values(), default=0) or ex.get(robot, 0) == 0:
            return 0
        proc = self.model.processes[o.step.process]
        needs = proc.requires  # type: ignore[union-attr]
        others = [r for r in self.model.world.robots.values()
                  if ex.get(r.uri, 0) < ex[robot] and all(r.has_capability(c) for c in needs)]
        return o.step.duration if others else 0

    def idle(self, o: Option, scarce: bool = False) -> float:
        """Ticks other robots lose if the step raises the start floor past their earliest option.

        With `scarce`, each robot's loss is weighted by its share of scarce work
        over the largest share (runtime.greedy_rank_load).
        """
        start = o.step.start
        lost = ((r, start - t) for r, t in self.firsts().items() if r != o.step.robot and t < start)
        return sum(ticks * (self.loads.weight(r) if scarce else 1.0) for r, ticks in lost)

    def firsts(self) -> dict[str, int]:
        """Per robot: the earliest start of any of its options (computed once)."""
        if self._firsts is None:
            self._firsts = {}
            for x in self.found:
                robot, start = x.step.robot, x.step.start
                if robot is not None:
                    self._firsts[robot] = min(self._firsts.get(robot, start), start)
        return self._firsts

    def spare(self, o: Option, free_only: bool = False) -> int:
        """The step's ticks if a robot with less scarce work could do it (runtime.greedy_rank_load).

        With `free_only`, nothing when the part already fixed the step's robot (no other robot may do it).
        """
        if free_only and self.bound_robot(o):
            return 0
        return o.step.duration if self.loads.spared(o.step.robot, o.step.process) else 0

    def bound_robot(self, o: Option) -> bool:
        """Whether the option's robot was fixed before it: a constant, or a variable its part has bound."""
        proc = self.model.processes[o.step.process]
        term = dict(o.waiting.perform.args).get(proc.agent) if isinstance(proc, m.AtomicProcess) else None
        return term in self.bound(o) if isinstance(term, m.Var) else term is not None

    def clobbers(self, o: Option) -> bool:
        """Whether the option destroys a fact another must-run step needs now (runtime.greedy_deadends)."""
        proc = self.model.processes[o.step.process]
        if not isinstance(proc, m.AtomicProcess):
            return False
        key = (id(o.config), o.step.start)
        if key not in self._needed:
            self._needed[key] = needed_now(self.musts, o.config[0], dict(o.config[1]),
                                           self.timeline.state_at(o.step.start))
        return clobbers(proc, step_env(proc, o.step), o.step.robot, o.waiting.perform, self._needed[key])


Feature = Callable[[Option, Look], float | bool]

# measured on the default party and generated 2x4 and 4x12 parties (runtime.greedy_rank_blend)
BALANCE = Blend(idle=0.5, idle_scarce=4.0, follow=1.0, spare=0.25)
OPENING, TAIL, FREE_SPARE, NEAR = 0.5, 0.5, 0.5, 0.5

FEATURES: dict[str, Feature] = {
    "leads": lambda o, look: o.waiting.perform.uri in look.statics.positioning and look.fresh(o),
    "start": lambda o, look: o.step.start + look.wait(o),
    "end": lambda o, look: o.step.end + look.wait(o),
    "end-shared": lambda o, look: o.step.end + look.wait(o) + look.hogs(o),
    "fresh": lambda o, look: look.fresh(o),
    "follow": lambda o, look: look.statics.follow.get(o.waiting.perform.uri, 0),
    "balance": BALANCE,
    "balance-open": replace(BALANCE, opening=OPENING),
    "balance-tail": replace(BALANCE, tail=TAIL),
    "balance-free": replace(BALANCE, spare=FREE_SPARE, free=True),
    "balance-near": replace(BALANCE, travel=NEAR),
}

RULES: dict[str, tuple[str, ...]] = {
    "balance": ("balance", "fresh", "start"),
    "balance-open": ("balance-open", "fresh", "start"),
    "balance-tail": ("balance-tail", "fresh", "start"),
    "balance-free": ("balance-free", "fresh", "start"),
    "balance-near": ("balance-near", "fresh", "start"),
    "start-follow": ("leads", "start", "fresh", "end", "follow"),
    "start": ("leads", "start", "fresh", "end"),
    "end-follow": ("leads", "end", "fresh", "follow", "start"),
    "end-any": ("end", "fresh", "start"),
    "end-shared": ("end-shared", "fresh", "start"),
    "start-follow-any": ("start", "fresh", "end", "follow"),
}

# (rule, strict) best first. Makespans (s) on the default party, generated parties 2x4, 4x12 and 8x30
# (seed 1) and the hospital: balance 155.7 / 179.1 / 293.1 / 442.5 / 199.9, balance-near the same but
# 304.8 on 4x12 and 422.4 on 8x30 (only its first plan is ready in a minute there), balance-tail
# 159.4 / 163.9 / 310.9 / - / 199.9, balance-open 148.7 / 177.6 / 299.5 / - / 206.2, balance-free
# 155.7 / 185.3 / 268.6 / 483.4 / 220.0; end-shared (first before) 209.8 / 199.2 / 425.5 / - / 215.5.
# start-follow-any wins a nested instance (depth 4, seed 1: 12.3 s, balance 18.0 s); end-shared won
# nothing measured but stays a fallback; the permissive pass last catches programs that must undo a need
ORDER: tuple[tuple[str, bool], ...] = (
    ("balance-near", True), ("balance-free", True), ("balance-tail", True), ("balance-open", True),
    ("start-follow-any", True),
    ("end-shared", True), ("start-follow-any", False),
)


def _tail(o: Option, look: Look) -> tuple:
    """A deterministic tie-break: robot order, process, arguments."""
    return (look.robot_rank.get(o.step.robot or "", -1), o.step.process, repr(o.step.args))


@dataclass(frozen=True)
class Ranked:
    """An option with its rank: whether it clobbers a waiting step's need, then the rule's key."""

    option: Option
    clobbers: bool


def rank(found: list[Option], timeline: Timeline, rule: tuple[str, ...], statics: Statics,
         musts: Musts) -> list[Ranked]:
    """The options best first under `rule`, clobbering ones last."""
    look = Look(musts.model, timeline, found, statics, musts)
    features = [FEATURES[name] for name in rule]

    def key(r: Ranked) -> tuple:
        return (r.clobbers, *(f(r.option, look) for f in features), *_tail(r.option, look))

    return sorted((Ranked(o, look.clobbers(o)) for o in found), key=key)
