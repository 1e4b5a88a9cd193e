"""Plan for a goal: cheap checks, a quick first plan, planners in turn, then local search.

`plan_compiled` is the one entry the CLI, the executive and the benchmarks
share. The pipeline: the cheap "no plan" checks; with `auto`, a first plan
from the constructive planner (runtime.greedy) in well under a second; the
off-the-shelf planners in turn (the first valid plan ends the loop); the best
plan so far polished by local search (runtime.improve). It never returns an
unvalidated plan: a planner whose plan the validator rejects is reported and,
with `auto`, the next planner is tried.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

from compiler.errors import NoPlan, OwlsError
from compiler.pipeline import Compilation
from runtime.baseline import objective
from runtime.bounds import LowerBound, lower_bound
from runtime.feasibility import no_plan_reason
from runtime.improve import consolidate_robots, improve_plan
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

SEED_PLANNER = "greedy"  # runtime.greedy: the constructive planner behind `auto`'s first plan
SEED_SHARE = 0.5  # of the timeout, for the first plan under auto; the engines get their own timeout
POLISH_SHARE, MIN_POLISH_SECONDS, MAX_POLISH_SECONDS = 0.3, 1.5, 10.0  # one party replay: ~0.5 s CPU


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
    first_plan_seconds: float | None = None  # wall time until the first valid plan
    polished_from: int | None = None  # makespan (ticks) before local search shortened it

    @property
    def gap(self) -> float:
        return self.bound.gap(self.plan.makespan)


SEED_DESCRIPTION = ("list scheduling over the OWL-S program with dead-end tests (any encoding: it plans on "
                    "the model); a fast first plan, proves nothing")


def check_planner(name: str) -> None:
    """UsageError unless `name` is auto, the constructive planner or a registered engine."""
    if name not in ("auto", SEED_PLANNER):
        create_planner(name)


def _planners(encoding: str, planner: str, optimal: bool) -> list[PlannerSpec]:
    """Which planners to try, in order."""
    if planner != "auto":
        return [create_planner(planner)]
    found = candidates(encoding, optimal)
    if optimal:
        found += [p for p in candidates(encoding) if p not in found]
    if not found:
        raise NoPlan(f"no installed planner takes the {encoding} encoding", NoPlan.FAILED)
    return found


def _check(outcome: PlanningOutcome, comp: Compilation) -> str:
    """Validate a solved outcome's plan; the violation, or ''."""
    from runtime.validate import validate

    verdict = validate(outcome.plan, comp.model, comp.goal)
    return "" if verdict.ok else verdict.reason


def _failure(attempts: list[PlanningOutcome], timeout: float, goal: str, notes: list[str]) -> NoPlan:
    """One "no plan" error summarising what the planners said (invalid plans included), with its status.

    The constructive planner proves nothing when it fails, so it is named only
    when it was the one planner asked.
    """
    attempts = [a for a in attempts if a.planner != SEED_PLANNER] or attempts
    prover = next((a.planner for a in attempts if a.status is PlanStatus.UNSOLVABLE), None)
    if prover:
        return NoPlan(f"{prover} proved that {goal} has no plan", NoPlan.PROVEN)
    if any(a.status is PlanStatus.TIMEOUT for a in attempts) and not notes:
        return NoPlan(f"no plan found within {timeout:g} s", NoPlan.TIMEOUT)
    said = "; ".join(notes) if notes else "; ".join(
        f"{a.planner}: {a.message or a.status.value}" for a in attempts)
    return NoPlan(f"every planner failed ({said})", NoPlan.FAILED)


def _seed(comp: Compilation, timeout: float) -> PlanningOutcome:
    """A first plan from the constructive planner (validated); a failed outcome when it finds none in time."""
    from runtime.greedy import construct

    t0 = time.perf_counter()
    plan = construct(comp.model, comp.goal, timeout=timeout, budget=0.0)  # one pass: first plan soonest
    seconds = time.perf_counter() - t0
    if plan is None:
        return PlanningOutcome(PlanStatus.TIMEOUT, SEED_PLANNER, None, seconds,
                               "no plan found by list scheduling")
    plan.encoding = comp.compiled.encoding
    return PlanningOutcome(PlanStatus.SOLVED_SATISFICING, SEED_PLANNER, plan, seconds,
                           extra={"first_plan_seconds": seconds})


def _engine_plan(comp: Compilation, specs: list[PlannerSpec], timeout: float, improve: float,
                 attempts: list[PlanningOutcome], notes: list[str], strict: bool,
                 optimal: bool, alongside=None) -> PlanningOutcome | None:
    """The first validated plan of the planners in turn; failures go to `attempts` and `notes`.

    `alongside` runs beside the first planner only (runtime.planners.solve).
    """
    for spec in specs:
        outcome = solve(comp.compiled, spec.name, timeout, improve, alongside=alongside)
        alongside = None
        attempts.append(outcome)
        log.info("%s: %s in %.2f s %s", spec.name, outcome.status.value, outcome.seconds, outcome.message)
        if not outcome.status.solved:
            if optimal and spec.proves == "makespan":
                notes.append(f"{spec.name} could not prove an optimum within {timeout:g} s")
            continue
        violation = _check(outcome, comp)
        if not violation:
            return outcome
        msg = f"{spec.name} returned an invalid plan: {violation}"
        if strict:
            raise PlannerFailure(msg)
        notes.append(msg)
        log.warning(msg)
    return None


def polish_seconds(elapsed: float) -> float:
    """Local-search time after planning: a share of the time spent so far, within fixed limits."""
    return min(MAX_POLISH_SECONDS, max(MIN_POLISH_SECONDS, POLISH_SHARE * elapsed))


def _first_seconds(attempts: list[PlanningOutcome]) -> float | None:
    """Wall seconds until the first solved attempt had its plan (earlier attempts included)."""
    spent = 0.0
    for a in attempts:
        if a.status.solved:
            return spent + a.extra.get("first_plan_seconds", a.seconds)
        spent += a.seconds
    return None


def plan_compiled(
    comp: Compilation, planner: str = "auto", timeout: float = DEFAULT_TIMEOUT, optimal: bool = False,
    improve: float = 3.0, polish: bool = True,
) -> PlanResult:
    """Find, validate, polish and annotate a plan for a compiled problem; raise NoPlan if there is none.

    With `auto` the constructive planner's plan comes first and stands when the
    off-the-shelf planners find nothing better in `timeout`; `polish` runs
    local search on the best plan found (off for the raw output of a planner).
    """
    goal_name = comp.model.process(comp.goal.process).name
    reason = no_plan_reason(comp.model, comp.goal)
    if reason:
        raise NoPlan(reason)
    t0 = time.perf_counter()
    attempts: list[PlanningOutcome] = []
    notes: list[str] = []
    seed = None
    if planner in ("auto", SEED_PLANNER):
        seed = _seed(comp, timeout if planner == SEED_PLANNER else SEED_SHARE * timeout)
    if seed is not None:
        attempts.append(seed)
    if planner == SEED_PLANNER and polish and seed.plan is not None:  # no engine to run beside
        seed.plan = _other_passes(seed.plan, comp, max(0.0, SEED_SHARE * timeout - seed.seconds))
    engines = [] if planner == SEED_PLANNER else _planners(comp.compiled.encoding, planner, optimal)
    bound = lower_bound(comp.model, comp.goal)
    side = _SeedPolish(comp, seed, timeout) if polish and _above(seed, bound) and engines else None
    found = _engine_plan(comp, engines, timeout, improve, attempts, notes, planner != "auto", optimal,
                         side.run if side else None)
    if side is not None and side.plan is not None:
        seed.plan = side.plan  # the seed as local search left it while the engine searched
    solved = [o for o in (found, seed) if o is not None and o.status.solved]  # ties: the proof counts
    if not solved:
        raise _failure(attempts, timeout, goal_name, notes)
    best = min(solved, key=lambda o: objective(o.plan))
    proven = found is best and best.status is PlanStatus.SOLVED_OPTIMALLY and \
        create_planner(best.planner).proves == "makespan"
    result = PlanResult(best.plan, comp, bound, proven, 0.0, attempts, notes, _first_seconds(attempts))
    if side is not None and best is seed and side.plan is not None and side.before > best.plan.makespan:
        result.polished_from = side.before  # the first plan's makespan, before local search
    polished_beside = side is not None and best is seed and side.plan is not None
    if polish and not proven and not polished_beside and result.plan.makespan > result.bound.ticks:
        _polish(result, polish_seconds(time.perf_counter() - t0))  # at the bound it is optimal already
    result.plan = consolidate_robots(result.plan, comp.model, comp.goal)
    result.planning_seconds = time.perf_counter() - t0
    return result


def _above(seed: PlanningOutcome | None, bound: LowerBound) -> bool:
    """Whether the seed has a plan that local search could shorten (not already at the bound)."""
    return seed is not None and seed.plan is not None and seed.plan.makespan > bound.ticks


class _SeedPolish:
    """Local search on the first plan in this process while an engine searches in its child."""

    def __init__(self, comp: Compilation, seed: PlanningOutcome, timeout: float) -> None:
        self.comp, self.seed, self.timeout = comp, seed, timeout
        self.before = seed.plan.makespan
        self.plan: Plan | None = None

    def run(self, done) -> None:
        """The constructive planner's other rules, then local search on the best, until the engine is done."""
        model, goal = self.comp.model, self.comp.goal
        try:
            self.plan = _other_passes(self.seed.plan, self.comp, self.timeout, done)
            self.before = self.plan.makespan  # what local search starts from
            self.plan = improve_plan(self.plan, model, goal, self.timeout, stop=done)
        except Exception:  # noqa: BLE001 - a failed polish must not lose the engine's answer
            log.exception("local search beside the planner failed")


def _other_passes(plan: Plan, comp: Compilation, timeout: float, stop=None) -> Plan:
    """The shortest of `plan` and the constructive planner's plans under its other priority rules.

    The first plan comes from the first rule alone (soonest); no rule wins
    everywhere (runtime.greedy_rank.ORDER), so the others run once it is shown.
    """
    from runtime.greedy import PASSES, construct

    other = construct(comp.model, comp.goal, timeout, budget=float("inf"), passes=PASSES[1:], stop=stop)
    if other is None or objective(other) >= objective(plan):
        return plan
    log.info("greedy: another rule's plan is shorter: %d -> %d ticks", plan.makespan, other.makespan)
    other.encoding = plan.encoding
    return other


def _polish(result: PlanResult, seconds: float) -> None:
    """Shorten the result's plan by local search; remember the makespan it had."""
    before = result.plan
    after = improve_plan(before, result.compilation.model, result.compilation.goal, seconds)
    if objective(after) < objective(before):
        result.plan, result.polished_from = after, before.makespan
        log.info("local search: makespan %d -> %d ticks", before.makespan, after.makespan)
