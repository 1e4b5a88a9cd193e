"""Per-model memos: derived tables the planners ask for at every step, computed once per model.

Models are plain mutable dataclasses (not hashable by value), so a memo keys
on the model's id and keeps the model itself beside the value: a hit counts
only when it is the same object, and a recycled id cannot return a stale
table. A memo holds at most a few dozen models (tests build hundreds).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

from compiler import model as m

T = TypeVar("T")
MAX_MODELS = 32


def per_model(compute: Callable[..., T]) -> Callable[..., T]:
    """`compute(model, *keys)`, remembered per model object and hashable extra keys."""
    memo: dict[tuple, tuple[m.ProcessModel, T]] = {}

    @functools.wraps(compute)
    def cached(model: m.ProcessModel, *keys) -> T:
        hit = memo.get((id(model), *keys))
        if hit is None or hit[0] is not model:
            if len(memo) > MAX_MODELS:
                memo.clear()
            hit = memo[(id(model), *keys)] = (model, compute(model, *keys))
        return hit[1]

    return cached


def by_identity(memo: dict, key: object, owner: object, compute: Callable[[], T], cap: int) -> T:
    """`compute()`, remembered under `key` while `owner` (whose id is in the key) is the same object.

    For values derived from objects that are equal by value but many (fact
    sets, program nodes): a lookup by value would compare them in full. The
    entry keeps `owner` alive, so its id cannot be reused for another object;
    a table past `cap` entries starts afresh.
    """
    hit = memo.get(key)
    if hit is not None and hit[0] is owner:
        return hit[1]
    value = compute()
    if len(memo) >= cap:
        memo.clear()
    memo[key] = (owner, value)
    return value
