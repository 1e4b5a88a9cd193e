"""The moves the local search draws from, by name, and how often it draws each."""

from __future__ import annotations

import random
from collections.abc import Callable

from runtime.improve_moves import Context, Draft, rebind, rebind_and_relocate, relocate
from runtime.improve_shift import reverse, shift, trade

MoveFn = Callable[[Draft, Context, random.Random], "Draft | None"]
MOVES: dict[str, MoveFn] = {"relocate": relocate, "rebind": rebind, "rebind+relocate": rebind_and_relocate,
                            "shift": shift, "trade": trade, "reverse": reverse}
# blind moves are cheap (one estimate) but rarely pay on big lists; guided ones cost a few estimates
WEIGHTS: dict[str, float] = {"relocate": 0.4, "rebind": 0.1, "rebind+relocate": 0.05,
                             "shift": 0.1, "trade": 0.05, "reverse": 0.3}


def create_move(name: str) -> MoveFn:
    """The move function registered under `name`."""
    try:
        return MOVES[name]
    except KeyError:
        raise ValueError(f"unknown move {name!r} (known: {', '.join(MOVES)})") from None
