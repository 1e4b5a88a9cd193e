"""Estimate-guided moves: hand work to another robot, trade it, reorder a robot's visits.

The blind moves (runtime.improve_moves) pick list positions at random; on a
big party almost every such list is much longer, because a list fixes the
order starts are fixed in and a step put where the starts are already later
waits for them. These moves place what they change where the estimate
(runtime.improve_estimate) likes it, among a few positions near the time the
step can start (after its learnt predecessors end, when its robot frees up):
- shift: give the robot variable of a step on the robot that ends last to
  another capable robot (an idle one first);
- trade: two steps of one process by two robots exchange robots (travel
  falls when each then works near where it already is);
- reverse: reverse a short run of one robot's steps in the list (2-opt on its
  visit order; the other robots' steps keep their places).
The estimate is consulted through `Context.schedule`; without one the
changed steps stay where they were.
"""

from __future__ import annotations

import random

from compiler import model as m
from runtime.improve_estimate import score
from runtime.improve_moves import Context, Draft, _fits_everywhere, _Rebinding, moved, var_uses, window

PLACES = 6  # positions tried per changed step
REVERSE_MAX = 4  # longest run of one robot's steps reversed
LATE_SHARE = 0.7  # how often shift and trade take a step of the robot that ends last


def _ends(d: Draft) -> dict[str, int]:
    """Each robot's last estimated end."""
    out: dict[str, int] = {}
    for spec, (t, dur) in zip(d.specs, d.slots, strict=True):
        if spec.robot:
            out[spec.robot] = max(out.get(spec.robot, 0), t + dur)
    return out


def _agent_var(d: Draft, i: int, model: m.ProcessModel) -> m.Var | None:
    """The program variable step i's robot comes from, if a variable (not a constant) gives it."""
    proc = model.processes[d.specs[i].process]
    agent = proc.agent if isinstance(proc, m.AtomicProcess) else None
    term = dict(d.links[i]).get(agent) if agent else None
    return term if isinstance(term, m.Var) else None


def reassign(d: Draft, ctx: Context, var: m.Var, robot: str) -> Draft | None:
    """The draft with `var` (a robot variable) set to `robot` everywhere, pinned; None if it cannot be."""
    counts = var_uses(d)
    uses = counts.get(var)
    if not uses or not _fits_everywhere(robot, uses, d, ctx.model):
        return None
    change = _Rebinding(d, ctx.model, var, uses, counts)
    value = m.Const(robot)
    extra = change.first_fit(value) if change.static_ok(value) else None
    return change.apply(value, extra) if extra is not None else None


def changed_ids(old: Draft, new: Draft) -> list[int]:
    """Ids of the specs a move replaced, in list order."""
    return [sid for sid, a, b in zip(new.ids, old.specs, new.specs, strict=True) if a is not b]


def settle(d: Draft, sids: list[int], ctx: Context, times: Draft) -> Draft | None:
    """Each of `sids` moved to its best place on the estimate, in turn; None if no list schedules.

    `times` gives the estimated times to aim by (the draft before the move).
    """
    if ctx.schedule is None:
        return d
    for sid in sids:
        best = _best_place(d, d.ids.index(sid), ctx, times)
        if best is None:
            return None
        d = times = best
    return d


def _best_place(d: Draft, i: int, ctx: Context, times: Draft) -> Draft | None:
    """Step i at the best of a few positions: where starts reach its earliest start or its robot's ends."""
    best: tuple[tuple, Draft] | None = None
    for j in _places(d, i, ctx, times):
        candidate = moved(d, i, j) if j != i else d
        slots = ctx.schedule(candidate.specs, candidate.ids)  # type: ignore[misc]
        if slots is not None:
            value = score(candidate.specs, slots)
            if best is None or value < best[0]:
                best = (value, candidate.with_slots(slots))
    return best[1] if best is not None else None


def _places(d: Draft, i: int, ctx: Context, times: Draft) -> list[int]:
    """Positions (in the list without step i) to try: i itself, and before its robot's steps once ready.

    Estimated starts follow the list per robot only, so what matters is
    where the step goes among its robot's other steps.
    """
    lo, hi = window(d, i, ctx)
    when = {sid: t + dur for sid, (t, dur) in zip(times.ids, times.slots, strict=True)}
    ready = max((when[p] for p in ctx.preds(d.ids[i]) if p in when), default=0)
    mine = [k for k, s in enumerate(d.specs) if s.robot == d.specs[i].robot and k != i]
    first = next((n for n, k in enumerate(mine) if when.get(d.ids[k], 0) > ready), len(mine))
    out = [i] if lo <= i <= hi else []
    for k in mine[max(first - 1, 0):first + PLACES - 1] + [len(d.specs)]:
        j = min(max(k - (k > i), lo), hi)  # before d's step k, in the list without step i
        if j not in out:
            out.append(j)
    return out


def _late_step(d: Draft, rng: random.Random, fits) -> int | None:
    """A step that `fits`: mostly one of the robot that ends last."""
    ok = [k for k in range(len(d.specs)) if fits(k)]
    if not ok:
        return None
    ends = _ends(d)
    if ends and rng.random() < LATE_SHARE:
        last = max(ends, key=lambda r: (ends[r], r))
        mine = [k for k in ok if d.specs[k].robot == last]
        if mine:
            return rng.choice(mine)
    return rng.choice(ok)


def _movable(d: Draft, k: int, ctx: Context, uses: dict) -> bool:
    """Whether step k's robot comes from a variable that another robot could fill."""
    var = _agent_var(d, k, ctx.model)
    robots = ctx.model.world.robots
    return var is not None and any(r != d.specs[k].robot and _fits_everywhere(r, uses[var], d, ctx.model)
                                   for r in robots)


def shift(d: Draft, ctx: Context, rng: random.Random) -> Draft | None:
    """Hand one robot variable's steps to another capable robot (the soonest free first), placed well."""
    uses = var_uses(d)
    i = _late_step(d, rng, lambda k: _movable(d, k, ctx, uses))
    if i is None:
        return None
    var = _agent_var(d, i, ctx.model)
    ends = _ends(d)
    others = sorted((r for r in ctx.model.world.robots if r != d.specs[i].robot),
                    key=lambda r: (ends.get(r, 0), rng.random()))
    for robot in others[:2]:
        new = reassign(d, ctx, var, robot)  # type: ignore[arg-type]
        if new is not None:
            return settle(new, changed_ids(d, new), ctx, d)
    return None


def trade(d: Draft, ctx: Context, rng: random.Random) -> Draft | None:
    """Two steps of one process by two robots swap robots, their variables' other steps too.

    When both variables' steps run the same processes in turn (two guests'
    TakeOrders), the steps also swap list places, so each robot keeps its
    timing; else the changed steps are placed anew.
    """
    i = _late_step(d, rng, lambda k: _agent_var(d, k, ctx.model) is not None)
    if i is None:
        return None
    a = _agent_var(d, i, ctx.model)
    mates = [k for k in range(len(d.specs)) if d.specs[k].process == d.specs[i].process
             and d.specs[k].robot != d.specs[i].robot and _agent_var(d, k, ctx.model) not in (None, a)]
    if not mates:
        return None
    k = rng.choice(mates)
    b = _agent_var(d, k, ctx.model)
    new = reassign(d, ctx, a, d.specs[k].robot)  # type: ignore[arg-type]
    new = reassign(new, ctx, b, d.specs[i].robot) if new is not None else None  # type: ignore[arg-type]
    if new is None:
        return None
    uses = var_uses(d)
    ours, theirs = _steps_of(uses[a]), _steps_of(uses[b])  # type: ignore[index]
    if [d.specs[x].process for x in ours] != [d.specs[x].process for x in theirs]:
        return settle(new, changed_ids(d, new), ctx, d)
    order = list(range(len(d.specs)))
    for x, y in zip(ours, theirs, strict=True):
        order[x], order[y] = y, x
    return new.permuted(order)


def _steps_of(uses: list[tuple[int, str]]) -> list[int]:
    return sorted({k for k, _ in uses})


def reverse(d: Draft, ctx: Context, rng: random.Random) -> Draft | None:
    """Reverse the order of a short run of one robot's steps (the list positions stay theirs)."""
    robots = sorted({s.robot for s in d.specs if s.robot})
    if not robots:
        return None
    robot = rng.choice(robots)
    spots = [k for k, s in enumerate(d.specs) if s.robot == robot]
    if len(spots) < 2:
        return None
    size = rng.randint(2, min(REVERSE_MAX, len(spots)))
    first = rng.randrange(len(spots) - size + 1)
    run = spots[first:first + size]
    order = list(range(len(d.specs)))
    for k, src in zip(run, reversed(run), strict=True):
        order[k] = src
    return d.permuted(order)
