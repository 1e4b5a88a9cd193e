"""Work only some robots can do, none of it before its first step may start: a release-date bound.

runtime.bound_classes puts the steps whose capable robots lie within a set U
over U's robots from time 0, with U's travel from their starts. But no step
runs before its earliest start (the program walk's chain, runtime.bounds):
an arm robot picks up a guest's drink only once someone has found the guest
and taken the order. Let h be the earliest start of any step whose capable
set lies within U. Every such step, its drive included, then runs within
[h, T] on a robot of U, so each robot r of U is busy in [h, T] at least its
share of their ticks (per item class, as in runtime.bound_classes) and moves
at least along a path through the places of its drives (shortcuts never
lengthen a walk; where it stands at h is unknown, so each path starts
anywhere: runtime.bound_fleet.free_paths_ticks). Those drives are the
steps' own, and the drives of the makers of facts they use up (a PickUp
before a HandOver) where every maker is a robot of U too (so it starts no
sooner than h either). Where such drives each take an object away, the paths
pass every place whose objects the others cannot make up for
(runtime.bound_fleet.spread_visits: twelve colas, three at each of four
storages, take all four). Over U's |U| robots:

    T >= h + (ticks of U's steps + least |U| free paths through their drives) / |U|.

The ways of the program keep these counts as runtime.bound_classes does, so
the term survives merging (every count only grows the bound).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from runtime.bound_classes import busy_ticks
from runtime.bound_fleet import Visit, spread_visits
from runtime.bound_options import Work

# Work keys (runtime.bounds): (DRIVE, places, robots) 1: a drive to one of the places by one of the robots,
# in a step whose capable robots, and for the drive of a maker of a used-up fact the makers' too, are
# among them (so it starts no sooner than any step of theirs); (DRIVES_AT, places, capacity, robots)
# count: such drives that each take away an object standing at one of the places (runtime.bound_fleet).
DRIVE, DRIVES_AT = "release drive", "release drives at"
Paths = Callable[[frozenset[str], frozenset[Visit], frozenset[tuple[Visit, int]]], int]  # U, drives, spread


def earliest(released: dict[frozenset[str], int], group: frozenset[str], cut: float) -> float:
    """The earliest start of any step whose capable set lies within `group` (inf: no such step), no later
    than a cut-off recursive perform (whose steps are not walked)."""
    return min([cut, *(t for robots, t in released.items() if robots <= group)])


def drives_within(work: Work, group: frozenset[str]) -> tuple[frozenset[Visit], frozenset[tuple[Visit, int]]]:
    """A way's drives that only robots of `group` can make (with the places their spreading must use),
    and how many places each spread one needs."""
    drives = {(k[1], k[2]) for k in work if k[0] == DRIVE and k[2] <= group}
    pinned, spread = spread_visits(((k[1], k[3]), k[2], n) for k, n in work.items()
                                   if k[0] == DRIVES_AT and k[3] <= group)
    return frozenset(drives | pinned), frozenset(spread.items())


def release_ticks(work: Work, released: dict[frozenset[str], int], cut: float, paths: Paths) -> int:
    """The largest release-date floor over the robot sets U that a way charges (runtime.bound_classes)."""
    best = 0
    for group, ticks in busy_ticks(work).items():
        start = earliest(released, group, cut)
        if group and start < math.inf:
            travel = paths(group, *drives_within(work, group))
            best = max(best, math.ceil(start + (ticks + travel) / len(group)))
    return best
