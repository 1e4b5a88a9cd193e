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

import logging
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from compiler import model as m
from runtime import program as pg
from runtime.plan import PlanStep
from runtime.timeline import same_value

log = logging.getLogger(__name__)

MANDATORY = (m.Sequence, m.SplitJoin, m.Split, m.AnyOrder)  # constructs whose parts all run


def _construct_musts(c: m.Construct, model: m.ProcessModel) -> Iterator[m.Perform]:
    """Atomic Performs a construct not entered yet runs whatever it chooses."""
    if isinstance(c, m.Perform):
        if isinstance(model.processes.get(c.process), m.AtomicProcess):
            yield c
    elif isinstance(c, MANDATORY):
        for x in c.children:
            yield from _construct_musts(x, model)


def musts(node: pg.Node, model: m.ProcessModel) -> Iterator[tuple[m.Perform, int]]:
    """(atomic Perform, earliest start) pairs the node must still run, as far as known now."""
    if isinstance(node, pg.Waiting):
        yield node.perform, node.ready.t
    elif isinstance(node, pg.Pending):
        yield from ((p, node.ready.t) for p in _construct_musts(node.construct, model))
    elif isinstance(node, pg.Seq):
        for part in (node.current, *node.detached):
            yield from musts(part, model)
        yield from ((p, 0) for c, _ in node.rest for p in _construct_musts(c, model))
    elif isinstance(node, pg.Par):
        for b in node.branches:
            yield from musts(b, model)
    elif isinstance(node, pg.AnyOrd):
        if node.current is not None:
            yield from musts(node.current, model)
        yield from ((p, 0) for c in node.pending for p in _construct_musts(c, model))
    elif isinstance(node, pg.Guard):  # the reading chose this part: its body must run
        yield from musts(node.body, model)


@dataclass
class Lookahead:
    """The whole plan, to judge readings by the steps still to come (a `progress` keep hook)."""

    model: m.ProcessModel
    steps: Sequence[PlanStep]  # in the order progress consumes them
    pruned: int = 0  # readings dropped so far
    _later: dict[str, list[tuple[int, PlanStep]]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for i, s in enumerate(self.steps):
            self._later.setdefault(s.process, []).append((i, s))
        self._outputs = {p.uri: {x.uri for x in p.outputs} for p in self.model.atomic}

    def __call__(self, configs: tuple[pg.Config, ...], i: int) -> tuple[pg.Config, ...]:
        """The readings after step `i` that later steps can finish (all of them if none can)."""
        kept = tuple(c for c in configs if not self.doomed(c, i))
        if not kept:
            return configs  # the replay fails anyway; let the plain one say where
        self.pruned += len(configs) - len(kept)
        return kept

    def doomed(self, config: pg.Config, i: int) -> bool:
        """Whether some Perform the reading must run matches no step after step `i`."""
        node, env = config
        bound = dict(env)
        return any(not self._matched(p, ready, bound, i) for p, ready in musts(node, self.model))

    def _matched(self, perform: m.Perform, ready: int, bound: dict, i: int) -> bool:
        outputs = self._outputs.get(perform.process, set())
        want = [(uri, t if isinstance(t, m.Const) else bound.get(t)) for uri, t in perform.args]
        want = [(uri, v) for uri, v in want if v is not None]
        for j, step in self._later.get(perform.process, ()):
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
