"""Unavoidable work of a program part, one set per way it may run (Choice, If-Then-Else).

Work is a Counter of resource keys (robot loads, visits, location ticks, ...)
whose bound only grows with every count. A part that may run in several ways
keeps one work set per way: the common part in `base`, what each way adds in
`alts`. The bound of the whole program is the least bound over its ways, so
a way whose work is at least another's in every count is dropped, and when
there are too many ways, neighbours are merged into their elementwise minimum
(what both need for sure): both steps keep the bound sound.
"""

from __future__ import annotations

import functools
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field

Work = Counter  # key -> ticks or count; see runtime.bounds for the keys
MAX_WAYS = 24  # product of two parts stays ~600 sets; enough for 2x4 parties exactly


def minimum(works: list[Work]) -> Work:
    """What every work set needs: the elementwise minimum."""
    if not works:
        return Counter()
    keys = set.intersection(*(set(w) for w in works))
    return Counter({k: min(w[k] for w in works) for k in keys if min(w[k] for w in works) > 0})


def _covers(a: Work, b: Work) -> bool:
    """Whether `a` needs at least as much as `b` everywhere (then `a` never gives the lower bound)."""
    return all(a.get(k, 0) >= v for k, v in b.items())


def _undominated(alts: list[Work]) -> list[Work]:
    """Drop every way that needs at least what another needs (keep one of equal ones)."""
    alts = sorted(alts, key=lambda w: (len(w), sum(w.values())))
    kept: list[Work] = []
    for w in alts:
        if not any(_covers(w, k) for k in kept):
            kept.append(w)
    return kept


@functools.lru_cache(maxsize=1 << 16)
def _text(key: tuple) -> str:
    """A key as text that does not depend on hashing (sets of places sorted): merges are reproducible."""
    return repr(tuple(sorted(k) if isinstance(k, frozenset) else k for k in key))


def _merged(alts: list[Work]) -> list[Work]:
    """Halve the ways by merging neighbours with similar keys into their minimum."""
    alts = sorted(alts, key=lambda w: sorted(map(_text, w)))
    return [minimum(alts[i:i + 2]) for i in range(0, len(alts), 2)]


@dataclass
class Ways:
    """The work of a program part: `base` in every way, plus one of `alts`."""

    base: Work = field(default_factory=Counter)
    alts: list[Work] = field(default_factory=lambda: [Counter()])

    @classmethod
    def of(cls, alternatives: list[Ways]) -> Ways:
        """One of several parts runs (Choice, If-Then-Else)."""
        full = [w.base + a for w in alternatives for a in w.alts] or [Counter()]
        base = minimum(full)
        return cls(base, [])._settle([w - base for w in full])

    def then(self, other: Ways) -> Ways:
        """This part and `other` both run."""
        alts = [a + b for a in self.alts for b in other.alts]
        return Ways(self.base + other.base, [])._settle(alts)

    def _settle(self, alts: list[Work]) -> Ways:
        """Move what all ways share into base; drop dominated ways; merge down to MAX_WAYS."""
        alts = _undominated(alts)
        while len(alts) > MAX_WAYS:
            alts = _undominated(_merged(alts))
        common = minimum(alts)
        self.base = self.base + common
        self.alts = [a - common for a in alts]
        return self

    def __iter__(self) -> Iterator[Work]:
        """Every way's full work."""
        return (self.base + a for a in self.alts)
