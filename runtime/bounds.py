"""A cheap makespan lower bound for a goal program, to report the gap of every plan.

Two bounds, the larger wins:
- chain: the earliest the program can end if every atomic step takes its
  fixed time, no step waits for a resource, and a step that drives to a
  location cannot end before the closest capable robot could have got there
  from its start (triangle inequality: earlier detours only add time);
- work: the fixed ticks of every unavoidable step needing hardware class C,
  shared among all hardware items of class C (robot bodies for steps with no
  requirement); the steps at one location, which serves one at a time,
  after the earliest arrival there; and the steps only one robot can do that
  drive it or need it whole, which never overlap on that robot. Of a Choice
  or If-Then-Else only the work every alternative needs counts.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from compiler import model as m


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


def _targets(world: m.World, target: m.Term | None) -> list[str]:
    """Locations a travel target may stand for: the one given, or every one of its class."""
    if isinstance(target, m.Const):
        return [str(target.value)] if target.value in world.locations else []
    if isinstance(target, m.Var):
        return [loc.uri for loc in world.locations.values() if target.type in loc.types]
    return []


def _release(world: m.World, proc: m.AtomicProcess, target: m.Term | None) -> int:
    """Earliest end of a driving step: the nearest capable robot's travel from its start."""
    times = [world.travel_ticks(r.uri, r.location, loc)
             for loc in _targets(world, target)
             for r in capable_robots(world, proc) if r.location in world.locations]
    return min(times, default=0)


Work = Counter  # ("hw", class) | ("loc", location) | ("robot", robot) -> ticks


def _min_work(branches: list[Work]) -> Work:
    """What every alternative needs: the elementwise minimum of their work."""
    if not branches:
        return Counter()
    keys = set.intersection(*(set(b) for b in branches))
    return Counter({k: min(b[k] for b in branches) for k in keys})


class _Bounder:
    """Walks the goal program once, computing earliest ends and unavoidable work."""

    def __init__(self, model: m.ProcessModel):
        self.model = model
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
        args = {uri: env.get(t.id, t) if isinstance(t, m.Var) else t for uri, t in p.args}
        if isinstance(proc, m.CompositeProcess):
            if proc.uri in self.stack or proc.body is None:
                return start
            self.stack.append(proc.uri)
            result = self.end(proc.body, start, args)
            self.stack.pop()
            return result
        target = args.get(proc.duration.travel_to) if proc.duration.travel_to else None
        self._count(proc, target)
        return max(start, _release(self.model.world, proc, target)) + proc.duration.ticks

    def _count(self, proc: m.AtomicProcess, target: m.Term | None) -> None:
        """Add one step's fixed ticks to every resource it is sure to occupy."""
        world, ticks = self.model.world, proc.duration.ticks
        for cls in proc.requires or ("",):
            self.work["hw", cls] += ticks
        places = _targets(world, target)
        if len(places) == 1:  # one location serves one step at a time
            self.work["loc", places[0]] += ticks
            release = _release(world, proc, target)
            self.arrival[places[0]] = min(self.arrival.get(places[0], release), release)
        capable = capable_robots(world, proc) if proc.agent else []
        if len(capable) == 1 and (target is not None or not proc.requires):
            self.work["robot", capable[0].uri] += ticks  # drives it, or needs it whole

    def work_bound(self) -> int:
        world, best = self.model.world, 0
        for (kind, key), ticks in self.work.items():
            if kind == "loc":
                best = max(best, self.arrival.get(key, 0) + ticks)
            elif kind == "robot":
                best = max(best, ticks)
            elif key:
                units = sum(1 for r in world.robots.values() for h in r.hardware if key in h.types)
                best = max(best, math.ceil(ticks / units) if units else 0)
            elif world.robots:
                best = max(best, math.ceil(ticks / len(world.robots)))
        return best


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
