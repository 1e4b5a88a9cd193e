"""Rank a replay's readings by the specs still to come, so that capping them keeps the true one.

The replay (runtime.improve_replay) keeps at most a few readings of the steps
so far (which guest a PickUp serves, say). A reading is doomed when some
atomic Perform it must still run matches no later spec (runtime.lookahead's
test, by list position: the specs' old times do not hold in a re-timed
list). Doomed readings go last when the readings are capped. A list whose
steps were removed on purpose (a ruined scope, runtime.improve_ruin) gets
them back from the repair, so the musts of the Performs in `excused` count
as matched: else the reading that leaves the ruined instance open, the true
one, would look doomed.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from compiler import model as m
from runtime import program as pg
from runtime.baseline_prune import timed_musts
from runtime.lookahead import Lookahead
from runtime.plan import PlanStep

LATE = 2 ** 40  # the start the specs get: any later spec may serve a must, whenever it is ready


@dataclass
class Ahead(Lookahead):
    """Lookahead over a spec list by position; musts of `excused` Perform URIs never doom a reading."""

    excused: frozenset[str] = frozenset()

    @classmethod
    def of(cls, model: m.ProcessModel, specs: list[PlanStep], excused: frozenset[str] = frozenset()) -> Ahead:
        """The lookahead over `specs` in list order."""
        return cls(model, [replace(s, start=LATE) for s in specs], excused=excused)

    def rank(self, configs: tuple[pg.Config, ...], i: int) -> tuple[pg.Config, ...]:
        """The readings after spec `i`: those later specs can finish first, otherwise in order."""
        return tuple(sorted(configs, key=lambda c: self.doomed(c, i)))

    def doomed(self, config: pg.Config, i: int) -> bool:
        """Whether a Perform the reading must run, and the repair will not, matches no spec after `i`."""
        node, env = config
        bound = dict(env)
        return any(p.uri not in self.excused and self._last(p, ready, bound) <= i
                   for p, ready in timed_musts(node, self.model))
