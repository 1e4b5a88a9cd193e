"""Which visits surely come before which: the children of a Sequence run one after another.

A visit is the work key ("node", who, places, path): the drive of the step at
`path`, by robot or robot variable `who`, to one of `places`. Every visit of
an earlier child of a Sequence ends before any visit of a later child starts,
in every way the program runs, so each way of the Sequence gets the keys
("before", a, b) for those pairs (a and b the visits' keys without "node").
Only pairs that may fall on one robot are kept: two named robots walk apart.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from runtime.bound_options import Ways, Work

MAX_PAIRS = 400  # per pair of ways; beyond it the pairs are left out (the bound only gets weaker)


def visits(work: Work) -> list[tuple]:
    """The visits of one way (their keys without "node")."""
    return [k[1:] for k in work if k[0] == "node"]


def ordered(first: Ways, second: Ways, done: Callable[[tuple], bool] = lambda visit: True) -> Ways:
    """`first.then(second)`, each way with the precedences of `first`'s visits before `second`'s (only
    the visits `done` says end before `second` starts: not those a Split released)."""
    if not any(visits(w) for w in first) or not any(visits(w) for w in second):
        return first.then(second)
    combined = []
    for a in first:
        for b in second:
            combined.append(Ways(a + b + _pairs([v for v in visits(a) if done(v)], visits(b))))
    return Ways.of(combined)


def _pairs(earlier: list[tuple], later: list[tuple]) -> Work:
    """The precedence keys of every earlier visit before every later one on a possibly common robot."""
    if len(earlier) * len(later) > MAX_PAIRS:
        return Counter()
    return Counter({("before", a, b): 1 for a in earlier for b in later
                    if not (isinstance(a[0], str) and isinstance(b[0], str) and a[0] != b[0])})
