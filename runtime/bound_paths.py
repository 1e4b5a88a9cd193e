"""Least total length of a few walks from a root through places: a degree-penalised spanning tree.

Each robot's walk, cut down to the first visit of every place it must reach
(triangle inequality: shortcuts never lengthen it), is a path from its
start. Taking all starts as one root, the paths of `paths` robots together
form a spanning tree of the root and the places in which every place has at
most two neighbours and the root at most `paths`. A minimum spanning tree
ignores those degrees and so undercounts walks (a star of short spokes is no
walk). Held and Karp's penalties pi >= 0 mend part of that: for any pi, the
minimum spanning tree under the costs c(u, v) + pi(u) + pi(v), less
2 * sum(pi over places) and paths * pi(root), is at most the cost of every
tree that keeps the degrees, so of every set of walks. Subgradient steps
move pi toward degree-two places; every step's value is a valid bound and
the best is kept (ROUNDS steps, tens of milliseconds per call at 100 places;
above MAX_PENALISED nodes the plain tree alone, as each step is quadratic).
"""

from __future__ import annotations

import math
from collections.abc import Callable

ROUNDS = 40  # subgradient steps per call
MAX_PENALISED = 250  # nodes: larger trees take no steps
SLACK = 1e-6  # rounding: the float value may sit a hair above the exact one


def paths_ticks(root: list[int], leg: Callable[[int, int], int], paths: int) -> int:
    """Least total ticks of at most `paths` walks from the root meeting every place.

    Places are numbered 0..n-1: `root[i]` gives place i's ticks from the root (the nearest start),
    `leg(i, j)` the ticks between two places (symmetric).
    """
    if not root:
        return 0
    n = len(root)
    cost = [[0, *root]] + [[root[i]] + [leg(i, j) if i != j else 0 for j in range(n)] for i in range(n)]
    return tree_ticks(cost, [min(max(1, paths), n)] + [2] * n)


def loose_paths_ticks(cost: list[list[int]], paths: int, never: int) -> int:
    """Least total ticks of at most `paths` walks, each starting at any place, meeting every place.

    `cost[i][j]` gives the ticks between places i and j (symmetric; `never` or more: no walk takes that
    leg). The walks cut the places into at most `paths` paths, so their total is at least the minimum
    spanning tree less its `paths` - 1 longest edges. With a root joined to every place at the length
    `level` of the longest edge that cut keeps, the paths and `paths` root edges form a tree in which
    the root has at most `paths` neighbours and every place at most two: the degree-penalised tree
    (`tree_ticks`) less `paths` * `level` bounds the walks too, and starts from that cut tree.
    """
    n = len(cost)
    if n <= paths:
        return 0
    edges = sorted(_tree_edges(cost), reverse=True)
    level = edges[paths - 1]
    if level >= never:  # more groups of places than walks that can join them: no bound attempted
        return 0
    rooted = [[0] + [level] * n] + [[level, *row] for row in cost]
    return max(sum(edges[paths - 1:]), tree_ticks(rooted, [paths] + [2] * n) - paths * level)


def _tree_edges(cost: list[list[int]]) -> list[int]:
    """The edge weights of a minimum spanning tree of nodes 0..n-1 (Prim)."""
    best = {v: cost[0][v] for v in range(1, len(cost))}
    edges = []
    while best:
        u = min(best, key=best.__getitem__)
        edges.append(best.pop(u))
        for v in best:
            best[v] = min(best[v], cost[u][v])
    return edges


def tree_ticks(cost: list[list[int]], caps: list[int]) -> int:
    """Least cost of a spanning tree of nodes 0..n-1 in which node i has at most caps[i] neighbours (a
    lower bound: the best penalised tree over the subgradient steps). `cost` is symmetric."""
    return math.floor(_lagrangian(cost, caps) + SLACK) if len(cost) > 1 else 0


def _lagrangian(cost: list[list[int]], caps: list[int]) -> float:
    """The best penalised tree value over the subgradient steps."""
    n = len(cost)
    pi = [0.0] * n
    total, degrees = _tree(cost, pi)
    best, scale = float(total), 1.0
    rough = 2.0 * max(best, 1.0)  # a rough walk length: sets the first step sizes, nothing else
    for _ in range(ROUNDS if n <= MAX_PENALISED else 0):
        slope = [0.0 if p <= 0 and d < c else d - c for p, d, c in zip(pi, degrees, caps, strict=True)]
        norm = sum(g * g for g in slope)
        if norm == 0:  # the tree keeps every degree that a penalty could push: nothing to gain
            break
        step = scale * (rough - best) / norm
        pi = [max(0.0, p + step * g) for p, g in zip(pi, slope, strict=True)]
        total, degrees = _tree(cost, pi)
        value = total - sum(c * p for c, p in zip(caps, pi, strict=True))
        best, scale = max(best, value), scale * 0.9
    return best


def _tree(cost: list[list[int]], pi: list[float]) -> tuple[float, list[int]]:
    """Prim's minimum spanning tree under penalised costs: its weight and every node's degree."""
    n = len(cost)
    best = [cost[0][v] + pi[0] + pi[v] for v in range(n)]
    parent = [0] * n
    todo = set(range(1, n))
    degrees = [0] * n
    total = 0.0
    while todo:
        u = min(todo, key=best.__getitem__)
        todo.discard(u)
        total += best[u]
        degrees[u] += 1
        degrees[parent[u]] += 1
        row, pu = cost[u], pi[u]
        for v in todo:
            weight = row[v] + pu + pi[v]
            if weight < best[v]:
                best[v], parent[v] = weight, u
    return total, degrees
