"""Plan a party too big for the planner a few branches at a time (a rolling horizon).

The planners find no first plan for the whole program of a big party (three
robots and six guests: none within minutes). When the planner gives up, the
executive plans only the first `n` branches of the remaining program's
top-level Split-Join (opened from the goal Perform if need be), branches
already under way first, and executes that; every later round takes the
next branches. The steps are then only a legal beginning of the goal, so the
combined check skips its "complete" part until the last branches are in.
"""

from __future__ import annotations

from compiler import model as m
from runtime.degrade import opened, with_body
from runtime.residual import Residual

SPLITS = (m.SplitJoin, m.Split, m.AnyOrder)


def branches(res: Residual) -> int:
    """How many top-level branches the remaining program has (1 when it is no Split-Join)."""
    return top_branches(res.model, res.remaining)


def top_branches(model: m.ProcessModel, body: m.Construct | None) -> int:
    """How many top-level branches a composite's body has, opened from a Perform if need be."""
    top = opened(model, body)
    return len(top.children) if isinstance(top, SPLITS) else 1


def first_branches(res: Residual, n: int, fresh: set[tuple[str, ...]]) -> Residual:
    """The residual cut to `n` top-level branches (under way first, then document order)."""
    top = opened(res.model, res.remaining)
    if not isinstance(top, SPLITS) or len(top.children) <= n:
        return res
    started = [c for c in top.children if not _fresh(c, fresh)]
    rest = [c for c in top.children if _fresh(c, fresh)]
    kept = (started + rest)[:n]
    return with_body(res, kept[0] if len(kept) == 1 else type(top)(top.uri, tuple(kept)))


def top_processes(model: m.ProcessModel, goal: m.Goal) -> set[tuple[str, ...]]:
    """What each top-level branch of the goal performs: a residual branch still doing all that is fresh."""
    top = getattr(model.process(goal.process), "body", None)
    return {_performs(c) for c in (top.children if isinstance(top, SPLITS) else ())}


def _performs(c: m.Construct) -> tuple[str, ...]:
    return tuple(x.process for x in m.walk(c) if isinstance(x, m.Perform))


def _fresh(c: m.Construct, fresh: set[tuple[str, ...]]) -> bool:
    return _performs(c) in fresh
