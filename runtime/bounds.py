"""A cheap makespan lower bound for a goal program, to report the gap of every plan.

Two bounds, the larger wins:
- chain: the earliest the program can end if every atomic step takes its
  fixed time, no step waits for a resource, and a step that drives to a
  location cannot end before the closest capable robot could have got there
  from its start (triangle inequality: earlier detours only add time);
- work: the fixed ticks of every unavoidable step needing hardware class C,
  shared among all hardware items of class C (robot bodies for steps with no
  requirement); and the steps at one location, which serves one at a time,
  after the earliest arrival there.
"""

from __future__ import annotations

import math
from collections import defaultdict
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


class _Bounder:
    """Walks the goal program once, computing earliest ends and unavoidable work."""

    def __init__(self, model: m.ProcessModel):
        self.model = model
        self.work: dict[str, int] = defaultdict(int)  # hardware class ("" = robot) -> ticks
        self.at_location: dict[str, int] = defaultdict(int)  # location -> ticks of steps there
        self.arrival: dict[str, int] = {}  # location -> earliest arrival of any capable robot
        self.stack: list[str] = []

    def end(self, c: m.Construct, start: int, env: dict[str, m.Term], count: bool) -> int:
        """Earliest end of construct `c` started at `start`."""
        if isinstance(c, m.Perform):
            return self._perform(c, start, env, count)
        if isinstance(c, m.Sequence):
            return self._sequence(c.children, start, env, count)
        if isinstance(c, (m.SplitJoin, m.Split)):
            return max((self.end(x, start, env, count) for x in c.children), default=start)
        if isinstance(c, m.AnyOrder):
            return self._sequence(c.children, start, env, count)  # never overlapping
        if isinstance(c, m.Choice):
            return min((self.end(x, start, env, False) for x in c.children), default=start)
        if isinstance(c, m.IfThenElse):
            branches = [c.then, c.orelse]
            return min(self.end(x, start, env, False) if x else start for x in branches)
        if isinstance(c, m.RepeatUntil) and c.body is not None:
            return self.end(c.body, start, env, count)
        return start  # Repeat-While may run zero times

    def _sequence(self, items: tuple[m.Construct, ...], start: int, env, count: bool) -> int:
        t = start
        for i, child in enumerate(items):
            if isinstance(child, m.Split):  # successors do not wait for a Split's children
                return max(self.end(child, t, env, count), self._sequence(items[i + 1:], t, env, count))
            t = self.end(child, t, env, count)
        return t

    def _perform(self, p: m.Perform, start: int, env: dict[str, m.Term], count: bool) -> int:
        proc = self.model.process(p.process)
        args = {uri: env.get(t.id, t) if isinstance(t, m.Var) else t for uri, t in p.args}
        if isinstance(proc, m.CompositeProcess):
            if proc.uri in self.stack or proc.body is None:
                return start
            self.stack.append(proc.uri)
            inner = {uri: t for uri, t in args.items()}
            result = self.end(proc.body, start, inner, count)
            self.stack.pop()
            return result
        ticks = proc.duration.ticks
        if count:
            for cls in proc.requires or ("",):
                self.work[cls] += ticks
        target = args.get(proc.duration.travel_to) if proc.duration.travel_to else None
        release = _release(self.model.world, proc, target)
        places = _targets(self.model.world, target)
        if count and len(places) == 1:  # one location serves one step at a time
            self.at_location[places[0]] += ticks
            self.arrival[places[0]] = min(self.arrival.get(places[0], release), release)
        return max(start + ticks, release + ticks)

    def work_bound(self) -> int:
        world = self.model.world
        best = max((self.arrival[loc] + t for loc, t in self.at_location.items()), default=0)
        for cls, ticks in self.work.items():
            if cls:
                units = sum(1 for r in world.robots.values() for h in r.hardware if cls in h.types)
            else:
                units = len(world.robots)
            best = max(best, math.ceil(ticks / units) if units else 0)
        return best


def lower_bound(model: m.ProcessModel, goal: m.Goal) -> LowerBound:
    """Makespan lower bound (ticks) of any legal execution of the goal program."""
    proc = model.process(goal.process)
    bounder = _Bounder(model)
    env = {uri: t for uri, t in goal.inputs}
    if isinstance(proc, m.CompositeProcess):
        bounder.stack.append(proc.uri)
        chain = bounder.end(proc.body, 0, env, True) if proc.body is not None else 0
    else:
        args = tuple((p.uri, env.get(p.uri, p.var)) for p in proc.parameters)
        chain = bounder.end(m.Perform(goal.process + "#goal", proc.uri, args), 0, {}, True)
    work = bounder.work_bound()
    return LowerBound(max(chain, work), chain, work)
