"""A cheap makespan lower bound for a goal program, to report the gap of every plan.

Two bounds, the larger wins:
- chain: the earliest the program can end if every atomic step takes its
  fixed time, no step waits for a resource, and a step that drives to a
  location cannot end before the closest capable robot could have got there
  from its start, nor before its robot could have got there from where its
  last drive surely before it (earlier in a Sequence, on the same robot or
  robot variable) left it (triangle inequality: detours only add time);
- work: for each way the program may run (the branches of Choice and
  If-Then-Else, runtime.bound_options) the unavoidable work of that way,
  then the least over the ways. Of one way, the largest of:
  * per hardware class C: the fixed ticks of its steps needing C over all
    items of class C;
  * per location: the earliest arrival there plus the ticks of the steps
    there (one at a time);
  * per robot R, for the steps only R can do: the ticks of those that drive
    it or name no hardware (they hold all of R), plus the most ticks of
    those needing class C over R's items of class C (AMIGO's two arms may
    load two drinks at once, never while it drives), plus the least travel
    through the places they must take it to (runtime.bound_tours); or the
    same from the earliest start of any of those steps, with travel from
    anywhere. The same for the steps naming one robot variable of one
    composite run (they all run on the robot that fills it);
  * all robot bodies: the ticks of all whole-robot steps plus the travel of
    all robots (their own walks, or the least total travel that reaches
    every target, or that makes every drive by a robot able to make it,
    including the drives of the makers of used-up facts and, where each
    maker takes away an object standing there, over enough distinct
    places and through every place the others cannot make up for:
    runtime.bound_fleet), over the number of robots;
  * split: the steps naming robot variables handed to the robots that may
    fill them, the least over fillings of the busiest robot's end: the
    earliest start of any step it may run (it stands at its start until
    then), its load, and its walk from the start through its visits in the
    order Sequences impose, where the makers of the facts its steps use up
    drove it (bound_sources), and through several places where one cannot
    supply all its pick-ups (Places.capacity; only the objects the fixed facts
    its run's steps need admit count: runtime.bound_kinds) (runtime.bound_split,
    bound_order, bound_walks; on programs of at most MAX_DETAIL_STEPS steps,
    with few fillings);
  * share: the same work poured over the robots by water filling (any size);
  * classes: per set U of robots (unions of the steps' capable sets), the
    steps only robots of U can run, with U's fleet travel (for all robots,
    also the drives' travel above), over |U| robots (runtime.bound_classes;
    any size, and kept per set when ways merge);
  * release: the same per set U from the earliest start of any of its steps
    (an arm robot picks up no drink before an order is taken), with the
    least travel of |U| walks from anywhere through their drives
    (runtime.bound_release).
  Producers of used-up facts are counted per use (runtime.bound_supply), and
  for classes and release also charged at each use (one PickUp per HandOver
  or PlaceOnTray), so a serve's work stays whichever way it goes when ways
  merge.
The term that gives the bound is reported (LowerBound.term, logged at debug).
A branch whose guard no earlier step can make true is left out, and a
Repeat-While whose exit needs its own body's effect runs once
(runtime.bound_guards).
"""

from __future__ import annotations

import logging
import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from compiler import model as m
from runtime.bound_classes import USED, capable_sets, charge, class_shares, producer_shares
from runtime.bound_fleet import SPREAD, VISIT
from runtime.bound_guards import Guards, occurrences, scoped
from runtime.bound_judge import KINDS, Judge, Who
from runtime.bound_kinds import Kinds
from runtime.bound_options import Ways, Work
from runtime.bound_order import ordered
from runtime.bound_places import Capacity, Places, initial_atoms
from runtime.bound_release import DRIVE, DRIVES_AT
from runtime.bound_sources import SOURCE, source_places
from runtime.bound_supply import adds, agents, consumes, supplies

# Work keys: see runtime.bound_judge.
log = logging.getLogger(__name__)
Path = tuple[str, ...]
Step = tuple[list[m.Robot], list[str], Path, tuple | None]  # a step's robots, places, path, capacity
MAX_DETAIL_STEPS = 80  # larger programs have too many fillings for `split`: no detail is noted for it


@dataclass(frozen=True)
class LowerBound:
    ticks: int
    chain: int
    work: int
    term: str = ""  # which term gives the bound: chain, robot NAME, split, share, bodies, ...

    def gap(self, makespan: int) -> float:
        """Relative gap of a makespan to this bound (0.0 when the bound is met)."""
        return 0.0 if self.ticks <= 0 else (makespan - self.ticks) / self.ticks


Walked = tuple[int, int, Ways]  # earliest end for successors, earliest end of all it releases, work
Stop = tuple[int, frozenset[str], frozenset[str]]  # a drive's earliest end, its places, its robots


class _Bounder:
    """Walks the goal program once, computing earliest ends and unavoidable work."""

    def __init__(self, model: m.ProcessModel, guards: Guards, detail: bool = True):
        self.model = model
        self.detail = detail  # note who can fill a variable, drives and their order: for `split`
        self.steps: list[tuple[int, m.Term | None, list[str]]] = []  # earliest start, agent, capable robots
        self.guards = guards
        self.places = Places(model)
        self.kinds = Kinds(model)
        self.planned: dict[m.Term, m.Const] = {}  # output variable -> its assumed value, once walked
        self.supplies = supplies(model)
        self.arrival: dict[str, int] = {}  # location -> earliest arrival of any capable robot
        self.able_at: dict[str, set[str]] = {}  # location -> robots any step of any way may drive there
        self.first: dict[tuple, int] = {}  # robot load key -> earliest start of a step adding to it
        self.released: dict[frozenset[str], int] = {}  # capable set -> earliest start of its steps
        self.cut = math.inf  # earliest start of a recursive perform (not walked)
        self.stack: list[str] = []
        self.scopes = [""]  # the composite run being walked: its own variables are named apart
        self.splits: set[str] = set()  # Split constructs walked: their branches come before nothing
        self.trail: dict[m.Term, Stop] = {}  # robot term -> where its last sure drive left it, and when
        self.shared: dict[m.Var, set[str]] = {}  # robot variable -> robots that may fill it
        self.classes = part_classes(model)  # item classes some step holds without its whole robot
        self.sets = capable_sets(model)  # robot sets judged by runtime.bound_classes

    def end(self, c: m.Construct | None, start: int, env: dict[str, m.Term], path: Path) -> Walked:
        """Earliest end of construct `c` started at `start` for its successors, and of all the Split
        branches it releases (which only the goal's end waits for), and the work it surely needs."""
        if c is None:
            return start, start, Ways()
        if not isinstance(c, FLOWING):  # its drives may not run, or not before what follows it
            trail = dict(self.trail)
            try:
                return WALKERS[type(c)](self, c, start, env, path + (c.uri,))
            finally:
                self.trail = trail
        return WALKERS[type(c)](self, c, start, env, path + (c.uri,))

    def sequence(self, items: tuple[m.Construct, ...], start: int, env, path: Path) -> Walked:
        """Children one after another (what follows a Split, wherever nested, does not wait for its
        branches: their visits come before no later child's)."""
        t, last, ways = start, start, Ways()
        for child in items:
            t, end, more = self.end(child, t, env, path)
            last = max(last, end)
            ways = ordered(ways, more, lambda v: self._in_line(v, path)) if self.detail else ways.then(more)
        return t, max(last, t), ways

    def _in_line(self, visit: tuple, path: Path) -> bool:
        """Whether a visit below the Sequence at `path` ends before the Sequence's next child starts:
        unless a Split between them released it."""
        return not self.splits.intersection(visit[2][len(path):])

    def together(self, items: tuple[m.Construct, ...], start: int, env, path: Path) -> Walked:
        """Children all from `start` (Split-Join): the latest end, all their work; after the join every
        robot stands where its last drive in any child left it (each child's drives end before it)."""
        t, last, ways = start, start, Ways()
        entry, after = self.trail, dict(self.trail)
        for child in items:
            self.trail = dict(entry)
            end, released, more = self.end(child, start, env, path)
            t, last, ways = max(t, end), max(last, released), ways.then(more)
            after.update((who, stop) for who, stop in self.trail.items() if entry.get(who) is not stop)
        self.trail = after
        return t, last, ways

    def split(self, c: m.Split, start: int, env, path: Path) -> Walked:
        """Children all from `start`; complete once they have started (runtime.program)."""
        self.splits.add(c.uri)
        _, last, ways = self.together(c.children, start, env, path)
        return start, last, ways

    def alternatives(self, options: list[m.Construct | None], start: int, env, path: Path) -> Walked:
        """The earliest ends of the quickest options; the work of each option is one way."""
        walked = [self.end(o, start, env, path) for o in options]
        return (min((e for e, _, _ in walked), default=start), min((e for _, e, _ in walked), default=start),
                Ways.of([w for _, _, w in walked]))

    def perform(self, p: m.Perform, start: int, env: dict[str, m.Term], path: Path) -> Walked:
        """A composite's body, or one atomic step: its end and the work it surely occupies."""
        proc = self.model.process(p.process)
        args = {uri: scoped(t, env, self.scopes[-1]) for uri, t in p.args}
        if isinstance(proc, m.CompositeProcess):
            return self._composite(proc, start, args, path)
        for uri, value in proc.assumed:  # plans are made for the assumed value (docs/vocabulary.md)
            if isinstance(value, m.Const) and isinstance(args.get(uri), m.Var):
                self.planned[args[uri]] = value
        world = self.model.world
        robots = agents(world, proc, args)
        places = self.places.of(proc, args) if proc.duration.travel_to else []
        work = self._step_work(proc, args, robots, places, start, path)
        end = max(start, self.places.reach(robots, places), self._from_last(args.get(proc.agent), robots,
                                                                             places)) + proc.duration.ticks
        if proc.agent and places and robots:
            self.trail[args[proc.agent]] = (end, frozenset(places), frozenset(r.uri for r in robots))
        return end, end, Ways(work)

    def _from_last(self, who: m.Term | None, robots: list[m.Robot], places: list[str]) -> int:
        """Earliest arrival at the step's places of its robot, driving from where its last sure drive
        (earlier in a Sequence) left it: by then that robot stood at one of those places."""
        stop = self.trail.get(who) if who is not None and places else None
        if stop is None:
            return 0
        ended, there, able = stop
        legs = [self.model.world.travel_ticks(r.uri, p, q) for r in robots if r.uri in able
                for p in there for q in places]
        return ended + min(legs, default=0)

    def _composite(self, proc: m.CompositeProcess, start: int, args: dict[str, m.Term], path: Path) -> Walked:
        """Walk a composite's body as one run of it (a recursive perform is cut off)."""
        if proc.uri in self.stack:
            self.cut = min(self.cut, start)  # its steps may run from here on: no robot is idle for sure
            return start, start, Ways()
        self.stack.append(proc.uri)
        self.scopes.append("/".join(path))
        outer = self.places.allowed
        narrowed = self.kinds.allowed(proc.body, args, self.scopes[-1], self.planned)
        self.places.allowed = {**outer, **{v: outer[v] & a if v in outer else a for v, a in narrowed.items()}}
        try:
            walked = self.end(proc.body, start, args, path)
            self._plan_outputs(proc, args)
            return walked
        finally:
            self.stack.pop()
            self.scopes.pop()
            self.places.allowed = outer

    def _plan_outputs(self, proc: m.CompositeProcess, args: dict[str, m.Term]) -> None:
        """A run's outputs bound (withOutput) to a step's assumed value carry it out to the caller."""
        for result in proc.results:
            if result.condition != m.TRUE:
                continue
            for uri, term in result.outputs:
                inner, outer = scoped(term, args, self.scopes[-1]), args.get(uri)
                if inner in self.planned and isinstance(outer, m.Var):
                    self.planned[outer] = self.planned[inner]

    def _step_work(self, proc: m.AtomicProcess, args: dict[str, m.Term], robots: list[m.Robot],
                   places: list[str], start: int, path: Path) -> Work:
        """One step's fixed ticks on every resource it is sure to occupy."""
        ticks, work = proc.duration.ticks, Counter()
        produces = adds(proc) & set(self.supplies)
        if proc.agent and robots:  # for runtime.bound_release: no step of these robots' work starts sooner
            able = frozenset(r.uri for r in robots)
            self.released[able] = min(self.released.get(able, start), start)
        if proc.agent and not produces:  # agent-less web services hold no robot; producers: _supplied
            for cls in proc.requires:
                work["hw", cls] += ticks
        if proc.agent and places and robots:  # a drive of one of these robots: runtime.bound_fleet
            agent = args.get(proc.agent)  # in detail, who may fill the variable narrows the robots
            who = agent if self.detail and isinstance(agent, m.Var) else None
            work[VISIT, frozenset(places), frozenset(r.uri for r in robots), who] = 1
            work[DRIVE, frozenset(places), frozenset(r.uri for r in robots)] = 1
            for place in places:
                self.able_at.setdefault(place, set()).update(r.uri for r in robots)
        if len(places) == 1:  # one location serves one step at a time
            work["loc", places[0]] += ticks
            reach = self.places.reach(robots, places)
            self.arrival[places[0]] = min(self.arrival.get(places[0], reach), reach)
        for pred in consumes(proc) & set(self.supplies):
            work["consume", pred] += 1
        for pred in produces:
            work["produce", pred] += 1
        whole = bool(proc.agent) and (bool(proc.duration.travel_to) or not proc.requires)
        capacity = self.places.capacity(proc, args) if self.detail and len(places) > 1 else None
        if whole and not produces:  # producers are charged once, in _supplied
            work["bodies",] += ticks
        if self.detail and proc.agent:
            self.steps.append((start, args.get(proc.agent), [r.uri for r in robots]))
            if isinstance(args.get(proc.agent), m.Var):  # the robot filling it can run this
                work["able", args[proc.agent], frozenset(r.uri for r in robots)] = 1
        if proc.agent and robots and not produces:  # producers: _supplied, or at their uses
            self._capable(work, proc, frozenset(r.uri for r in robots), places, whole)
        self._uses(work, proc)
        step = (robots, places, path, capacity)
        if proc.agent and len(robots) == 1:  # producers are charged once, in _supplied
            self._charge(work, proc, robots[0].uri, step, start, counted=not produces)
            self._sources(work, proc, args, robots[0].uri, step)
        elif proc.agent and robots and isinstance(args.get(proc.agent), m.Var):
            self.shared.setdefault(args[proc.agent], set()).update(r.uri for r in robots)
            self._charge(work, proc, args[proc.agent], step, start)
            self._sources(work, proc, args, args[proc.agent], step)
        return work

    def _capable(self, work: Work, proc: m.AtomicProcess, robots: frozenset[str], places: list[str],
                 whole: bool) -> None:
        """A step's ticks and place on the sets of robots holding its capable set (runtime.bound_classes)."""
        ticks = proc.duration.ticks
        per: dict = dict.fromkeys(self.classes or (None,), ticks) if whole else class_shares(
            self.model.world, robots, ticks, dict.fromkeys(proc.requires))
        place = places[0] if proc.duration.travel_to and len(places) == 1 else None
        charge(work, self.sets, robots, per, place)
        charge(work, self.sets, robots, per, None, USED)

    def _uses(self, work: Work, proc: m.AtomicProcess) -> None:
        """The producers a step's uses of used-up facts need, on the producers' robot sets (USED): a
        fact true nowhere at the start and made once per producer step takes a producer per use. Charged
        at the use, a serve's PickUp and PlaceOnTray stay in every way, however ways merge."""
        for pred in consumes(proc) & set(self.supplies):
            sup = self.supplies[pred]
            if sup.initial == 0 and sup.per_step == 1 and sup.robots:
                charge(work, self.sets, sup.robots, producer_shares(self.model.world, sup, self.classes,
                                                                    sup.ticks), None, USED)

    def _sources(self, work: Work, proc: m.AtomicProcess, args: dict[str, m.Term], who: Who,
                 step: Step) -> None:
        """Visits where the step's robot made the facts it uses up, before the step's own drive."""
        robots, places, path, capacity = step
        found = source_places(self.model, self.places, self.supplies, proc, args)
        for group, capacity_there in found:
            self._made_at(work, proc, group, capacity_there, robots, who)
        if not self.detail:
            return
        for group, capacity_there in found:
            source = (who, group, path + (SOURCE,), capacity_there)
            work[("node", *source)] = 1
            if proc.duration.travel_to and places:
                work["before", source, (who, frozenset(places), path, capacity)] = 1

    def _made_at(self, work: Work, proc: m.AtomicProcess, group: frozenset[str], capacity: Capacity,
                 robots: list[m.Robot], who: Who) -> None:
        """The drive of the maker of a fact the step uses up, by the step's robot to one of the group's
        places; when each maker takes an object away from its place, every use needs its own (one fact
        a maker, none at the start), so the uses are counted (runtime.bound_fleet)."""
        able = frozenset(r.uri for r in robots)
        work[VISIT, group, able, who if self.detail and isinstance(who, m.Var) else None] = 1
        used = consumes(proc) & set(self.supplies)
        makers = able.union(*(self.supplies[p].robots for p in used))  # no maker starts before these can
        work[DRIVE, group, makers] = 1
        if capacity and used and all(self.supplies[p].per_step == 1 for p in used):
            work[SPREAD, group, capacity, able] += 1
            work[DRIVES_AT, group, capacity, makers] += 1

    def _charge(self, work: Work, proc: m.AtomicProcess, who: Who, step: Step, start: int,
                counted: bool = True) -> None:
        """Charge a step (its robots, places, path, capacity) to the one robot (or robot variable) running
        it: all of it, or its items' share; and its drive as a visit."""
        whole, part, visit = KINDS[isinstance(who, m.Var)]
        robots, places, path, capacity = step
        ticks = proc.duration.ticks
        if proc.duration.travel_to or not proc.requires:
            self._starts((whole, who), start)
            if counted:
                work[whole, who] += ticks
            if proc.duration.travel_to and places:
                work[visit, who, frozenset(places)] = 1
                if self.detail:
                    work["node", who, frozenset(places), path, capacity] = 1
            return
        for cls in dict.fromkeys(proc.requires):
            self._starts((part, who, cls), start)
            units = max(sum(1 for h in r.hardware if cls in h.types) for r in robots)
            work[part, who, cls] += Fraction(ticks, max(units, 1))

    def _starts(self, key: tuple, start: int) -> None:
        """Note the earliest start of a step adding to a load key."""
        self.first[key] = min(self.first.get(key, start), start)


def part_classes(model: m.ProcessModel) -> tuple[str, ...]:
    """Item classes of the steps that hold part of a robot (no drive, some hardware needed)."""
    return tuple(sorted({c for p in model.atomic if p.agent and p.requires and not p.duration.travel_to
                         for c in p.requires}))


def _if(b: _Bounder, c: m.IfThenElse, start: int, env, path: Path) -> Walked:
    """The branches whose guard can hold when tested (both if neither seems to)."""
    options = [x for x, guard in ((c.then, c.condition), (c.orelse, m.Not(c.condition)))
               if not b.guards.impossible(guard, path, env)]
    return b.alternatives(options or [c.then, c.orelse], start, env, path)


def _while(b: _Bounder, c: m.RepeatWhile, start: int, env, path: Path) -> Walked:
    """No run, unless leaving the loop at once needs what only its body makes true: then one."""
    run = b.end(c.body, start, env, path)  # walked even when skipped: its steps' releases count
    return run if b.guards.impossible(m.Not(c.condition), path, env) else (start, start, Ways())


def _any_order(b: _Bounder, c: m.AnyOrder, start: int, env, path: Path) -> Walked:
    """Every child from `start`, and never overlapping: at least the sum of their own spans."""
    late, trail = 10 ** 9, b.trail  # started this late, no child waits for a robot's first drive
    spans = 0
    for x in c.children:
        b.trail = {}  # nothing else drove before a child timed alone
        spans += b.end(x, late, env, path)[0] - late  # the lock: Split branches aside
    b.trail = trail
    t, last, ways = b.together(c.children, start, env, path)
    return max(t, start + spans), max(last, start + spans), ways


FLOWING = (m.Perform, m.Sequence, m.SplitJoin)  # constructs whose drives all end before their successors
WALKERS: dict[type, Callable[..., Walked]] = {
    m.Perform: _Bounder.perform,
    m.Sequence: lambda b, c, s, e, p: b.sequence(c.children, s, e, p),
    m.SplitJoin: lambda b, c, s, e, p: b.together(c.children, s, e, p),
    m.Split: _Bounder.split,
    m.AnyOrder: _any_order,
    m.Choice: lambda b, c, s, e, p: b.alternatives(list(c.children), s, e, p),
    m.IfThenElse: _if,
    m.RepeatWhile: _while,
    m.RepeatUntil: lambda b, c, s, e, p: b.end(c.body, s, e, p),
}


def lower_bound(model: m.ProcessModel, goal: m.Goal) -> LowerBound:
    """Makespan lower bound (ticks) of any legal execution of the goal program."""
    proc = model.process(goal.process)
    env = {uri: t for uri, t in goal.inputs}
    if isinstance(proc, m.CompositeProcess):
        body: m.Construct | None = proc.body
    else:
        args = tuple((p.uri, env.get(p.uri, p.var)) for p in proc.parameters)
        body, env = m.Perform(goal.process + "#goal", proc.uri, args), {}
    found = list(occurrences(model, body, env, (), (proc.uri,)))
    initial = frozenset(initial_atoms(model.world))
    bounder = _Bounder(model, Guards(model, found, initial), len(found) <= MAX_DETAIL_STEPS)
    bounder.stack.append(proc.uri)
    _, chain, ways = bounder.end(body, 0, env, ())  # the goal is done once everything released is
    work, term = Judge(bounder).least(ways)
    bound = LowerBound(max(chain, work), chain, work, "chain" if chain >= work else term)
    log.debug("lower bound %d ticks: %s wins", bound.ticks, bound.term)
    return bound
