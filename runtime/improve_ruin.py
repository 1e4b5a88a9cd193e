"""Ruin and recreate: change the plan's set of steps, not only their order and values.

Relocate and rebind keep the steps a plan has, so a Choice stays in the
branch the first plan took and a loop keeps its pass count. This move
removes the steps of one scope instance (runtime.improve_scopes: a
composite run or a Choice branch; the instance is the picked step and the
scope's steps linked to it through shared variables), replays the rest and
lets the replay's repair append what the program still needs. Ruining a
branch forbids the rebuild its Performs, so another branch is taken (and a
second instance of the same branch now and then goes along: serving two
guests one way may pay where one does not). The rebuilt steps come last
(the replay appends them), so each then goes to its cheapest place on the
estimate ("best insertion"); the search's walk and exact replay follow.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass

from compiler import model as m
from runtime.improve_estimate import Estimator, score
from runtime.improve_moves import Context, Draft, critical_chain, moved, window
from runtime.improve_replay import Decoded, Replayer
from runtime.improve_scopes import Scope, Table
from runtime.program import INSTANCE

PAIR_SHARE = 0.5  # how often a branch switch takes a second instance of the same branch along
BRANCH_SHARE = 0.5  # how often the ruin switches a Choice branch (when the plan has one) rather than a run


@dataclass(frozen=True)
class Ruin:
    """Steps to remove (indices in the current replay) and the Perform URIs the rebuild may not match."""

    remove: frozenset[int]
    forbid: frozenset[str] = frozenset()
    excused: frozenset[str] = frozenset()  # Performs of the scope (all of a Choice's children)


def pick_ruin(d: Decoded, table: Table, rng: random.Random) -> Ruin | None:
    """A scope instance to remove: mostly a Choice branch to switch, else any step's run; None if none."""
    scopes = [table.get(uri, ()) for uri in d.performs]
    switchable = [k for k, own in enumerate(scopes) if any(s.is_branch and s.forbid for s in own)]
    if switchable and rng.random() < BRANCH_SHARE:
        k = _pick_step(d, switchable, rng)
        scope = rng.choice([s for s in scopes[k] if s.is_branch and s.forbid])
    else:
        k = _pick_step(d, [k for k, own in enumerate(scopes) if own], rng)
        if k < 0:
            return None
        scope = rng.choice(scopes[k])
    group = instance(d, k, scope)
    if scope.is_branch and rng.random() < PAIR_SHARE:
        rest = [j for j in range(len(d.steps)) if j not in group and d.performs[j] in scope.performs]
        if rest:
            group |= instance(d, rng.choice(rest), scope)
    return Ruin(frozenset(group), scope.forbid, scope.performs | scope.others)


def _pick_step(d: Decoded, among: list[int], rng: random.Random) -> int:
    """One of `among`: from the critical chain half the time (when it has one); -1 if none."""
    if not among:
        return -1
    chain = set(critical_chain(tuple((s.start, s.duration) for s in d.steps))) & set(among)
    if chain and rng.random() < 0.5:
        return rng.choice(sorted(chain))
    return rng.choice(among)


def instance(d: Decoded, k: int, scope: Scope) -> set[int]:
    """Step k and the steps of the scope linked to it through the variables or instance tags they share.

    A variable's id carries the tags of the instances that renamed it (the
    interpreter's INSTANCE suffixes), so two steps of one composite run share
    a tag even when they share no variable (B3's procedures).
    """
    inside = [j for j, uri in enumerate(d.performs) if uri in scope.performs]
    keys = {j: _keys(d.links[j]) for j in inside}
    users: dict[object, list[int]] = {}
    for j in inside:
        for key in keys[j]:
            users.setdefault(key, []).append(j)
    group, todo = {k}, [k]
    while todo:
        j = todo.pop()
        for key in keys.get(j, _keys(d.links[j])):
            for other in users.get(key, []):
                if other not in group:
                    group.add(other)
                    todo.append(other)
    return group


def _keys(terms: tuple[tuple[str, m.Term], ...]) -> set[object]:
    """The variables of a step's matched terms and the instance tags in their ids."""
    out: set[object] = set()
    for _, term in terms:
        if isinstance(term, m.Var):
            out.add(term)
            out.update(("tag", tag) for tag in term.id.split(INSTANCE)[1:])
    return out


@dataclass
class Rebuilder:
    """Replays a ruined list and puts the rebuilt steps where the estimate likes them best."""

    replayer: Replayer
    estimator: Estimator
    context: Context
    fresh: Callable[[], int]  # a new step id

    def rebuild(self, current: Decoded, ids: list[int], ruin: Ruin) -> Draft | None:
        """The current list without the ruined steps, rebuilt and best-inserted; None if it cannot be."""
        kept = [j for j in range(len(current.steps)) if j not in ruin.remove]
        if len(kept) == len(current.steps):
            return None
        first = min(ruin.remove)
        d = self.replayer.decode([current.steps[j] for j in kept], current, first, forbid=ruin.forbid,
                                 excused=ruin.excused)
        if d is None or not d.completed:
            return None
        new_ids = [ids[kept[o]] if o >= 0 else self.fresh() for o in d.origin]
        fresh = [sid for sid, o in zip(new_ids, d.origin, strict=True) if o < 0]
        self.estimator.learn(d, new_ids, current=False, only=frozenset(fresh))
        draft = Draft.of(d, new_ids)
        for sid in fresh:
            draft = self.best_insertion(draft, sid)
        return draft

    def best_insertion(self, draft: Draft, sid: int) -> Draft:
        """The draft with step `sid` moved to the place the estimate scores best (the first on ties)."""
        i = draft.ids.index(sid)
        lo, hi = window(draft, i, self.context)
        best: tuple[tuple, Draft] | None = None
        for j in range(lo, hi + 1):
            candidate = moved(draft, i, j)
            slots = self.estimator.schedule(candidate.specs, candidate.ids)
            if slots is None:
                continue
            value = score(candidate.specs, slots)
            if best is None or value < best[0]:
                best = (value, candidate.with_slots(slots))
        return best[1] if best is not None else draft
