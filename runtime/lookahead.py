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
pruned replay fails.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from compiler import model as m
from runtime import program as pg
from runtime.baseline_prune import timed_musts
from runtime.plan import PlanStep
from runtime.timeline import same_value

log = logging.getLogger(__name__)

MAX_MUSTS = 100_000  # nodes whose must-run Performs are remembered

@dataclass
class Lookahead:
    """The whole plan, to judge readings by the steps still to come (a `progress` keep hook)."""

    model: m.ProcessModel
    steps: Sequence[PlanStep]  # in the order progress consumes them
    pruned: int = 0  # readings dropped so far
    _later: dict[str, list[tuple[int, PlanStep]]] = field(default_factory=dict)
    _answers: dict[tuple, bool] = field(default_factory=dict)  # (process, ready, values, i) -> matched
    _envs: dict[frozenset, dict] = field(default_factory=dict)  # bindings as dicts, this step
    _must_memo: dict[int, tuple] = field(default_factory=dict)  # node id -> (node, its timed musts)

    def __post_init__(self) -> None:
        for i, s in enumerate(self.steps):
            self._later.setdefault(s.process, []).append((i, s))
        self._outputs = {p.uri: {x.uri for x in p.outputs} for p in self.model.atomic}

    def __call__(self, configs: tuple[pg.Config, ...], i: int) -> tuple[pg.Config, ...]:
        """The readings after step `i` that later steps can finish (all of them if none can)."""
        self._answers, self._envs = {}, {}  # readings share most musts: each question once per step
        kept = tuple(c for c in configs if not self.doomed(c, i))
        if not kept:
            return configs  # the replay fails anyway; let the plain one say where
        self.pruned += len(configs) - len(kept)
        return kept

    def doomed(self, config: pg.Config, i: int) -> bool:
        """Whether some Perform the reading must run matches no step after step `i`."""
        node, env = config
        bound = self._envs.get(env)
        if bound is None:
            bound = self._envs[env] = dict(env)
        return any(not self._matched(p, ready, bound, i) for p, ready in self._musts(node))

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

    def _matched(self, perform: m.Perform, ready: int, bound: dict, i: int) -> bool:
        want = [(uri, t if isinstance(t, m.Const) else bound.get(t)) for uri, t in perform.args]
        want = [(uri, v) for uri, v in want if v is not None]
        key = (perform.process, ready, tuple(want), i)
        answer = self._answers.get(key)
        if answer is None:
            answer = self._answers[key] = self._search(perform.process, ready, want, i)
        return answer

    def _search(self, process: str, ready: int, want: list[tuple[str, m.Const]], i: int) -> bool:
        """Whether a step after step `i`, starting at `ready` or later, fits the bound values."""
        outputs = self._outputs.get(process, set())
        for j, step in self._later.get(process, ()):
            if j > i and step.start >= ready and _fits(step, want, outputs):
                return True
        return False


def _fits(step: PlanStep, want: list[tuple[str, m.Const]], outputs: set[str]) -> bool:
    """Whether the step's arguments agree with the bound values (unreported outputs agree)."""
    values = dict(step.args)
    for uri, v in want:
        got = values.get(uri)
        if got is None and uri not in outputs or got is not None and not same_value(got, v):
            return False
    return True
