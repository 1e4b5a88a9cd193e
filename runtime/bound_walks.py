"""Least walk of one robot through visits that come in a fixed order: a lower bound of its travel.

A visit is one step's drive, to one of a group of places. When step A surely
ends before step B starts (A in an earlier child of a Sequence), the robot
running both is at A's place before it is at B's. So the shortest walk from
the robot's start that makes every visit in an order respecting those
precedences bounds its travel from below: a guest's order location, then a
storage location, then the guest's seat, for a tray robot that takes the
order and delivers the drink. Solved exactly by dynamic programming over the
sets of visits made (with precedences few such sets are reachable); by the
triangle inequality a shortest walk goes straight from one visit to the next.
"""

from __future__ import annotations

from collections.abc import Hashable

from compiler import model as m
from runtime.bound_fleet import indispensable
from runtime.bound_sources import SOURCE

MAX_STATES = 20_000  # (visits made, place) pairs: a few tens of milliseconds


def ordered_walk_ticks(world: m.World, robot: m.Robot, visits: dict[Hashable, frozenset[str]],
                       before: set[tuple[Hashable, Hashable]], capacity: dict | None = None) -> int | None:
    """Least travel from the robot's start making every visit after those `before` it (None: too big).

    `capacity` may give a visit's (place, how often it can be made there) pairs (runtime.bound_places):
    visits to one group beyond what any one place takes must go to several of its places.
    """
    visits = {**visits, **_covers(visits, capacity or {})}
    before = {(a, b) for a, b in before if a in visits and b in visits}
    same = _twins(visits, before)
    names = sorted(set(same.values()), key=repr)
    index = {v: i for i, v in enumerate(names)}
    preds = [0] * len(names)
    for a, b in before:
        preds[index[same[b]]] |= 1 << index[same[a]]
    groups = [visits[v] for v in names]
    walk = _Walk(world, robot, groups, preds)
    return walk.least()


def _covers(visits: dict[Hashable, frozenset[str]], capacity: dict) -> dict[Hashable, frozenset[str]]:
    """Extra visits (in no order) to every place that all the ways of spreading some visits over their
    group's places, no place taking more than its capacity, have to use."""
    counts: dict[tuple, list[int]] = {}  # (group, capacity) -> [visits, sources]
    for v, group in visits.items():
        if capacity.get(v):
            counts.setdefault((group, capacity[v]), [0, 0])[_is_source(v)] += 1
    extra = {}
    for (group, caps), made in counts.items():
        k = max(made)  # each count alone takes that many objects away: a source may be one of the visits
        for place in sorted(indispensable(caps, k)):
            extra["cover", group, caps, place] = frozenset({place})
    return extra


def _is_source(visit: Hashable) -> int:
    """1 for a visit where a used-up fact was made (runtime.bound_sources), else 0."""
    return int(isinstance(visit, tuple) and len(visit) > 2 and isinstance(visit[2], tuple)
               and visit[2][-1:] == (SOURCE,))


def _twins(visits: dict[Hashable, frozenset[str]], before: set[tuple[Hashable, Hashable]]) -> dict:
    """Each visit's stand-in: visits with the same places, predecessors and successors are always made
    together (at the first such place once their predecessors are made), so one stands for all."""
    preds: dict[Hashable, set] = {v: set() for v in visits}
    succs: dict[Hashable, set] = {v: set() for v in visits}
    for a, b in before:
        preds[b].add(a)
        succs[a].add(b)
    first: dict[tuple, Hashable] = {}
    return {v: first.setdefault((visits[v], frozenset(preds[v]), frozenset(succs[v])), v)
            for v in sorted(visits, key=repr)}


class _Walk:
    """The dynamic programme: least travel per (visits made, place where the robot stands)."""

    def __init__(self, world: m.World, robot: m.Robot, groups: list[frozenset[str]], preds: list[int]):
        self.world, self.robot, self.groups, self.preds = world, robot, groups, preds
        self.full = (1 << len(groups)) - 1
        self.legs: dict[tuple[str, str], int] = {}
        self.at: dict[str, int] = {}  # place -> the visits it can make
        for i, group in enumerate(groups):
            for place in group:
                self.at[place] = self.at.get(place, 0) | 1 << i

    def leg(self, p: str, q: str) -> int:
        """Travel ticks from p to q (cached)."""
        if (p, q) not in self.legs:
            self.legs[p, q] = self.world.travel_ticks(self.robot.uri, p, q)
        return self.legs[p, q]

    def closure(self, mask: int, place: str) -> int:
        """Visits made once the robot stands at `place`: every one there whose predecessors are made."""
        waiting = self.at.get(place, 0) & ~mask
        while waiting:
            ready = 0
            bits = waiting
            while bits:
                low = bits & -bits
                if not self.preds[low.bit_length() - 1] & ~mask:
                    ready |= low
                bits ^= low
            if not ready:
                break
            mask, waiting = mask | ready, waiting & ~ready
        return mask

    def least(self) -> int | None:
        """The least travel meeting all visits, or None when the states exceed MAX_STATES."""
        start = self.robot.location if self.robot.location in self.world.locations else None
        layers: dict[int, dict[int, dict[str, int]]] = {}  # visits made (count) -> mask -> place -> ticks
        for mask, place, ticks in self._starts(start):
            self._keep(layers, mask, place, ticks)
        states = 0
        for count in range(len(self.groups) + 1):
            for mask, row in layers.pop(count, {}).items():
                if mask == self.full:
                    return min(row.values())
                states += len(row)
                if states > MAX_STATES:
                    return None
                targets = {q for i in self._ready(mask) for q in self.groups[i]}
                grown = {q: self.closure(mask, q) for q in targets}
                for place, ticks in row.items():
                    for q, new in grown.items():
                        self._keep(layers, new, q, ticks + self.leg(place, q))
        return 0 if not self.groups else None

    def _starts(self, start: str | None) -> list[tuple[int, str, int]]:
        """The first states: at the start, or (a robot placed nowhere) at any place of a first visit."""
        if start is not None:
            return [(self.closure(0, start), start, 0)]
        return [(self.closure(0, q), q, 0) for i in self._ready(0) for q in self.groups[i]]

    def _ready(self, mask: int) -> list[int]:
        """Visits not made whose predecessors are all made."""
        return [i for i in range(len(self.groups)) if not mask >> i & 1 and not self.preds[i] & ~mask]

    @staticmethod
    def _keep(layers: dict, mask: int, place: str, ticks: int) -> None:
        """Record a state if it is the cheapest way found to it."""
        row = layers.setdefault(mask.bit_count(), {}).setdefault(mask, {})
        if ticks < row.get(place, ticks + 1):
            row[place] = ticks
