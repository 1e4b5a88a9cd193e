"""The interpreter's frontier, with the parts entered on the way to each next step.

runtime.program's frontier enters Pending constructs (a guest's ServeDrink,
its Choice, the ServeByArm body) only to find the atomic Performs that may run
next, then forgets them. The constructive planner also wants those entered
parts: their must-run steps, with the instance's own variables (the HandOver
that must match the order the PickUp is picking for), are what the cheap
dead-end test (runtime.greedy_deadends) checks before committing a step.
The walk mirrors runtime.program._frontier exactly (it takes the same
parts of each node: runtime.program.frontier_parts).
"""

from __future__ import annotations

from collections.abc import Iterator

from compiler import model as m

# this walk mirrors runtime.program._frontier: the same entering and the same parts (frontier_parts)
from runtime.program import (
    NOTHING_SEEN,
    Ctx,
    Guard,
    Node,
    Pending,
    Program,
    Seen,
    Waiting,
    as_dict,
    enter,
    frontier_parts,
)
from runtime.timeline import Timeline

Entered = tuple[Node, ...]  # nodes made by entering Pending parts, outermost first


def _walk(node: Node, env: frozenset, ctx: Ctx, now: int, seen: Seen,
          entered: Entered) -> Iterator[tuple[Waiting, Entered]]:
    if isinstance(node, Waiting):
        yield node, entered
    elif isinstance(node, Pending):
        nodes, seen = enter(node, ctx, seen)
        for n in nodes:
            yield from _walk(n, env, ctx, now, seen, entered + (n,))
    elif isinstance(node, Guard):
        if ctx.holds(node.condition, max(now, node.ready.t), env) == node.expect:
            yield from _walk(node.body, env, ctx, now, seen, entered)
    else:
        for part in frontier_parts(node, env, ctx, seen):
            yield from _walk(part, env, ctx, now, seen, entered)


def frontier(program: Program, timeline: Timeline) -> list[tuple[Waiting, dict[m.Var, m.Const], Entered]]:
    """The atomic Performs that may run next, their configuration's bindings and the parts entered."""
    ctx = Ctx(program.static, timeline, consumed=len(program.steps))
    seen: dict[tuple, tuple[Waiting, dict[m.Var, m.Const], Entered]] = {}
    for node, env in program.configs:
        bound = as_dict(env)  # the configuration's own, shared by its Performs (read only)
        for w, entered in _walk(node, env, ctx, program.now, NOTHING_SEEN, ()):
            seen.setdefault((w, env), (w, bound, entered))
    return list(seen.values())
