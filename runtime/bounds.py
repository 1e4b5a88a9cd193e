"""A cheap makespan lower bound for a goal program, to report the gap of every plan.

Two bounds, the larger wins:
- chain: the earliest the program can end if every atomic step takes its
  fixed time, no step waits for a resource, and a step that drives to a
  location cannot end before the closest capable robot could have got there
  from its start (triangle inequality: earlier detours only add time);
- work: the fixed ticks of every unavoidable step needing hardware class C,
  shared among all hardware items of class C (robot bodies for steps with no
  requirement); the steps at one location, which serves one at a time,
  after the earliest arrival there; and, per robot, the steps only it can do
  that drive it or need it whole, which never overlap on that robot, plus
  the travel between the places those steps must take it to (a walk through
  them from the start is at least their minimum spanning tree). Of a Choice
  or If-Then-Else only the work every alternative needs counts.

Where a travel target may be: the one given, or the locations of its class
that a precondition such as at(?drink, ?loc) can ever pin it to (true at the
start, or added by some effect of the model).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from compiler import model as m
from compiler.world import AT


@dataclass(frozen=True)
class LowerBound:
    ticks: int
    chain: int
    work: int

    def gap(self, makespan: int) -> float:
        """Relative gap of a makespan to this bound (0.0 when the bound is met)."""
        return 0.0 if self.ticks <= 0 else (makespan - self.ticks) / self.ticks


def capable_robots(world: m.World, proc: m.AtomicProcess) -> list[m.Robot]:
    return [r for r in world.robots.values() if all(r.has_capability(c) for c in proc.requires)]


def _agents(world: m.World, proc: m.AtomicProcess, args: dict[str, m.Term]) -> list[m.Robot]:
    """Robots that can run a step: the bound agent if it is capable, else every capable robot."""
    capable = capable_robots(world, proc)
    bound = args.get(proc.agent) if proc.agent else None
    if isinstance(bound, m.Const):
        return [r for r in capable if r.uri == bound.value]
    return capable


def _conjuncts(c: m.Condition) -> list[m.Atom]:
    """The positive atoms a condition needs in every case (top-level conjunction)."""
    if isinstance(c, m.Atom):
        return [c]
    if isinstance(c, m.And):
        return [a for x in c.args for a in _conjuncts(x)]
    return []


def _initial_atoms(world: m.World) -> set[m.Atom]:
    located = [*world.robots.values(), *world.things.values()]
    where = {m.Atom(AT, (m.Const(x.uri), m.Const(x.location))) for x in located if x.location}
    return set(world.facts) | where


class _Places:
    """Which locations a travel target can stand for in a legal execution."""

    def __init__(self, model: m.ProcessModel):
        self.world = model.world
        self.initial = _initial_atoms(model.world)
        self.added = [e.atom for p in model.atomic for r in p.results for e in r.effects if e.positive]
        self._members: dict[str, frozenset[str]] = {}

    def members(self, cls: str) -> frozenset[str]:
        """URIs of the individuals of a class (cached: asked once per atom and step)."""
        if cls not in self._members:
            self._members[cls] = frozenset(i.uri for i in self.world.instances(cls))
        return self._members[cls]

    def of(self, proc: m.AtomicProcess, args: dict[str, m.Term]) -> list[str]:
        """Locations the step's target may be (its class, cut down by pinning preconditions)."""
        target_param = proc.duration.travel_to or ""
        target = args.get(target_param)
        places = set(_targets(self.world, target))
        if not isinstance(target, m.Var):
            return sorted(places)
        for atom in _conjuncts(proc.preconditions):
            slots = [i for i, a in enumerate(atom.args) if a == m.Var(target_param, a.type)]
            if len(slots) == 1:
                others = tuple(_bound(a, args) for a in atom.args)
                pinned = self._pinned(atom.predicate, others, slots[0])
                if pinned is not None:
                    places &= pinned
        return sorted(places)

    def _pinned(self, pred: str, others: tuple[m.Term, ...], slot: int) -> set[str] | None:
        """Values at `slot` that can make pred(others) true; None when anything can."""
        rest = [a for i, a in enumerate(others) if i != slot]
        if pred == m.FINISHED or (pred == AT and any(self._maybe_robot(a) for a in rest)):
            return None  # robots move by travel, not by effects
        out: set[str] = set()
        for atom in [*self.initial, *self.added]:
            if atom.predicate != pred or len(atom.args) != len(others):
                continue
            pairs = [(a, b) for i, (a, b) in enumerate(zip(atom.args, others, strict=True)) if i != slot]
            if all(self._unifies(a, b) for a, b in pairs):
                values = self._values(atom.args[slot])
                if values is None:
                    return None
                out |= values
        return out

    def _values(self, t: m.Term) -> set[str] | None:
        """What an effect's argument may be; None when its class names no individual (anything)."""
        if isinstance(t, m.Const):
            return {str(t.value)}
        return set(self.members(t.type)) or None

    def _maybe_robot(self, t: m.Term) -> bool:
        if isinstance(t, m.Const):
            return t.value in self.world.robots
        return any(t.type in r.types for r in self.world.robots.values()) or not self.members(t.type)

    def _unifies(self, fact: m.Term, wanted: m.Term) -> bool:
        """Whether one argument of a possible atom can equal one of the needed atom."""
        if isinstance(fact, m.Var):
            return True
        if isinstance(wanted, m.Const):
            return fact.value == wanted.value
        members = self.members(wanted.type)
        return not members or fact.value in members  # a class with no members: could be anything


def _bound(t: m.Term, args: dict[str, m.Term]) -> m.Term:
    return args.get(t.id, t) if isinstance(t, m.Var) else t


def _targets(world: m.World, target: m.Term | None) -> list[str]:
    """Locations a travel target may stand for: the one given, or every one of its class."""
    if isinstance(target, m.Const):
        return [str(target.value)] if target.value in world.locations else []
    if isinstance(target, m.Var):
        return [loc.uri for loc in world.locations.values() if target.type in loc.types]
    return []


def _release(world: m.World, robots: list[m.Robot], places: list[str]) -> int:
    """Earliest end of the drive of a step: the nearest capable robot's travel from its start."""
    times = [world.travel_ticks(r.uri, r.location, loc)
             for loc in places for r in robots if r.location in world.locations]
    return min(times, default=0)


def spanning_tree_ticks(world: m.World, robot: m.Robot, places: set[str]) -> int:
    """Weight of a minimum spanning tree over `places` in the robot's travel ticks (Prim)."""
    todo = sorted(places)
    if len(todo) < 2:
        return 0
    best = {p: world.travel_ticks(robot.uri, todo[0], p) for p in todo[1:]}
    total = 0
    while best:
        nxt = min(best, key=lambda p: (best[p], p))
        total += best.pop(nxt)
        for p in best:
            best[p] = min(best[p], world.travel_ticks(robot.uri, nxt, p))
    return total


Work = Counter  # ("hw", class) | ("loc", location) | ("robot", robot) -> ticks; ("visit", robot, loc) -> 1


def _min_work(branches: list[Work]) -> Work:
    """What every alternative needs: the elementwise minimum of their work."""
    if not branches:
        return Counter()
    keys = set.intersection(*(set(b) for b in branches))
    return Counter({k: min(b[k] for b in branches) for k in keys})


def _consumes(proc: m.AtomicProcess) -> set[str]:
    """Predicates of preconditions the process deletes unconditionally (used up at its start)."""
    needed = set(_conjuncts(proc.preconditions))
    deleted = {e.atom for r in proc.results if r.condition == m.TRUE for e in r.effects if not e.positive}
    return {a.predicate for a in needed & deleted}


def _adds(proc: m.AtomicProcess) -> set[str]:
    return {e.atom.predicate for r in proc.results for e in r.effects if e.positive}


def _add_count(proc: m.AtomicProcess, pred: str) -> int:
    """How many atoms of `pred` one step of the process can make true."""
    return sum(1 for r in proc.results for e in r.effects if e.positive and e.atom.predicate == pred)


@dataclass(frozen=True)
class Supply:
    """A used-up predicate whose every producer is a whole-robot step of one robot.

    Each step that uses up an atom of it needs a distinct making-true: the
    start state or one of the `per_step` atoms a producer step adds. So
    producers >= (consumers - initial atoms) / per_step, and all of them
    occupy `robot` for at least `ticks` each.
    """

    predicate: str
    robot: str
    ticks: int
    initial: int
    per_step: int = 1

    def producers(self, consumers: int) -> int:
        """Producer steps that `consumers` uses of the predicate need at least."""
        return max(0, math.ceil((consumers - self.initial) / self.per_step))


def supplies(model: m.ProcessModel) -> dict[str, Supply]:
    """The used-up predicates whose producers can be charged to one robot (one predicate per producer)."""
    world, used = model.world, {p for proc in model.atomic for p in _consumes(proc)} - {AT, m.FINISHED}
    adders = {p: [a for a in model.atomic if p in _adds(a)] for p in used}
    shared = {p for p in used for a in adders[p] if len(_adds(a) & used) > 1}
    initial = Counter(a.predicate for a in _initial_atoms(world))
    out = {}
    for p in sorted(used - shared):
        robots = {r.uri for a in adders[p] for r in capable_robots(world, a)}
        whole = all(a.agent and (a.duration.travel_to or not a.requires) for a in adders[p])
        if adders[p] and whole and len(robots) == 1:
            out[p] = Supply(p, robots.pop(), min(a.duration.ticks for a in adders[p]), initial[p],
                            max(_add_count(a, p) for a in adders[p]))
    return out


class _Bounder:
    """Walks the goal program once, computing earliest ends and unavoidable work."""

    def __init__(self, model: m.ProcessModel):
        self.model = model
        self.places = _Places(model)
        self.supplies = supplies(model)
        self.work: Work = Counter()
        self.arrival: dict[str, int] = {}  # location -> earliest arrival of any capable robot
        self.stack: list[str] = []

    def end(self, c: m.Construct, start: int, env: dict[str, m.Term]) -> int:
        """Earliest end of construct `c` started at `start`; adds its unavoidable work."""
        if isinstance(c, m.Perform):
            return self._perform(c, start, env)
        if isinstance(c, m.Sequence):
            return self._sequence(c.children, start, env)
        if isinstance(c, (m.SplitJoin, m.Split)):
            return max((self.end(x, start, env) for x in c.children), default=start)
        if isinstance(c, m.AnyOrder):
            return self._sequence(c.children, start, env)  # never overlapping
        if isinstance(c, m.Choice):
            return self._alternatives(list(c.children), start, env)
        if isinstance(c, m.IfThenElse):
            return self._alternatives([c.then, c.orelse], start, env)
        if isinstance(c, m.RepeatUntil) and c.body is not None:
            return self.end(c.body, start, env)
        return start  # Repeat-While may run zero times

    def _alternatives(self, options: list[m.Construct | None], start: int, env) -> int:
        """The earliest end of the quickest option; only work every option needs counts."""
        outer, ends, works = self.work, [], []
        for option in options:
            self.work = Counter()
            ends.append(self.end(option, start, env) if option is not None else start)
            works.append(self.work)
        self.work = outer + _min_work(works)
        return min(ends, default=start)

    def _sequence(self, items: tuple[m.Construct, ...], start: int, env) -> int:
        t = start
        for i, child in enumerate(items):
            if isinstance(child, m.Split):  # successors do not wait for a Split's children
                return max(self.end(child, t, env), self._sequence(items[i + 1:], t, env))
            t = self.end(child, t, env)
        return t

    def _perform(self, p: m.Perform, start: int, env: dict[str, m.Term]) -> int:
        proc = self.model.process(p.process)
        args = {uri: _bound(t, env) for uri, t in p.args}
        if isinstance(proc, m.CompositeProcess):
            if proc.uri in self.stack or proc.body is None:
                return start
            self.stack.append(proc.uri)
            result = self.end(proc.body, start, args)
            self.stack.pop()
            return result
        robots = _agents(self.model.world, proc, args)
        places = self.places.of(proc, args) if proc.duration.travel_to else []
        self._count(proc, robots, places)
        return max(start, _release(self.model.world, robots, places)) + proc.duration.ticks

    def _count(self, proc: m.AtomicProcess, robots: list[m.Robot], places: list[str]) -> None:
        """Add one step's fixed ticks to every resource it is sure to occupy."""
        world, ticks = self.model.world, proc.duration.ticks
        for cls in proc.requires or ("",):
            self.work["hw", cls] += ticks
        if len(places) == 1:  # one location serves one step at a time
            self.work["loc", places[0]] += ticks
            release = _release(world, robots, places)
            self.arrival[places[0]] = min(self.arrival.get(places[0], release), release)
        for pred in _consumes(proc) & set(self.supplies):
            self.work["consume", pred] += 1
        produces = _adds(proc) & set(self.supplies)
        for pred in produces:
            self.work["produce", pred] += 1
        drives = bool(proc.duration.travel_to)
        if proc.agent and len(robots) == 1 and (drives or not proc.requires):
            if not produces:  # producers are charged once, in _supplied
                self.work["robot", robots[0].uri] += ticks  # drives it, or needs it whole
            if drives and len(places) == 1:
                self.work["visit", robots[0].uri, places[0]] = 1

    def _supplied(self) -> Work:
        """Robot time of the producer steps every supply needs."""
        out: Work = Counter()
        for pred, sup in self.supplies.items():
            need = max(self.work["produce", pred], sup.producers(self.work["consume", pred]))
            out["robot", sup.robot] += need * sup.ticks
        return out

    def work_bound(self) -> int:
        world, best = self.model.world, 0
        work = self.work + self._supplied()
        for key, ticks in work.items():
            kind, name = key[0], key[1]
            if kind == "loc":
                best = max(best, self.arrival.get(name, 0) + ticks)
            elif kind == "robot":
                best = max(best, ticks + self._tour(world.robots[name]))
            elif kind == "hw" and name:
                units = sum(1 for r in world.robots.values() for h in r.hardware if name in h.types)
                best = max(best, math.ceil(ticks / units) if units else 0)
            elif kind == "hw" and world.robots:
                best = max(best, math.ceil(ticks / len(world.robots)))
        return best

    def _tour(self, robot: m.Robot) -> int:
        """Least travel of `robot` through the places its own steps must take it to."""
        places = {k[2] for k in self.work if k[0] == "visit" and k[1] == robot.uri}
        if robot.location in self.model.world.locations:
            places.add(robot.location)
        return spanning_tree_ticks(self.model.world, robot, places)


def lower_bound(model: m.ProcessModel, goal: m.Goal) -> LowerBound:
    """Makespan lower bound (ticks) of any legal execution of the goal program."""
    proc = model.process(goal.process)
    bounder = _Bounder(model)
    env = {uri: t for uri, t in goal.inputs}
    if isinstance(proc, m.CompositeProcess):
        bounder.stack.append(proc.uri)
        chain = bounder.end(proc.body, 0, env) if proc.body is not None else 0
    else:
        args = tuple((p.uri, env.get(p.uri, p.var)) for p in proc.parameters)
        chain = bounder.end(m.Perform(goal.process + "#goal", proc.uri, args), 0, {})
    work = bounder.work_bound()
    return LowerBound(max(chain, work), chain, work)
