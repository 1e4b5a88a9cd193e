"""Pseudo-planners of `owlsplan bench`: owlsplan's own searches, run as cells beside the engines.

runtime.planners registers the off-the-shelf engines, which a cell runs with
`runtime.planners.solve` on the cell's encoding. A pseudo-planner is one of
ours, registered here with how to run it:
- `baseline`: the seed's method (enumerate executions with the interpreter,
  keep the cheapest);
- `greedy`: the constructive planner with local search and robot
  consolidation, i.e. `owlsplan plan --planner greedy`;
- `auto`: the whole default pipeline of `owlsplan plan` (greedy first plan,
  the engines for the encoding with local search alongside, polish).
An entry without encodings plans on the model: one cell per instance with
encoding `-`, and the cell compiles no encoding (batch.measure loads the
model only). `refusal(encoding)` says why an entry cannot run on an
encoding (batch.matrix makes such cells `n/a`). `auto` runs on each of its
encodings whether or not an engine for it is installed, as
runtime.planning.plan_compiled does: with none (runtime.planners.candidates
is empty) its constructive planner plans alone, and the cell's message says
so. Each `run` fills the record's status, plan_s, first_plan_s, message
and, where the search knows it, polished_from, and returns its plan (or
None); batch.measure validates the plan and computes the bound.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from runtime.planners import AUTO_ORDER

if TYPE_CHECKING:
    from batch.matrix import Cell
    from compiler.pipeline import Compilation
    from runtime.plan import Plan
    from runtime.planning import PlanResult

BASELINE, GREEDY, AUTO = "baseline", "greedy", "auto"

Search = Callable[["Cell", "Compilation", dict[str, Any]], "Plan | None"]


def not_taken(planner: str, encoding: str) -> str:
    """The refusal of a cell whose planner does not take its encoding (one wording for every planner)."""
    return f"{planner} does not take the {encoding} encoding"


@dataclass(frozen=True)
class PseudoPlanner:
    """One of owlsplan's own searches as a bench planner: how to run it, which encodings it takes."""

    name: str
    run: Search
    encodings: tuple[str, ...] = ()  # (): it plans on the model and needs no encoding
    forks: bool = False  # part of its search runs in child processes (the engines)
    description: str = ""

    @property
    def model_only(self) -> bool:
        return not self.encodings

    def refusal(self, encoding: str) -> str:
        """Why this planner cannot run on `encoding` here; '' when it can."""
        if self.model_only or encoding in self.encodings:
            return ""
        return not_taken(self.name, encoding)


def _baseline(cell: Cell, comp: Compilation, record: dict[str, Any]) -> Plan | None:
    """Run the seed's method: enumerate executions with the interpreter, keep the cheapest."""
    from runtime.baseline import plan_baseline

    result = plan_baseline(comp, timeout=cell.timeout)
    seconds = round(result.seconds, 3)
    record.update(plan_s=seconds, status=result.status,
                  message=f"{result.plans_found} complete plans enumerated")
    if result.plan is not None:  # validated once, at the end: its one valid plan is its first
        record["first_plan_s"] = seconds
    return result.plan


def _summary(result: PlanResult) -> str:
    """What the pipeline's planners did, one clause each (the notes after them)."""
    said = [f"{a.planner}: {a.status.value} in {a.seconds:.2f} s" for a in result.attempts]
    return "; ".join(said + result.notes)


def _pipeline(cell: Cell, comp: Compilation, record: dict[str, Any]) -> Plan | None:
    """Run `owlsplan plan`'s pipeline with the cell's planner (greedy or auto), polish included."""
    from compiler.errors import NoPlan
    from runtime.planning import plan_compiled

    t0 = time.perf_counter()
    try:
        result = plan_compiled(comp, cell.planner, cell.timeout, improve=cell.improve)
    except NoPlan as err:
        record.update(status=err.status, message=str(err),
                      plan_s=round(time.perf_counter() - t0, 3))
        return None
    first = result.first_plan_seconds
    record.update(status="optimal" if result.optimal else "solved", optimal_by=result.proof or None,
                  message=_summary(result),
                  plan_s=round(result.planning_seconds, 3),
                  first_plan_s=None if first is None else round(first, 3),
                  polished_from=result.polished_from)
    return result.plan


PSEUDO_PLANNERS: dict[str, PseudoPlanner] = {
    p.name: p
    for p in (
        PseudoPlanner(BASELINE, _baseline, description="the seed's method: enumerate executions, keep the "
                                                        "cheapest"),
        PseudoPlanner(GREEDY, _pipeline, description="list scheduling + local search (`plan --planner "
                                                     "greedy`)"),
        PseudoPlanner(AUTO, _pipeline, tuple(AUTO_ORDER), forks=True,
                      description="the default pipeline of `owlsplan plan` (greedy, engines, local search)"),
    )
}


def pseudo_planner(name: str) -> PseudoPlanner | None:
    """The pseudo-planner called `name`, or None for a registry engine (or an unknown name)."""
    return PSEUDO_PLANNERS.get(name)
