"""Used-up facts that only one robot can make true: each use needs its own producer step.

HandOver, PlaceOnTray and Dispose use up holding(robot, drink); only PickUp,
by the one arm robot, adds it; none holds at the start. So a party needs one
PickUp per use, whichever branches it takes.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from compiler import model as m
from compiler.world import AT
from runtime.bound_places import conjuncts, initial_atoms


def capable_robots(world: m.World, proc: m.AtomicProcess) -> list[m.Robot]:
    return [r for r in world.robots.values() if all(r.has_capability(c) for c in proc.requires)]


def agents(world: m.World, proc: m.AtomicProcess, args: dict[str, m.Term]) -> list[m.Robot]:
    """Robots that can run a step: the bound agent if it is capable, else every capable robot."""
    capable = capable_robots(world, proc)
    bound = args.get(proc.agent) if proc.agent else None
    if isinstance(bound, m.Const):
        return [r for r in capable if r.uri == bound.value]
    return capable


def consumes(proc: m.AtomicProcess) -> set[str]:
    """Predicates of preconditions the process deletes unconditionally (used up at its start)."""
    needed = set(conjuncts(proc.preconditions))
    deleted = {e.atom for r in proc.results if r.condition == m.TRUE for e in r.effects if not e.positive}
    return {a.predicate for a in needed & deleted}


def adds(proc: m.AtomicProcess) -> set[str]:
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
    world, used = model.world, {p for proc in model.atomic for p in consumes(proc)} - {AT, m.FINISHED}
    adders = {p: [a for a in model.atomic if p in adds(a)] for p in used}
    shared = {p for p in used for a in adders[p] if len(adds(a) & used) > 1}
    initial = Counter(a.predicate for a in initial_atoms(world))
    out = {}
    for p in sorted(used - shared):
        robots = {r.uri for a in adders[p] for r in capable_robots(world, a)}
        whole = all(a.agent and (a.duration.travel_to or not a.requires) for a in adders[p])
        if adders[p] and whole and len(robots) == 1:
            out[p] = Supply(p, robots.pop(), min(a.duration.ticks for a in adders[p]), initial[p],
                            max(_add_count(a, p) for a in adders[p]))
    return out
