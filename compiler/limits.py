"""Grounding-size guard: estimate the ground actions an encoding implies, refuse absurd ones.

Planners ground every lifted action over the objects of its parameter
types; a process with many object inputs (or a huge world) multiplies out to
more actions than memory holds, and the planner dies by the OOM killer with
no message. `check_ground_size` estimates that number from the intermediate
model alone, before unified-planning sees anything, the same way the
encodings build actions (compiler/encodings/actions.py, pc.py, htn.py):

- one lifted action per atomic process (htn) or per Perform step of the
  expanded goal program (flat, classical);
- its parameters: every process parameter, one hardware item per required
  capability, and the `from` location of a travelling process;
- candidates per parameter: the world's instances of its class (at least
  one); data parameters take the values bound to them (counted as one);
- classical: one variant per combination of conditional results (2^k).

Static binary preconditions (relations no process changes) cut the pairs
they join to the facts that exist, as a grounder's static pruning does;
everything else counts in full, so the estimate errs high.
"""

from __future__ import annotations

import logging
import math
import os
from collections import Counter
from collections.abc import Callable
from functools import cache

from compiler import model as m
from compiler.errors import TooLarge, UsageError

log = logging.getLogger(__name__)

MAX_TICKS = 10**6
"""Longest duration in ticks: aries rejects larger integers (MAX_INT of compiler/encodings/common.py)."""
MAX_GROUND_ENV = "OWLSPLAN_MAX_GROUND"
DEFAULT_MAX_GROUND = 500_000_000
"""Ten times what the generated party with 8 robots and 30 guests needs (flat: ~5.0e7, htn: ~3.6e6)."""


def max_ground() -> int:
    """Return the grounding cap, from OWLSPLAN_MAX_GROUND if set."""
    raw = os.environ.get(MAX_GROUND_ENV)
    if raw is None:
        return DEFAULT_MAX_GROUND
    try:
        cap = int(float(raw))
    except (ValueError, OverflowError):  # "lots", "inf"
        cap = 0
    if cap <= 0:
        raise UsageError(f"{MAX_GROUND_ENV}={raw!r} is not a positive number of ground actions; "
                         f"unset it or give e.g. {DEFAULT_MAX_GROUND}")
    return cap


def check_ground_size(model: m.ProcessModel, goal: m.Goal, encoding: str, where: str) -> int:
    """Estimate the ground actions of `encoding`; TooLarge past the cap. Return the estimate."""
    size = estimate_ground_actions(model, goal, encoding)
    cap = max_ground()
    log.info("grounding estimate (%s): ~%s ground actions (limit %s)", encoding, _show(size), cap)
    if size > cap:
        raise TooLarge(f"{where}: problem too large: ~{_show(size)} ground actions (limit {cap}; "
                       f"raise {MAX_GROUND_ENV} or shrink the world)")
    return size


def estimate_ground_actions(model: m.ProcessModel, goal: m.Goal, encoding: str) -> int:
    """Estimate the ground actions a planner would build for `goal` in `encoding`."""
    ground = _Grounding(model)
    if encoding == "htn":
        return sum(ground.action(p, frozenset()) for p in _reachable_atomic(model, goal.process))
    per_step = ground.classical if encoding == "classical" else ground.action
    bound = frozenset(uri for uri, term in goal.inputs if isinstance(term, m.Const))
    return _Steps(model, per_step).count(goal.process, bound)


def _show(n: int) -> str:
    """Exact below a million, else two significant digits (4^50 has 31 of them)."""
    return str(n) if n < 1_000_000 else f"{float(n):.1e}" if n < 1e300 else f"10^{len(str(n)) - 1}"


class _Grounding:
    """Candidate objects per parameter, joined by static relations, per atomic process."""

    def __init__(self, model: m.ProcessModel) -> None:
        self.world = model.world
        self.hardware = [h for r in self.world.robots.values() for h in r.hardware]
        self.facts = Counter(a.predicate for a in self.world.facts if len(a.args) == 2)
        changed = {e.atom.predicate for p in model.processes.values() for r in p.results for e in r.effects}
        self.static = {pred for pred in self.facts if pred not in changed}
        self.candidates = cache(self._candidates)

    def _candidates(self, cls: str) -> int:
        if cls.startswith(m.XSD):
            return 1  # data values come from bindings, one at a time
        return max(1, len(self.world.instances(cls)))

    def action(self, proc: m.AtomicProcess, bound: frozenset[str]) -> int:
        """Parameter groups joined by static facts, times hardware items and the travel origin."""
        sizes = {p.uri: 1 if p.uri in bound else self.candidates(p.type) for p in proc.parameters}
        total = self._joined(proc, sizes)
        robots = max(1, len(self.world.robots))
        for cls in proc.requires:  # items of that class per robot (mounted is static)
            total *= max(1.0, sum(cls in h.types for h in self.hardware) / robots)
        if proc.duration.travel_to is not None:
            total *= max(1, len(self.world.locations))
        return math.ceil(total)

    def _joined(self, proc: m.AtomicProcess, sizes: dict[str, int]) -> float:
        """Product of candidates, each static binary precondition cutting its pair to its facts."""
        group = {uri: uri for uri in sizes}  # union-find over parameters
        size: dict[str, float] = {uri: float(n) for uri, n in sizes.items()}

        def root(u: str) -> str:
            while group[u] != u:
                u = group[u]
            return u
        for a, b, pred in self._static_pairs(proc.preconditions, sizes):
            ra, rb = root(a), root(b)
            joined = size[ra] * (size[rb] if ra != rb else 1.0)
            cut = joined * min(1.0, self.facts[pred] / (sizes[a] * sizes[b]))
            group[rb], size[ra] = ra, max(1.0, cut)
        return math.prod(size[u] for u in sizes if root(u) == u)

    def _static_pairs(self, cond: m.Condition, sizes: dict[str, int]) -> list[tuple[str, str, str]]:
        """(param, param, predicate) of the positive static binary atoms a precondition requires."""
        parts = cond.args if isinstance(cond, m.And) else (cond,)
        return [(x.args[0].id, x.args[1].id, x.predicate) for x in parts
                if isinstance(x, m.Atom) and x.predicate in self.static and len(x.args) == 2
                and all(isinstance(t, m.Var) and t.id in sizes for t in x.args)]

    def classical(self, proc: m.AtomicProcess, bound: frozenset[str]) -> int:
        """Classical actions come in one variant per combination of conditional results."""
        conditional = sum(r.condition != m.TRUE for r in proc.results)
        return self.action(proc, bound) * 2 ** conditional


def _performs(proc: m.AtomicProcess | m.CompositeProcess) -> list[m.Perform]:
    """The Performs of a composite's body, one entry per Perform."""
    if not isinstance(proc, m.CompositeProcess) or proc.body is None:
        return []
    return [c for c in m.walk(proc.body) if isinstance(c, m.Perform)]


def _reachable_atomic(model: m.ProcessModel, root: str) -> list[m.AtomicProcess]:
    """Atomic processes reachable from `root` through Performs (each once)."""
    seen: set[str] = set()
    todo, found = [root], []
    while todo:
        uri = todo.pop()
        if uri in seen or uri not in model.processes:
            continue  # undefined ones are reported by the encodings
        seen.add(uri)
        proc = model.process(uri)
        if isinstance(proc, m.AtomicProcess):
            found.append(proc)
        todo += [c.process for c in _performs(proc)]
    return found


class _Steps:
    """Ground actions of the expanded program: one lifted action per Perform step.

    A step's parameter bound to an individual (directly, or through the
    composite's own bound inputs) has one candidate: the flat encodings tie
    it by an equality precondition. Memoised per (process, bound inputs), so
    composites performed 2^k times cost k calls, not 2^k.
    """

    def __init__(self, model: m.ProcessModel, per_step: Callable[[m.AtomicProcess, frozenset[str]], int]):
        self.model, self.per_step = model, per_step
        self.memo: dict[tuple[str, frozenset[str]], int] = {}
        self.active: set[str] = set()

    def count(self, uri: str, bound: frozenset[str]) -> int:
        key = (uri, bound)
        if key in self.memo:
            return self.memo[key]
        if uri not in self.model.processes or uri in self.active:
            return 0  # recursion is refused by the flat encodings themselves
        proc = self.model.process(uri)
        if isinstance(proc, m.AtomicProcess):
            return self.memo.setdefault(key, self.per_step(proc, bound))
        self.active.add(uri)
        total = sum(self.count(c.process, _bound_args(c, bound)) for c in _performs(proc))
        self.active.discard(uri)
        return self.memo.setdefault(key, total)


def _bound_args(perform: m.Perform, outer: frozenset[str]) -> frozenset[str]:
    """Inputs of the performed process bound to an individual, or to a bound outer input."""
    return frozenset(uri for uri, t in perform.args
                     if isinstance(t, m.Const) or (isinstance(t, m.Var) and t.id in outer))
