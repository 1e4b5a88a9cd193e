"""Plan for a goal: cheap checks, then planners in turn, every plan validated before use.

`plan_compiled` is the one entry the CLI, the executive and the benchmarks
share. It never returns an unvalidated plan: a planner whose plan the
validator rejects is reported and, with `auto`, the next planner is tried.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

from compiler.errors import NoPlan, OwlsError
from compiler.pipeline import Compilation
from runtime.bounds import LowerBound, lower_bound
from runtime.feasibility import no_plan_reason
from runtime.improve import consolidate_robots
from runtime.plan import Plan
from runtime.planners import (
    DEFAULT_TIMEOUT,
    PlannerSpec,
    PlanningOutcome,
    PlanStatus,
    candidates,
    create_planner,
    solve,
)

log = logging.getLogger(__name__)


class PlannerFailure(OwlsError):
    """A planner returned a plan our validator rejects (never shown to users)."""

    exit_code = 1


@dataclass
class PlanResult:
    """A validated plan with everything a user is told about it."""

    plan: Plan
    compilation: Compilation
    bound: LowerBound
    optimal: bool  # proven optimal (makespan) by the planner
    planning_seconds: float
    attempts: list[PlanningOutcome] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def gap(self) -> float:
        return self.bound.gap(self.plan.makespan)


def _planners(encoding: str, planner: str, optimal: bool) -> list[PlannerSpec]:
    """Which planners to try, in order."""
    if planner != "auto":
        return [create_planner(planner)]
    found = candidates(encoding, optimal)
    if optimal:
        found += [p for p in candidates(encoding) if p not in found]
    if not found:
        raise NoPlan(f"no installed planner takes the {encoding} encoding")
    return found


def _check(outcome: PlanningOutcome, comp: Compilation) -> str:
    """Validate a solved outcome's plan; the violation, or ''."""
    from runtime.validate import validate

    verdict = validate(outcome.plan, comp.model, comp.goal)
    return "" if verdict.ok else verdict.reason


def _failure_reason(attempts: list[PlanningOutcome], timeout: float, goal: str, notes: list[str]) -> str:
    """One "no plan" line summarising what the planners said (invalid plans included)."""
    if any(a.status is PlanStatus.UNSOLVABLE for a in attempts):
        return f"{attempts[0].planner} proved that {goal} has no plan"
    if any(a.status is PlanStatus.TIMEOUT for a in attempts) and not notes:
        return f"no plan found within {timeout:g} s"
    said = "; ".join(notes) if notes else "; ".join(
        f"{a.planner}: {a.message or a.status.value}" for a in attempts)
    return f"every planner failed ({said})"


def plan_compiled(
    comp: Compilation, planner: str = "auto", timeout: float = DEFAULT_TIMEOUT, optimal: bool = False,
    improve: float = 3.0,
) -> PlanResult:
    """Find, validate and annotate a plan for a compiled problem; raise NoPlan if there is none."""
    goal_name = comp.model.process(comp.goal.process).name
    reason = no_plan_reason(comp.model, comp.goal)
    if reason:
        raise NoPlan(reason)
    attempts: list[PlanningOutcome] = []
    notes: list[str] = []
    for spec in _planners(comp.compiled.encoding, planner, optimal):
        outcome = solve(comp.compiled, spec.name, timeout, improve)
        attempts.append(outcome)
        log.info("%s: %s in %.2f s %s", spec.name, outcome.status.value, outcome.seconds, outcome.message)
        if not outcome.status.solved:
            if optimal and spec.proves == "makespan":
                notes.append(f"{spec.name} could not prove an optimum within {timeout:g} s")
            continue
        violation = _check(outcome, comp)
        if violation:
            msg = f"{spec.name} returned an invalid plan: {violation}"
            if planner != "auto":
                raise PlannerFailure(msg)
            notes.append(msg)
            log.warning(msg)
            continue
        proven = outcome.status is PlanStatus.SOLVED_OPTIMALLY and spec.proves == "makespan"
        total = sum(a.seconds for a in attempts)
        best = consolidate_robots(outcome.plan, comp.model, comp.goal)
        return PlanResult(best, comp, lower_bound(comp.model, comp.goal), proven, total, attempts, notes)
    raise NoPlan(_failure_reason(attempts, timeout, goal_name, notes))
