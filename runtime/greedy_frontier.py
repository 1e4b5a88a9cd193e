"""The interpreter's frontier, with the parts entered on the way to each next step.

runtime.program's frontier enters Pending constructs (a guest's ServeDrink,
its Choice, the ServeByArm body) only to find the atomic Performs that may run
next, then forgets them. The constructive planner also wants those entered
parts: their must-run steps, with the instance's own variables (the HandOver
that must match the order the PickUp is picking for), are what the cheap
dead-end test (runtime.greedy_deadends) checks before committing a step.
The walk mirrors runtime.program._frontier exactly.
"""

from __future__ import annotations

from collections.abc import Iterator

from compiler import model as m

# the interpreter's entering and final test are private there; this walk must mirror _frontier
from runtime.program import (
    NOTHING_SEEN,
    AnyOrd,
    Ctx,
    Guard,
    Node,
    Par,
    Pending,
    Program,
    Seen,
    Seq,
    Waiting,
    _advances,
    _complete,
    end,
    enter,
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
        for part in _parts(node, env, ctx, seen):
            yield from _walk(part, env, ctx, now, seen, entered)


def _parts(node: Node, env: frozenset, ctx: Ctx, seen: Seen) -> list[Node]:
    """The parts of a Seq, Par or Any-Order that may hold next steps (as runtime.program does)."""
    if isinstance(node, Par):
        return list(node.branches)
    if isinstance(node, Seq):
        return [node.current, *node.detached, *_advances(node, env, ctx, seen)]
    if isinstance(node, AnyOrd):
        parts = [node.current] if node.current is not None else []
        if node.current is None or _complete(node.current, env, ctx, seen):
            parts += [Pending(c, node.tag, end(node)) for c in node.pending]
        return parts
    return []


def frontier(program: Program, timeline: Timeline) -> list[tuple[Waiting, dict[m.Var, m.Const], Entered]]:
    """The atomic Performs that may run next, their configuration's bindings and the parts entered."""
    ctx = Ctx(program.static, timeline, consumed=len(program.steps))
    seen: dict[tuple, tuple[Waiting, dict[m.Var, m.Const], Entered]] = {}
    for node, env in program.configs:
        bound = dict(env)  # one per configuration, shared by its Performs (read only): big on big parties
        for w, entered in _walk(node, env, ctx, program.now, NOTHING_SEEN, ()):
            seen.setdefault((w, env), (w, bound, entered))
    return list(seen.values())
