"""Work only some robots can do, over those robots: a machine-scheduling bound over capability sets.

Every step a robot runs is one of the robots able to run it (its capable
set: the robots with the hardware it needs, or the one robot it names). So
for any set U of robots, the steps whose capable set lies within U all run
on robots of U, and U's robots together are busy at least their ticks plus
the travel that reaches every place those steps drive to (joined to U's
starts, at U's fastest speed: runtime.bound_tours). Over |U| robots that
gives a makespan floor, whatever the filling of robot variables: no
assignment is guessed, which keeps it valid on programs of any size. U
ranges over the unions of the capable sets that occur (arm robots, tray
robots, both, everyone), at most MAX_UNIONS of them.

A step is charged to its capable set and to every judged set holding it
(`charge`), per item class c (one count, None, when no step holds part of a
robot): whole-robot steps count for every c, a step
holding items of c its ticks over the robot's items of c; per robot, its
whole-robot steps and its steps on one class never overlap, so each class's
count is a floor of U's busy time.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from fractions import Fraction

from compiler import model as m
from runtime.bound_options import Work
from runtime.bound_supply import Supply, capable_robots

KEY, LOC = "class", "class loc"  # (KEY, U, class or None) ticks; (LOC, U, place) 1: see `charge`
USED = "class used"  # (USED, U, class or None) ticks: as KEY, with producers charged at their uses
MAX_UNIONS = 64  # sets of robots judged per way
Fleet = Callable[[frozenset[str], frozenset[str]], int]  # robots, places -> least total travel


def charge(work: Work, sets: list[frozenset[str]], robots: frozenset[str], ticks: dict,
           place: str | None, key: str = KEY) -> None:
    """Add a step's ticks per class (None: whole robot) and its one place to every judged set holding its
    capable set: each set's count survives the merging of ways (runtime.bound_options) on its own."""
    for group in [robots, *(s for s in sets if s > robots)]:
        for cls, value in ticks.items():
            work[key, group, cls] += value
        if place is not None:
            work[LOC, group, place] = 1


def class_shares(world: m.World, robots: frozenset[str], ticks: int,
                 classes: Iterable[str]) -> dict[str | None, Fraction | int]:
    """A step's ticks per item class for `charge` when it holds items, not a whole robot: over the most
    items of each class a robot able to run it holds."""
    return {cls: Fraction(ticks, max(1, max(sum(1 for h in world.robots[r].hardware if cls in h.types)
                                             for r in robots)))
            for cls in classes}


def producer_shares(world: m.World, sup: Supply, classes: tuple[str, ...],
                    ticks: int) -> dict[str | None, Fraction | int]:
    """Producers' ticks per item class for `charge`: all of them for whole-robot producers (every class,
    None when no step holds part of a robot), else over the most items of each class a robot holds."""
    if sup.whole:
        return dict.fromkeys(classes or (None,), ticks)
    return class_shares(world, sup.robots, ticks, sup.classes)


def unions(sets: Iterable[frozenset[str]], limit: int = MAX_UNIONS) -> list[frozenset[str]]:
    """The capable sets and their unions (smallest first; at most `limit`)."""
    found = set(sets)
    frontier = set(found)
    while frontier and len(found) < limit:
        grown = {a | b for a in frontier for b in found} - found
        found |= grown
        frontier = grown
    return sorted(found, key=lambda s: (len(s), sorted(s)))[:limit]


def capable_sets(model: m.ProcessModel) -> list[frozenset[str]]:
    """The capable sets of the model's robot steps and their unions: the sets U judged."""
    return unions(frozenset(r.uri for r in capable_robots(model.world, p)) for p in model.atomic if p.agent)


def busy_ticks(work: Work) -> dict[frozenset[str], Fraction | int]:
    """Each set U's least busy ticks: its busiest item class, counted with the producers of used-up facts
    once (KEY, with runtime.bound_judge's supplies) or at their uses (USED), whichever is more."""
    busy: dict[frozenset[str], Fraction | int] = {}
    for key, ticks in work.items():
        if key[0] in (KEY, USED):
            busy[key[1]] = max(busy.get(key[1], 0), ticks)
    return busy


def class_ticks(work: Work, fleet: Fleet) -> int:
    """The largest floor over robot sets U: U's busy ticks and travel over |U|."""
    busy = busy_ticks(work)
    places: dict[frozenset[str], set[str]] = {}
    for key in work:
        if key[0] == LOC:
            places.setdefault(key[1], set()).add(key[2])
    return max((math.ceil((ticks + fleet(group, frozenset(places.get(group, ())))) / len(group))
                for group, ticks in busy.items() if group), default=0)
