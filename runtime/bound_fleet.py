"""Least total travel of the fleet through visits that only some robots can make, for the makespan bound.

A visit is a step's drive: to one of a group of places, by one of the robots
able to run the step. Keep, in every robot's walk, one visit of each kind
the program needs (by a robot that made it) and drop the rest: by the
triangle inequality the walks only get shorter, and each is now a path from
the robot's start through visits it can make. With the starts joined at no
cost, the paths form a spanning tree in which every start and every visit
has at most two neighbours. Consecutive visits share a robot that can make
both, and the leg between them is at least the nearest pair of their places
at that robot's speed; two visits no robot can both make never follow each
other (an arm robot's pick-up and a tray robot's delivery), and a visit only
slow robots can make is reached at their speed. The least such tree
(runtime.bound_paths) bounds the travel of all robots together from below.
"""

from __future__ import annotations

from collections.abc import Iterable

from compiler import model as m
from runtime.bound_paths import loose_paths_ticks, tree_ticks

Visit = tuple[frozenset[str], frozenset[str]]  # places (any one will do), robots able to make it
Node = tuple[frozenset[str], frozenset[str], int]  # a visit and its copy: copies stand at distinct places
SPREAD = "drives at"  # work key (SPREAD, places, capacity, robots) count: drives that each take away an
# object standing at one of the places (runtime.bound_places capacity), so spread over several of them
VISIT = "drive"  # work key (VISIT, places, robots, variable or None) 1: a step drives one of the robots
# (the one filling the variable) to one of the places
NEVER = 10 ** 9  # ticks of a leg no robot can drive: no path takes it


def visits_travel_ticks(world: m.World, visits: Iterable[Visit], legs: Legs | None = None,
                        spread: dict[Visit, int] | None = None) -> int:
    """Least total travel of all robots from their starts making every visit; `spread` may ask for a
    visit to be made at that many distinct places (`legs` may serve cached legs of the same world)."""
    uris = sorted(world.robots)
    if not uris or any(world.robots[u].location not in world.locations for u in uris):
        return 0  # a robot placed nowhere may begin anywhere
    nodes = _needed(world, uris, visits, spread or {})
    if not nodes:
        return 0
    legs = legs or Legs(world)
    # node 0 joins the robots' starts (nodes 1..R, one path each) at no cost; then the visits
    cost = [[0] * (1 + len(uris)) + [NEVER] * len(nodes)]
    cost += [[0] + [NEVER] * len(uris) + [legs.from_start(u, v) for v in nodes] for u in uris]
    cost += [[NEVER] + [legs.from_start(u, v) for u in uris] + [legs.between(v, w) for w in nodes]
             for v in nodes]
    return tree_ticks(cost, [len(uris)] + [2] * (len(uris) + len(nodes)))


def free_paths_ticks(world: m.World, visits: Iterable[Visit], paths: int, legs: Legs | None = None,
                     spread: dict[Visit, int] | None = None) -> int:
    """Least total travel of `paths` robots, each from wherever it stands, making every visit (as
    `visits_travel_ticks`): the robots' walks are at most `paths` paths through them
    (runtime.bound_paths.loose_paths_ticks)."""
    uris = sorted(world.robots)
    nodes = _needed(world, uris, visits, spread or {}, starts=False)
    if not nodes or paths < 1:
        return 0
    legs = legs or Legs(world)
    cost = [[0 if v == w else legs.between(v, w) for w in nodes] for v in nodes]
    return loose_paths_ticks(cost, paths, NEVER)


def _needed(world: m.World, uris: list[str], visits: Iterable[Visit], spread: dict[Visit, int],
            starts: bool = True) -> list[Node]:
    """The visits to time: each made by one of the robots, none implied by another (a visit to fewer
    places by fewer robots makes the wider one too), none made at a start without driving (when the
    robots set out from their starts); and the copies of each visit spread over distinct places."""
    found = {(places, robots & set(uris)) for places, robots in [*visits, *spread]}
    found = {(p, r) for p, r in found if p and r
             and not (starts and any(world.robots[u].location in p for u in r))}
    kept = [(*v, 0) for v in found if not any(w != v and w[0] <= v[0] and w[1] <= v[1] for w in found)]
    copies = [(p, r & set(uris), i) for (p, r), n in spread.items() for i in range(1, min(n, len(p)))]
    return sorted(set(kept) | {c for c in copies if c[1]}, key=lambda v: (sorted(v[0]), sorted(v[1]), v[2]))


def indispensable(capacity: tuple[tuple[str, int], ...], drives: int) -> set[str]:
    """Places every spreading of `drives` over the capacity uses: the other places together hold too
    few objects (none when the places together hold too few)."""
    total = sum(n for _, n in capacity)
    return set() if total < drives else {p for p, n in capacity if total - n < drives}


def spread_visits(counts: Iterable[tuple[Visit, tuple[tuple[str, int], ...], int]]
                  ) -> tuple[set[Visit], dict[Visit, int]]:
    """From drives that each take an object away (visit, capacity of its places, how many): visits to
    each place every spreading must use, and the visits still to be made at that many distinct places
    (those whose places are not all pinned so)."""
    pinned: set[Visit] = set()
    spread: dict[Visit, int] = {}
    for (places, robots), capacity, n in counts:
        musts = indispensable(capacity, n)
        pinned |= {(frozenset({p}), robots) for p in musts}
        needed = places_needed(capacity, n)
        if needed > max(1, len(musts)):
            spread[places, robots] = max(spread.get((places, robots), 0), needed)
    return pinned, spread


def places_needed(capacity: tuple[tuple[str, int], ...], drives: int) -> int:
    """Least number of places whose capacities add up to `drives` (all of them if none do)."""
    total, used = 0, 0
    for _, n in sorted(capacity, key=lambda x: -x[1]):
        if total >= drives:
            break
        total, used = total + n, used + 1
    return used


class Legs:
    """Leg ticks between visits: the nearest places at the fastest robot able to make both (cached: the
    ways of one program share most visits)."""

    def __init__(self, world: m.World):
        self.world = world
        self.pairs: dict[tuple[Node, Node], int] = {}
        self.starts: dict[tuple[str, Node], int] = {}
        self.fast: dict[frozenset[str], str] = {}

    def fastest(self, robots: frozenset[str]) -> str:
        """The fastest of some robots (ties by name, for reproducible bounds; cached)."""
        if robots not in self.fast:
            self.fast[robots] = max(sorted(robots), key=lambda u: self.world.robots[u].speed)
        return self.fast[robots]

    def from_start(self, robot: str, visit: Node) -> int:
        """Ticks from the robot's start to the visit's nearest place; NEVER if it cannot make it."""
        if (robot, visit) not in self.starts:
            places, robots, _ = visit
            start = self.world.robots[robot].location
            self.starts[robot, visit] = (min(self.world.travel_ticks(robot, start, p) for p in places)
                                         if robot in robots else NEVER)
        return self.starts[robot, visit]

    def between(self, a: Node, b: Node) -> int:
        """Least ticks of a leg from one visit to the other by a robot able to make both (two copies of
        one visit: between distinct places)."""
        if (a, b) not in self.pairs:
            both = a[1] & b[1]
            apart = a[:2] == b[:2] and a[2] != b[2]
            legs = [self.world.travel_ticks(self.fastest(both), p, q) for p in a[0] for q in b[0]
                    if not (apart and p == q)] if both else []
            self.pairs[a, b] = self.pairs[b, a] = min(legs, default=NEVER)
        return self.pairs[a, b]
