"""Drop readings of a complete plan that its remaining steps can never finish.

The interpreter (runtime.program) keeps every reading of the steps so far:
which guest's PickUp a PickUp step is, say. On big plans these multiply,
because the step that settles the question (the Deliver naming guest and
drink) comes much later. When the whole plan is known, a reading can be
judged now: every atomic Perform it must still run, with the values it has
bound, needs a later step of that process with those values. A reading
without one is doomed; dropping it never changes the verdict, since an
accepting run consists of readings that are not doomed.

Only the verdict is safe this way: which violation is reported first depends
on the readings kept, so runtime.validate replays without pruning when the
pruned replay fails. Readings the steps settle late can still multiply past
any budget (k PickUps in flight, each for any of several guests), so a
caller may set a deadline: past it the hook raises OutOfTime. A `cap` keeps
only the first readings that are not doomed: a capped replay that ends
finished still proves the plan valid (a kept reading is an execution), one
that fails proves nothing.
"""

from __future__ import annotations

import copy
import itertools
import logging
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from compiler import model as m
from runtime import program as pg
from runtime.baseline_prune import timed_musts
from runtime.plan import PlanStep
from runtime.timeline import same_value

log = logging.getLogger(__name__)

MAX_MUSTS = 100_000  # nodes whose must-run Performs are remembered
MAX_LASTS = 500_000  # must questions remembered (past it, the table starts afresh at the next step)


class OutOfTime(Exception):
    """The replay passed the Lookahead's deadline."""


@dataclass
class Lookahead:
    """The whole plan, to judge readings by the steps still to come (a `progress` keep hook)."""

    model: m.ProcessModel
    steps: Sequence[PlanStep]  # in the order progress consumes them
    pruned: int = 0  # readings dropped so far
    deadline: float = math.inf  # time.monotonic() past which judging a reading raises OutOfTime
    cap: int | None = None  # readings kept per step, at most
    cut: int = 0  # readings dropped by the cap so far (not doomed, just beyond it)
    _later: dict[str, list[tuple[int, PlanStep]]] = field(default_factory=dict)
    # (process, ready, values) -> index of the last step that fits (-1: none); the same for every i
    _lasts: dict[tuple, int] = field(default_factory=dict)
    _must_memo: dict[int, tuple] = field(default_factory=dict)  # node id -> (node, its timed musts)

    def __post_init__(self) -> None:
        for i, s in enumerate(self.steps):
            self._later.setdefault(s.process, []).append((i, s))
        self._outputs = {p.uri: {x.uri for x in p.outputs} for p in self.model.atomic}

    def again(self, cap: int | None = None) -> Lookahead:
        """The hook for another replay of the same steps: no readings counted, the tables shared."""
        other = copy.copy(self)
        other.pruned, other.cut, other.cap = 0, 0, cap
        return other

    def __call__(self, configs: tuple[pg.Config, ...], i: int) -> tuple[pg.Config, ...]:
        """The readings after step `i` that later steps can finish (all of them if none can)."""
        if len(self._lasts) >= MAX_LASTS:
            self._lasts.clear()
        kept = tuple(c for c in configs if not self.doomed(c, i))
        if not kept:
            return configs  # the replay fails anyway; let the plain one say where
        self.pruned += len(configs) - len(kept)
        if self.cap is not None and len(kept) > self.cap:
            self.cut += len(kept) - self.cap
            kept = kept[:self.cap]
        return kept

    def viable(self, node: pg.Node, env: frozenset, i: int) -> bool:
        """Whether later steps can still finish a part of a reading (progress's early test).

        A part's musts are the reading's too, so a part that is not viable dooms
        the reading: dropping it early drops exactly what `__call__` would.
        """
        if self.doomed((node, env), i):
            self.pruned += 1
            return False
        return True

    def doomed(self, config: pg.Config, i: int) -> bool:
        """Whether some Perform the reading must run matches no step after step `i`."""
        if time.monotonic() > self.deadline:
            raise OutOfTime
        node, env = config
        bound = pg.as_dict(env)
        return any(self._last(p, ready, bound) <= i for p, ready in self._musts(node))

    def _musts(self, node: pg.Node) -> tuple[tuple[m.Perform, int], ...]:
        """timed_musts of a node, remembered per node (readings share their untouched parts)."""
        hit = self._must_memo.get(id(node))
        if hit is not None and hit[0] is node:
            return hit[1]
        musts = tuple(self._compose(node))
        if len(self._must_memo) >= MAX_MUSTS:
            self._must_memo.clear()
        self._must_memo[id(node)] = (node, musts)  # keeps the node alive: its id stays its own
        return musts

    def _compose(self, node: pg.Node) -> Iterator[tuple[m.Perform, int]]:
        """timed_musts, its parts' shares remembered (only a reading's changed path is new)."""
        if isinstance(node, pg.Seq):
            parts: tuple[pg.Node, ...] = (node.current, *node.detached)
            rest = pg.Seq(node.uri, pg.Empty(pg.Mark()), node.rest)  # its rest, ready at 0
        elif isinstance(node, pg.Par):
            parts, rest = node.branches, None
        elif isinstance(node, pg.Guard):
            parts, rest = (node.body,), None
        else:
            return timed_musts(node, self.model)
        return itertools.chain(*(self._musts(p) for p in parts),
                               timed_musts(rest, self.model) if rest is not None else ())

    def _last(self, perform: m.Perform, ready: int, bound: dict) -> int:
        """The index of the last step that could run the Perform: it is matched after step i if > i."""
        want = tuple((uri, t if isinstance(t, m.Const) else bound.get(t)) for uri, t in perform.args)
        key = (perform.process, ready, want)
        last = self._lasts.get(key)
        if last is None:
            last = self._lasts[key] = self._search(perform.process, ready,
                                                   [(u, v) for u, v in want if v is not None])
        return last

    def _search(self, process: str, ready: int, want: list[tuple[str, m.Const]]) -> int:
        """The last step starting at `ready` or later that fits the bound values (-1: none)."""
        outputs = self._outputs.get(process, set())
        for j, step in reversed(self._later.get(process, ())):
            if step.start >= ready and _fits(step, want, outputs):
                return j
        return -1


def _fits(step: PlanStep, want: list[tuple[str, m.Const]], outputs: set[str]) -> bool:
    """Whether the step's arguments agree with the bound values (unreported outputs agree)."""
    values = dict(step.args)
    for uri, v in want:
        got = values.get(uri)
        if got is None and uri not in outputs or got is not None and not same_value(got, v):
            return False
    return True
