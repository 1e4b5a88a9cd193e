"""Plan for a goal: cheap checks, a quick first plan, planners in turn, then local search.

`plan_compiled` is the one entry the CLI, the executive and the benchmarks
share. The pipeline: the cheap "no plan" checks; with `auto`, a first plan
from the constructive planner (runtime.greedy), in the foreground for a
share of the timeout (well under a second on small problems) and, failing
that, beside the first engine for the whole timeout; the off-the-shelf
planners in turn (the first valid plan ends the loop) while the constructive
planner's other rules and local search (runtime.improve) shorten its plan in
this process. It never returns an unvalidated plan: a planner whose plan the
validator rejects is reported and, with `auto`, the next planner is tried.
"""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from compiler.errors import NoPlan, OwlsError
from compiler.pipeline import Compilation
from runtime.baseline import objective
from runtime.bounds import LowerBound, lower_bound
from runtime.collection import fewer_collections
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
SEED_SHARE = 0.5  # of the timeout: the constructive planner's first plan and other rules when it runs alone
# A pass takes about as long as the first plan (8x30 party: 9.1 s, then 9.2 / 9.6 / 11.3 s for the next
# three rules): a share that holds only a pass or two goes to local search, which pays more there
OTHER_RULES_FIRSTS = 3.0
FIRST_SHARE = 0.2  # of the timeout: a first plan in the foreground before an engine starts; later, beside it
BOUND_PROOF = "lower bound"  # the plan's makespan equals the lower bound: optimal, whatever the engines said
RETRY_SHARE, RETRIES = 0.1, 2  # an engine failing within this share of its timeout is run again, at most
# RETRIES times: aries's server panics at random (11 of 20 aries-opt runs on catalogue B3, up-aries 0.5.0)
POLISH_SHARE, MIN_POLISH_SECONDS, MAX_POLISH_SECONDS = 0.3, 1.5, 10.0  # one party replay: ~0.5 s CPU
PATIENCE = 1.0  # the list scheduler alone: local search converged once it went as long again without a gain
# (runtime.improve.converged); it then restarts, and stops after improve.FRUITLESS fruitless searches in a row


class PlannerFailure(OwlsError):
    """A planner returned a plan our validator rejects (never shown to users)."""

    exit_code = 1


@dataclass
class PlanResult:
    """A validated plan with everything a user is told about it."""

    plan: Plan
    compilation: Compilation
    bound: LowerBound
    proof: str  # who proved the makespan optimal: an engine's name, BOUND_PROOF, or "" (no proof)
    planning_seconds: float
    attempts: list[PlanningOutcome] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    first_plan_seconds: float | None = None  # wall time until the first valid plan
    polished_from: int | None = None  # makespan (ticks) before local search shortened it

    @property
    def optimal(self) -> bool:
        """Whether the makespan is proven optimal (by anyone: see `proof`)."""
        return bool(self.proof)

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
    return found  # none installed: the constructive planner alone


def _encoding(comp: Compilation) -> str:
    """The compiled encoding's name; "" for a model that was not compiled (the constructive planner
    plans on the model alone)."""
    return "" if comp.compiled is None else comp.compiled.encoding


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
        return NoPlan(f"no plan found within {timeout:g} s (a longer --timeout may find one)", NoPlan.TIMEOUT)
    said = "; ".join(notes) if notes else "; ".join(dict.fromkeys(  # a retried engine's crash once
        f"{a.planner}: {a.message or a.status.value}" for a in attempts))
    return NoPlan(f"every planner failed ({said})", NoPlan.FAILED)


def _outcome(job, comp: Compilation, t0: float) -> PlanningOutcome:
    """The constructive planner's outcome so far (its plan validated), the first plan timed from `t0`."""
    plan = job.best()
    if plan is None:
        return PlanningOutcome(PlanStatus.TIMEOUT, SEED_PLANNER, None, job.spent,
                               "no plan found by list scheduling")
    plan.encoding = _encoding(comp)
    return PlanningOutcome(PlanStatus.SOLVED_SATISFICING, SEED_PLANNER, plan, job.spent,
                           extra={"first_plan_seconds": time.perf_counter() - t0})


def _engine_plan(comp: Compilation, specs: list[PlannerSpec], timeout: float, improve: float,
                 attempts: list[PlanningOutcome], notes: list[str], strict: bool,
                 alongside=None) -> PlanningOutcome | None:
    """The first validated plan of the planners in turn; failures go to `attempts` and `notes`.

    `alongside` runs beside the first planner only (runtime.planners.solve).
    """
    for spec in specs:
        outcome = _solve_retried(comp, spec, timeout, improve, attempts, alongside)
        alongside = None
        if not outcome.status.solved:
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


def _solve_retried(comp: Compilation, spec: PlannerSpec, timeout: float, improve: float,
                   attempts: list[PlanningOutcome], alongside=None) -> PlanningOutcome:
    """One engine's outcome; an early failure (a crash) is run again, up to RETRIES times, each
    attempt recorded; all of them within the one timeout."""
    left = timeout
    for _ in range(RETRIES + 1):
        outcome = solve(comp.compiled, spec.name, left, improve, alongside=alongside)
        left -= outcome.seconds
        alongside = None  # it ran beside the first attempt
        attempts.append(outcome)
        log.info("%s: %s in %.2f s %s", spec.name, outcome.status.value, outcome.seconds, outcome.message)
        if outcome.status is not PlanStatus.ERROR or outcome.seconds >= RETRY_SHARE * timeout:
            break
    return outcome


def _no_proof(attempts: list[PlanningOutcome], timeout: float) -> str:
    """Why `--optimal` got no proof: what each engine that proves makespans did."""
    provers = [a for a in attempts
               if a.planner != SEED_PLANNER and create_planner(a.planner).proves == "makespan"]
    if not provers:
        return "no proven optimum: no installed engine proves makespans"
    return "no proven optimum (" + "; ".join(dict.fromkeys(_why_unproven(a, timeout) for a in provers)) + ")"


def _why_unproven(attempt: PlanningOutcome, timeout: float) -> str:
    """What one attempt of a makespan prover came to, in a clause of `_no_proof`'s note."""
    if attempt.status is PlanStatus.TIMEOUT:
        return f"{attempt.planner}: none within {timeout:g} s"
    if attempt.status is PlanStatus.ERROR:
        lines = attempt.message.strip().splitlines() or ["no message"]
        return f"{attempt.planner} failed: {lines[0][:100]}"
    if attempt.status is PlanStatus.SOLVED_OPTIMALLY:
        return f"{attempt.planner}: a proof for a longer plan"  # its plan was invalid
    return f"{attempt.planner}: a plan, not proven"


def polish_seconds(elapsed: float, alone_in: float | None = None, improve: float = 3.0) -> float:
    """Local-search time after planning: a share of the time spent so far, within fixed limits.

    For the list scheduler alone (`alone_in`: the timeout) `improve` times as
    long as planning took, as anytime engines get, within the timeout: no
    engine runs, so nothing else uses that time, and a first plan that took
    long is a big problem's (8x30: 20 s), where local search pays most. It
    stops sooner once fresh starts stop finding shorter plans (PATIENCE).
    The executive's replans (improve 1) stay about as quick as before.
    """
    share = min(MAX_POLISH_SECONDS, max(MIN_POLISH_SECONDS, POLISH_SHARE * elapsed))
    if alone_in is None:
        return share
    return max(share, min(improve * elapsed, alone_in - elapsed))


def other_rules_seconds(timeout: float, first_seconds: float) -> float:
    """The other priority rules' time: what the first plan left of their share of the timeout, or none
    when that holds less than OTHER_RULES_FIRSTS times what the first plan took."""
    left = max(0.0, SEED_SHARE * timeout - first_seconds)
    return left if left >= OTHER_RULES_FIRSTS * first_seconds else 0.0


def _first_seconds(attempts: list[PlanningOutcome]) -> float | None:
    """Wall seconds until the first valid plan: the constructive planner's (timed from the start, it
    runs beside the engines) or the first solved engine's (earlier engine attempts included)."""
    firsts, spent = [], 0.0
    for a in attempts:
        if a.planner == SEED_PLANNER:
            if a.status.solved:
                firsts.append(a.extra.get("first_plan_seconds", a.seconds))
            continue
        if a.status.solved:
            firsts.append(spent + a.extra.get("first_plan_seconds", a.seconds))
            break
        spent += a.seconds
    return min(firsts, default=None)


@fewer_collections()
def plan_compiled(
    comp: Compilation, planner: str = "auto", timeout: float = DEFAULT_TIMEOUT, optimal: bool = False,
    improve: float = 3.0, polish: bool = True,
) -> PlanResult:
    """Find, validate, polish and annotate a plan for a compiled problem; raise NoPlan if there is none.

    With `auto` the constructive planner runs in this process beside the
    first off-the-shelf planner (which searches in its child): its first plan
    comes in well under a second on small problems, it gets the whole timeout
    on big ones, and local search shortens it until the engine is done. The
    shorter of the two stands. `polish` runs local search on the best plan
    (off for the raw output of a planner).
    """
    goal_name = comp.model.process(comp.goal.process).name
    reason = no_plan_reason(comp.model, comp.goal)
    if reason:
        raise NoPlan(reason)
    t0 = time.perf_counter()
    attempts: list[PlanningOutcome] = []
    notes: list[str] = []
    engines = [] if planner == SEED_PLANNER else _planners(_encoding(comp), planner, optimal)
    bound = functools.cache(functools.partial(lower_bound, comp.model, comp.goal))  # after the first plan
    side = _Beside(comp, timeout, bound, polish, t0) if planner in ("auto", SEED_PLANNER) else None
    if side is not None:
        side.first(FIRST_SHARE * timeout if engines else timeout)
        if not engines:
            side.run(lambda: True, beside=False)  # nothing to run beside
    found = _engine_plan(comp, engines, timeout, improve, attempts, notes, planner != "auto",
                         side.run if side else None)
    seed = side.outcome if side is not None else None
    if seed is not None:
        attempts.insert(0, seed)
    solved = [o for o in (found, seed) if o is not None and o.status.solved]  # ties: the proof counts
    if not solved:
        raise _failure(attempts, timeout, goal_name, notes)
    if planner == "auto" and not engines:
        notes.append(f"no installed engine takes the {_encoding(comp)} encoding: list scheduling alone")
    best = min(solved, key=lambda o: objective(o.plan))
    proof = found.planner if _proven(found, best.plan) else ""
    result = PlanResult(best.plan, comp, bound(), proof, 0.0, attempts, notes, _first_seconds(attempts))
    polished = best is seed and side.before is not None
    again = not polished or side.cut_short  # local search beside the engine stopped early
    if polish and not proof and again and result.plan.makespan > result.bound.ticks:  # else optimal already
        alone = not engines
        _polish(result, polish_seconds(time.perf_counter() - t0, timeout if alone else None, improve),
                PATIENCE if alone else None)
    if polished and side.before > result.plan.makespan:
        result.polished_from = side.before  # the first plan's makespan, before any local search
    result.plan = consolidate_robots(result.plan, comp.model, comp.goal)
    if not result.proof and result.plan.makespan <= result.bound.ticks:
        result.proof = BOUND_PROOF
    if optimal and not result.proof:
        notes.append(_no_proof(attempts, timeout))
    result.planning_seconds = time.perf_counter() - t0
    return result


def _proven(found: PlanningOutcome | None, plan: Plan) -> bool:
    """Whether an engine proved `plan`'s makespan optimal (its own plan, or one as short: ties on
    makespan are broken by robots and busy time, which the proof does not cover)."""
    return found is not None and found.status is PlanStatus.SOLVED_OPTIMALLY and \
        create_planner(found.planner).proves == "makespan" and found.plan.makespan == plan.makespan


class _Beside:
    """The constructive planner, its other rules and local search, in this process, beside an engine."""

    def __init__(self, comp: Compilation, timeout: float, bound: Callable[[], LowerBound], polish: bool,
                 t0: float) -> None:
        from runtime.greedy import Construction

        self.comp, self.timeout, self.bound, self.polish, self.t0 = comp, timeout, bound, polish, t0
        self.job = Construction(comp.model, comp.goal, budget=0.0)  # one pass: first plan soonest
        self.outcome = PlanningOutcome(PlanStatus.TIMEOUT, SEED_PLANNER)  # the first plan, later polished
        self.before: int | None = None  # the makespan local search started from (None: not polished)
        self.cut_short = False  # the engine answered while local search still had time

    def first(self, seconds: float) -> None:
        """Try for a first plan in the foreground (before an engine starts: the soonest first plan)."""
        self.job.run(time.monotonic() + seconds)
        self.outcome = _outcome(self.job, self.comp, self.t0)

    def run(self, done: Callable[[], bool], beside: bool = True) -> None:
        """Shorter plans than the first until `done()`; first the first plan, for as long as the engine
        may take, if the foreground try had none (it is the fallback, whatever the engine does).

        In the foreground (`beside` false) the other rules get what is left
        of the first plan's share of the timeout (other_rules_seconds), and
        local search is left to the caller's polish.
        """
        until = time.monotonic() + self.timeout  # when the engine beside runs out of time
        try:
            if self.outcome.plan is None and beside:  # go on where the foreground try stopped
                self.job.run(until)
                self.outcome = _outcome(self.job, self.comp, self.t0)
            plan = self.outcome.plan
            if plan is None or not self.polish or plan.makespan <= self.bound().ticks:
                return  # at the bound it is optimal already
            left = other_rules_seconds(self.timeout, self.outcome.seconds)
            if not beside:
                self.outcome.plan = _other_passes(plan, self.comp, left)
                return
            left = min(left, until - time.monotonic())  # the rest is local search's
            plan = self.outcome.plan = _other_passes(plan, self.comp, left, done)
            self.before = plan.makespan
            self.outcome.plan = improve_plan(plan, self.comp.model, self.comp.goal, until - time.monotonic(),
                                             stop=done)
            self.cut_short = until - time.monotonic() > MIN_POLISH_SECONDS
        except Exception:  # noqa: BLE001 - a failed side job must not lose the engine's answer
            log.exception("the constructive planner beside the engine failed")


def _other_passes(plan: Plan, comp: Compilation, timeout: float, stop=None) -> Plan:
    """The shortest of `plan` and the constructive planner's plans under its other priority rules.

    The first plan comes from the first rule alone (soonest); no rule wins
    everywhere (runtime.greedy_rank.ORDER), so the others run once it is shown.
    """
    from runtime.greedy import PASSES, construct

    if timeout <= 0:
        return plan
    other = construct(comp.model, comp.goal, timeout, budget=float("inf"), passes=PASSES[1:], stop=stop)
    if other is None or objective(other) >= objective(plan):
        return plan
    log.info("greedy: another rule's plan is shorter: %d -> %d ticks", plan.makespan, other.makespan)
    other.encoding = plan.encoding
    return other


def _polish(result: PlanResult, seconds: float, patience: float | None = None) -> None:
    """Shorten the result's plan by local search (ending early once converged, with `patience`);
    remember the makespan it had."""
    before = result.plan
    comp = result.compilation
    after = improve_plan(before, comp.model, comp.goal, seconds, patience=patience)
    if objective(after) < objective(before):
        result.plan, result.polished_from = after, before.makespan
        log.info("local search: makespan %d -> %d ticks", before.makespan, after.makespan)
