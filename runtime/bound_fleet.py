"""Least total travel of the fleet through visits that only some robots can make, for the makespan bound.

A visit is a step's drive: to one of a group of places, by one of the robots
able to run the step. Keep, in every robot's walk, one visit of each kind
the program needs (by a robot that made it) and drop the rest: by the
triangle inequality the walks only get shorter, and each is now a path from
the robot's start through visits it can make. So consecutive visits share a
robot that can make both, and the leg between them is at least the nearest
pair of their places at that robot's speed; two visits no robot can both
make never follow each other (an arm robot's pick-up and a tray robot's
delivery), and a visit only slow robots can make is reached at their speed.
The least total of such paths (runtime.bound_paths) bounds the travel of
all robots together from below; it is at least the plain fleet travel of
runtime.bound_tours when every robot can make every visit.
"""

from __future__ import annotations

from collections.abc import Iterable

from compiler import model as m
from runtime.bound_paths import paths_ticks

Visit = tuple[frozenset[str], frozenset[str]]  # places (any one will do), robots able to make it
VISIT = "drive"  # work key (VISIT, places, robots, variable or None) 1: a step drives one of the robots
# (the one filling the variable) to one of the places
NEVER = 10 ** 9  # ticks of a leg no robot can drive: no path takes it


def visits_travel_ticks(world: m.World, visits: Iterable[Visit], legs: Legs | None = None) -> int:
    """Least total travel of all robots from their starts making every visit (`legs` may serve cached
    legs of the same world)."""
    robots = list(world.robots.values())
    if not robots or any(r.location not in world.locations for r in robots):
        return 0  # a robot placed nowhere may begin anywhere
    nodes = _needed(world, visits)
    legs = legs or Legs(world)
    root = [legs.from_starts(v) for v in nodes]
    return paths_ticks(root, lambda i, j: legs.between(nodes[i], nodes[j]), len(robots))


def _needed(world: m.World, visits: Iterable[Visit]) -> list[Visit]:
    """The visits to time: each made by a robot of the world, none implied by another (a visit to
    fewer places by fewer robots makes the wider one too), none made at a start without driving."""
    found = {(places, robots & set(world.robots)) for places, robots in visits}
    found = {(p, r) for p, r in found if p and r
             and not any(world.robots[u].location in p for u in r)}
    kept = [v for v in found if not any(w != v and w[0] <= v[0] and w[1] <= v[1] for w in found)]
    return sorted(kept, key=lambda v: (sorted(v[0]), sorted(v[1])))


class Legs:
    """Leg ticks between visits: the nearest places at the fastest robot able to make both (cached: the
    ways of one program share most visits)."""

    def __init__(self, world: m.World):
        self.world = world
        self.pairs: dict[tuple[Visit, Visit], int] = {}
        self.starts: dict[Visit, int] = {}

    def fastest(self, robots: frozenset[str]) -> str:
        """The fastest of some robots (ties by name, for reproducible bounds)."""
        return max(sorted(robots), key=lambda u: self.world.robots[u].speed)

    def from_starts(self, visit: Visit) -> int:
        """Least ticks from any able robot's start to the visit."""
        if visit not in self.starts:
            places, robots = visit
            self.starts[visit] = min(self.world.travel_ticks(u, self.world.robots[u].location, p)
                                     for u in robots for p in places)
        return self.starts[visit]

    def between(self, a: Visit, b: Visit) -> int:
        """Least ticks of a leg from one visit to the other by a robot able to make both."""
        if (a, b) not in self.pairs:
            both = a[1] & b[1]
            fast = self.fastest(both) if both else ""
            ticks = min(self.world.travel_ticks(fast, p, q) for p in a[0] for q in b[0]) if both else NEVER
            self.pairs[a, b] = self.pairs[b, a] = ticks
        return self.pairs[a, b]
