"""Least travel of one robot that must visit some places: a lower bound for the makespan bound.

A robot's walk through places, ordered by first visit, is at least the sum of
the straight-line legs between those first visits (triangle inequality), so
the shortest path from the start through every place is a lower bound; a
"group" is met by a visit to any one of its places (a drink at the bar or in
the fridge). Small cases are solved exactly (Held-Karp over groups); larger
ones fall back to a degree-penalised spanning tree over the single-place groups
(runtime.bound_paths: one walk, so every place has at most two neighbours).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from compiler import model as m
from runtime.bound_paths import paths_ticks

MAX_EXACT_GROUPS = 9  # 2^9 masks x places^2: a few milliseconds
MAX_EXACT_PLACES = 14


def _needed(start: str | None, groups: Iterable[frozenset[str]]) -> list[frozenset[str]]:
    """The groups still to meet: not met at the start, and not implied by a smaller group."""
    todo = {g for g in groups if g and (start is None or start not in g)}
    return sorted((g for g in todo if not any(h < g for h in todo)), key=sorted)


def _held_karp(world: m.World, robot: str, start: str | None, groups: list[frozenset[str]]) -> int:
    """Shortest walk from `start` (anywhere when None) meeting every group (exact DP)."""
    places = sorted(set().union(*groups))
    covers = {p: sum(1 << i for i, g in enumerate(groups) if p in g) for p in places}
    legs = {(p, q): world.travel_ticks(robot, p, q) for p in places for q in places}
    full = (1 << len(groups)) - 1
    best: dict[int, dict[str, int]] = {}  # groups met -> place the walk stands at -> least travel
    for p in places:
        leg = 0 if start is None else world.travel_ticks(robot, start, p)
        row = best.setdefault(covers[p], {})
        row[p] = min(row.get(p, leg), leg)
    for mask in range(1, full):  # masks only grow, so increasing order is topological
        for p, here in best.get(mask, {}).items():
            for q in places:
                if covers[q] & ~mask:
                    row = best.setdefault(mask | covers[q], {})
                    cost = here + legs[p, q]
                    if cost < row.get(q, cost + 1):
                        row[q] = cost
    return min(best[full].values())


def tour_ticks(world: m.World, robot: m.Robot, groups: Iterable[frozenset[str]],
               free_start: bool = False) -> int:
    """Least travel of `robot` from its start (or from anywhere) meeting every group of places."""
    start = robot.location if robot.location in world.locations and not free_start else None
    todo = _needed(start, groups)
    if not todo:
        return 0
    if len(todo) <= MAX_EXACT_GROUPS and len(set().union(*todo)) <= MAX_EXACT_PLACES:
        return _held_karp(world, robot.uri, start, todo)
    single = sorted({next(iter(g)) for g in todo if len(g) == 1})
    root = [world.travel_ticks(robot.uri, start, p) if start else 0 for p in single]
    return paths_ticks(root, lambda i, j: world.travel_ticks(robot.uri, single[i], single[j]), 1)


def walk_floor_ticks(world: m.World, robot: m.Robot, groups: Iterable[frozenset[str]],
                     leg: Callable[[str, str], int] | None = None) -> int:
    """A quick lower bound of `tour_ticks` from the start: a spanning tree over the start and the
    single-place groups (a walk through them is one such tree); `leg(a, b)` may serve cached legs."""
    start = robot.location if robot.location in world.locations else None
    single = {next(iter(g)) for g in _needed(start, groups) if len(g) == 1}
    todo = sorted(single | ({start} if start else set()))
    if len(todo) < 2:
        return 0
    leg = leg or (lambda a, b: world.travel_ticks(robot.uri, a, b))
    return _grow_tree({p: leg(todo[0], p) for p in todo[1:]}, leg)


def fleet_travel_ticks(world: m.World, places: Iterable[str], among: Iterable[str]) -> int:
    """Least total travel of the robots `among` together to reach every place (each from its own start).

    The legs of all robots' walks form a graph joining every place to some
    start, so their total is at least a minimum spanning tree over the places
    with all starts joined for free, timed at the fastest robot's speed; as the
    walks are at most one path per robot, the degree-penalised tree of
    runtime.bound_paths, which is at least that.
    """
    robots = [world.robots[u] for u in among]
    if not robots or any(r.location not in world.locations for r in robots):
        return 0  # a robot placed nowhere may begin anywhere
    fast = max(robots, key=lambda r: r.speed).uri
    starts = {r.location for r in robots}
    todo = sorted(set(places) - starts)
    root = [min(world.travel_ticks(fast, s, p) for s in starts) for p in todo]
    return paths_ticks(root, lambda i, j: world.travel_ticks(fast, todo[i], todo[j]), len(robots))


def _grow_tree(best: dict[str, int], ticks) -> int:
    """Prim's loop: join the nearest place to the tree until none is left; the tree's weight.

    `best` holds each place's distance to the tree so far; `ticks(a, b)` is one leg.
    """
    total = 0
    while best:
        nxt = min(best, key=lambda p: (best[p], p))
        total += best.pop(nxt)
        for p in best:
            best[p] = min(best[p], ticks(nxt, p))
    return total
