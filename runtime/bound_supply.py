"""Used-up facts: each use needs its own producer step, whichever branches the program takes.

HandOver, PlaceOnTray and Dispose use up holding(robot, drink); only PickUp
adds it; none holds at the start. So a party needs one PickUp per use, each
holding an arm robot whole (and, with one arm robot, that robot).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from compiler import model as m
from compiler.world import AT
from runtime.bound_places import conjuncts, initial_atoms


def capable_robots(world: m.World, proc: m.AtomicProcess) -> list[m.Robot]:
    """Robots with hardware of every class the process requires."""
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
    """Predicates the process may make true."""
    return {e.atom.predicate for r in proc.results for e in r.effects if e.positive}


def _add_count(proc: m.AtomicProcess, pred: str) -> int:
    """How many atoms of `pred` one step of the process can make true."""
    return sum(1 for r in proc.results for e in r.effects if e.positive and e.atom.predicate == pred)


@dataclass(frozen=True)
class Supply:
    """A used-up predicate and what each of its producer steps surely occupies.

    Each step that uses up an atom of it needs a distinct making-true: the
    start state or one of the `per_step` atoms a producer step adds. So
    producers >= (consumers - initial atoms) / per_step, and each of them
    holds for at least `ticks`: one item of every class in `classes`, a whole
    robot when `whole`, and `robot` itself when only that robot can produce;
    each producer runs on one of `robots`.
    """

    predicate: str
    ticks: int
    initial: int
    per_step: int = 1
    classes: tuple[str, ...] = ()
    whole: bool = False
    robot: str | None = None
    robots: frozenset[str] = frozenset()  # every robot able to run a producer

    def producers(self, consumers: int) -> int:
        """Producer steps that `consumers` uses of the predicate need at least."""
        return max(0, math.ceil((consumers - self.initial) / self.per_step))


def _supply(world: m.World, pred: str, adders: list[m.AtomicProcess], initial: int) -> Supply:
    """What every producer of `pred` needs: common hardware classes, all of a robot, which robot."""
    robots = {r.uri for a in adders for r in capable_robots(world, a)}
    whole = all(a.duration.travel_to or not a.requires for a in adders)
    classes = set.intersection(*(set(a.requires) for a in adders))
    per_step = max(_add_count(a, pred) for a in adders)
    return Supply(pred, min(a.duration.ticks for a in adders), initial, per_step, tuple(sorted(classes)),
                  whole, next(iter(robots)) if whole and len(robots) == 1 else None, frozenset(robots))


def supplies(model: m.ProcessModel) -> dict[str, Supply]:
    """The used-up predicates whose producers are robot steps (one such predicate per producer)."""
    world, used = model.world, {p for proc in model.atomic for p in consumes(proc)} - {AT, m.FINISHED}
    used = {p for p in used if not world.instances(p)}  # a class atom holds by type: never used up
    adders = {p: [a for a in model.atomic if p in adds(a)] for p in used}
    shared = {p for p in used for a in adders[p] if len(adds(a) & used) > 1}
    initial = Counter(a.predicate for a in initial_atoms(world))
    return {p: _supply(world, p, adders[p], initial[p]) for p in sorted(used - shared)
            if adders[p] and all(a.agent for a in adders[p])}
