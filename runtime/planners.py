"""Planner registry over unified-planning engines, with every solve contained in a child process.

A planner is looked up by name (`create_planner`), like UP's own factory.
Each solve runs in a forked child that leads its own process group, so a
planner that hangs, crashes or leaves a server process behind (aries starts
one per solve) is killed as a whole and reported, never inherited.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import tempfile
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

from compiler.errors import UsageError
from runtime.plan import Plan

log = logging.getLogger(__name__)

DEFAULT_TIMEOUT = 60.0
GRACE_SECONDS = 5.0  # beyond the planner's own timeout before the child is killed
MIN_IMPROVE_SECONDS = 1.0  # small problems: enough for aries to prove most optima, short for replanning


class PlanStatus(Enum):
    SOLVED_OPTIMALLY = "solved-optimally"
    SOLVED_SATISFICING = "solved"
    UNSOLVABLE = "unsolvable"  # the planner proved there is no plan
    TIMEOUT = "timeout"
    ERROR = "error"  # crash, garbage output, unsupported problem

    @property
    def solved(self) -> bool:
        return self in (PlanStatus.SOLVED_OPTIMALLY, PlanStatus.SOLVED_SATISFICING)


@dataclass(frozen=True)
class PlannerSpec:
    """One registered planner: which UP engine, for which encodings, what it can prove."""

    name: str
    engine: str  # name in unified-planning's factory
    encodings: tuple[str, ...]
    proves: str = ""  # "makespan", "cost" or "" (satisficing only)
    description: str = ""
    module: str = ""  # for engines we register ourselves
    cls: str = ""
    anytime: bool = False  # stream improving plans; the parent keeps the last one in time
    metrics: bool = True  # False: the engine rejects quality metrics, so they are dropped first
    depth_option: str = ""  # engine option taking the htn problem's least decomposition depth


PLANNERS: dict[str, PlannerSpec] = {
    spec.name: spec
    for spec in (
        PlannerSpec("aries", "aries", ("htn", "flat"), "makespan",
                    "constraint-based, anytime: improves the makespan until proven optimal or out of time",
                    anytime=True, depth_option="min-depth"),
        PlannerSpec("aries-opt", "aries-opt", ("htn",), "makespan",
                    "aries proving the optimal makespan (HTN)", "up_aries", "AriesOpt",
                    depth_option="min-depth"),
        PlannerSpec("tamer", "tamer", ("flat",), "", "temporal forward search; flat typing, no metrics",
                    metrics=False),
        PlannerSpec("fast-downward", "fast-downward", ("classical",), "", "classical heuristic search"),
        PlannerSpec("fast-downward-opt", "fast-downward-opt", ("classical",), "cost",
                    "classical A*; proves the sum of action costs, not makespan"),
    )
}

AUTO_ORDER: dict[str, tuple[str, ...]] = {
    "htn": ("aries",),
    "flat": ("aries", "tamer"),
    "classical": ("fast-downward", "fast-downward-opt"),
}
OPTIMAL_ORDER: dict[str, tuple[str, ...]] = {"htn": ("aries-opt",), "classical": ("fast-downward-opt",)}


@dataclass
class PlanningOutcome:
    """What one planner did with one problem."""

    status: PlanStatus
    planner: str
    plan: Plan | None = None
    seconds: float = 0.0
    message: str = ""
    log_tail: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def up_environment():
    """UP's environment with our engines registered and the credits banner off (stdout is ours)."""
    from unified_planning.shortcuts import get_environment

    env = get_environment()
    env.credits_stream = None
    for spec in PLANNERS.values():
        if spec.module and spec.engine not in env.factory.engines:
            try:
                env.factory.add_engine(spec.engine, spec.module, spec.cls)
            except ImportError as err:
                log.warning("planner %s not available: %s", spec.name, err)
    return env


def create_planner(name: str) -> PlannerSpec:
    """The registered planner called `name`."""
    if name not in PLANNERS:
        raise UsageError(f"unknown planner {name!r} (known: {', '.join(PLANNERS)}, auto)")
    return PLANNERS[name]


def installed(spec: PlannerSpec) -> bool:
    """Whether the planner's engine is present in unified-planning's factory."""
    return spec.engine in up_environment().factory.engines


def candidates(encoding: str, optimal: bool = False) -> list[PlannerSpec]:
    """Planners `auto` tries for an encoding, best first."""
    order = OPTIMAL_ORDER.get(encoding, ()) if optimal else AUTO_ORDER.get(encoding, ())
    return [PLANNERS[n] for n in order if installed(PLANNERS[n])]


def engine_kwargs(compiled, spec: PlannerSpec) -> dict[str, Any]:
    """Factory arguments for the engine: aries starts at the least depth a plan can have.

    aries otherwise proves every shallower depth plan-free first (on the party
    depths 0-5, about 0.5 s); the depth is a sound lower bound (compiler/encodings/depth.py).
    """
    depth = getattr(compiled, "min_depth", 0)
    if spec.depth_option and depth > 0:
        return {"name": spec.engine, "params": {spec.depth_option: str(depth)}}
    return {"name": spec.engine}


def _map_status(up_status, optimal_engine: bool) -> PlanStatus:
    """Translate UP's result status into ours."""
    from unified_planning.engines.results import PlanGenerationResultStatus as S

    table = {
        S.SOLVED_OPTIMALLY: PlanStatus.SOLVED_OPTIMALLY,
        S.SOLVED_SATISFICING: PlanStatus.SOLVED_SATISFICING,
        S.UNSOLVABLE_PROVEN: PlanStatus.UNSOLVABLE,
        S.UNSOLVABLE_INCOMPLETELY: PlanStatus.UNSOLVABLE,
        S.TIMEOUT: PlanStatus.TIMEOUT,
    }
    return table.get(up_status, PlanStatus.ERROR)


def _outcome(compiled, spec: PlannerSpec, result, seconds: float, tail: str = "") -> PlanningOutcome:
    """Turn one UP result into an outcome with the plan in model terms."""
    status = _map_status(result.status, bool(spec.proves))
    if result.status.name == "INTERMEDIATE":
        status = PlanStatus.SOLVED_SATISFICING
    if not status.solved:
        return PlanningOutcome(status, spec.name, None, seconds, "", tail)
    if result.plan is None:
        return PlanningOutcome(PlanStatus.ERROR, spec.name, None, seconds, "solved without a plan", tail)
    plan = compiled.decode(result.plan)
    plan.planner = spec.name
    return PlanningOutcome(status, spec.name, plan, seconds, "", tail)


def with_deadline(problem, ticks: int):
    """A copy of `problem` in which every action must end by `ticks` (a timed initial literal)."""
    from unified_planning.shortcuts import BoolType, DurativeAction, EndTiming, Fluent, GlobalStartTiming

    bounded = problem.clone()
    open_ = Fluent("owlsplan_before_deadline", BoolType())
    bounded.add_fluent(open_, default_initial_value=True)
    bounded.add_timed_effect(GlobalStartTiming(ticks), open_, False)
    for action in bounded.actions:
        if isinstance(action, DurativeAction):
            action.add_condition(EndTiming(), open_)
        else:
            action.add_precondition(open_)
    bounded.clear_quality_metrics()
    return bounded


def _tighten(conn, compiled, spec: PlannerSpec, timeout: float, best: PlanningOutcome, t0: float,
             stream) -> None:
    """Improve by re-solving under ever tighter deadlines (when the engine's own optimiser fails).

    The engine logs to `stream`: without one, up-aries leaves a log file in /tmp per solve.
    """
    from unified_planning.shortcuts import OneshotPlanner

    base = compiled.problem
    while time.perf_counter() - t0 < timeout:
        # aries takes integer times only; its plans may end a fraction of a tick late
        bounded = with_deadline(base, best.plan.makespan - 1)
        try:
            with OneshotPlanner(**engine_kwargs(compiled, spec)) as engine:
                left = max(0.1, timeout - (time.perf_counter() - t0))
                result = engine.solve(bounded, timeout=left, output_stream=stream)
        except Exception as err:  # noqa: BLE001 - keep the best plan so far
            log.info("%s failed under a deadline: %s", spec.name, err)
            break
        if result.status.name == "UNSOLVABLE_PROVEN":
            best.status = PlanStatus.SOLVED_OPTIMALLY
        outcome = _outcome(compiled, spec, result, time.perf_counter() - t0)
        if not outcome.status.solved or outcome.plan.makespan >= best.plan.makespan:
            break
        best = outcome
        conn.send(best)
    conn.send(best)


def _anytime(conn, compiled, spec: PlannerSpec, timeout: float, stream) -> None:
    """A plain solve first (robust and fast), then the engine's own optimiser, else deadlines.

    Measured: the optimiser alone gives its first plan as soon, which would
    spare finding it twice, but with it the executive's E2 run (a replan
    after a failure) got no plan within its 10 s timeout in 2 of 6 runs (0 of
    6 this way). aries 0.5's optimiser also panics or hangs at times; the
    plain plan is with the parent by then, which stops waiting at its
    improvement deadline.
    """
    from unified_planning.shortcuts import AnytimePlanner

    t0 = time.perf_counter()
    best = _oneshot(compiled, spec, timeout, stream)
    conn.send(best)
    if not best.status.solved:
        return
    try:
        with AnytimePlanner(**engine_kwargs(compiled, spec)) as engine:
            for result in engine.get_solutions(compiled.problem, timeout=timeout, output_stream=stream):
                conn.send(_outcome(compiled, spec, result, time.perf_counter() - t0, _tail(stream)))
    except Exception as err:  # noqa: BLE001 - e.g. a server panic while improving a plan
        log.info("%s crashed while optimising (%s); tightening deadlines instead", spec.name, err)
        _tighten(conn, compiled, spec, timeout, best, t0, stream)


def _tail(stream, size: int = 2000) -> str:
    """The end of the engine's log so far, read without moving the offset the server writes at."""
    fd = stream.fileno()
    end = os.fstat(fd).st_size
    return os.pread(fd, size, max(0, end - size)).decode("utf-8", "replace")


def _better(new: PlanningOutcome, old: PlanningOutcome | None) -> bool:
    """Whether `new` should replace `old` as the best outcome so far."""
    if old is None or not old.status.solved:
        return new.status.solved or old is None
    if not new.status.solved:
        return False
    if new.plan.makespan != old.plan.makespan:
        return new.plan.makespan < old.plan.makespan
    return new.status is PlanStatus.SOLVED_OPTIMALLY  # same makespan, now with a proof


def _oneshot(compiled, spec: PlannerSpec, timeout: float, stream) -> PlanningOutcome:
    """One plain solve; the outcome carries the tail of the engine's log."""
    from unified_planning.shortcuts import OneshotPlanner

    t0 = time.perf_counter()
    with OneshotPlanner(**engine_kwargs(compiled, spec)) as engine:
        result = engine.solve(compiled.problem, timeout=timeout, output_stream=stream)
    return _outcome(compiled, spec, result, time.perf_counter() - t0, _tail(stream))


def _solve_here(conn, compiled, spec: PlannerSpec, timeout: float) -> None:
    """Solve in this process (the child); send every outcome (improving plans for anytime)."""
    # engines warn about options they ignore (tamer: timeout); timeouts are ours to enforce
    warnings.filterwarnings("ignore", category=UserWarning, module=r"(up_\w+|unified_planning)\.")
    up_environment()
    if not spec.metrics:  # we are a forked child: changing the problem here is private
        compiled.problem.clear_quality_metrics()
    with tempfile.TemporaryFile("w+") as stream:
        if spec.anytime:
            _anytime(conn, compiled, spec, timeout, stream)
        else:
            conn.send(_oneshot(compiled, spec, timeout, stream))


def _child(conn, compiled, spec: PlannerSpec, timeout: float, work: str) -> None:
    """Child process body: lead a process group, solve in `work`, send outcomes, then a final None.

    Engines write work files where they run (fast-downward's translator a
    13 MB output.sas on a 4x12 party); one killed at its timeout cannot
    clean up, so it runs in a folder of its own that the parent removes.
    """
    os.setpgid(0, 0)
    os.chdir(work)
    try:
        _solve_here(conn, compiled, spec, timeout)
    except Exception as err:  # noqa: BLE001 - everything is reported to the parent
        conn.send(PlanningOutcome(PlanStatus.ERROR, spec.name, message=f"{type(err).__name__}: {err}"))
    conn.send(None)
    conn.close()


def _kill_group(pid: int) -> None:
    """Kill a child's whole process group (the planner and any server it started)."""
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def improve_deadline(first_plan_seconds: float, timeout: float, factor: float = 3.0) -> float:
    """How long an anytime planner may improve after its first plan: `factor` x its time, at least 1 s."""
    return min(timeout, max(MIN_IMPROVE_SECONDS, factor * first_plan_seconds))


def _collect(conn, t0: float, timeout: float, factor: float) -> tuple[PlanningOutcome | None, bool]:
    """Read outcomes until the child is done or out of time; the best one and whether it finished.

    The best outcome's `extra["first_plan_seconds"]` says when the first plan arrived.
    """
    best: PlanningOutcome | None = None
    deadline, first = t0 + timeout + GRACE_SECONDS, None
    while True:
        if not conn.poll(max(0.0, deadline - time.perf_counter())):
            return _stamped(best, first), False
        outcome = _receive(conn)
        if outcome is None:
            return _stamped(best, first), True
        if _better(outcome, best):
            best = outcome
        if best.status.solved and best.plan is not None and deadline > t0 + timeout:
            now = time.perf_counter()
            first = now - t0
            # counted from the first plan: the optimiser first spends about as long re-finding it
            deadline = min(t0 + timeout, now + improve_deadline(first, timeout, factor))


def _stamped(best: PlanningOutcome | None, first: float | None) -> PlanningOutcome | None:
    if best is not None and first is not None:
        best.extra["first_plan_seconds"] = first
    return best


def solve(compiled, planner: str, timeout: float = DEFAULT_TIMEOUT, improve: float = 3.0,
          warm_start: Plan | None = None,
          alongside: Callable[[Callable[[], bool]], None] | None = None) -> PlanningOutcome:
    """Solve `compiled` with one planner in a contained child process.

    An anytime planner may improve its first plan for `improve` times as long
    as that plan took (the executive replans with less). `warm_start`, a
    validated plan from elsewhere (e.g. the constructive planner), is a floor:
    the outcome is never worse. aries takes no warm start of ours: for htn it
    rejects any (its warm-up instantiates free actions, which a hierarchical
    problem forbids), for flat it needs every control action re-timed.
    `alongside(done)` runs in a thread of this process while the child
    searches (the parent would sit idle); it should return soon after
    `done()` turns true, which it does once the child's answer is in. The
    thread starts after the fork, so the child never inherits it.
    """
    spec = create_planner(planner)
    if compiled.encoding not in spec.encodings:
        return PlanningOutcome(PlanStatus.ERROR, spec.name,
                               message=f"{spec.name} does not take the {compiled.encoding} encoding "
                                       f"(it takes {', '.join(spec.encodings)})")
    ctx = multiprocessing.get_context("fork")
    parent, child_end = ctx.Pipe(duplex=False)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="owlsplan-engine-", ignore_cleanup_errors=True) as work:
        proc = ctx.Process(target=_child, args=(child_end, compiled, spec, timeout, work), daemon=False)
        proc.start()
        child_end.close()
        helper = _Alongside(alongside) if alongside is not None else None
        outcome, finished = _collect(parent, t0, timeout, improve)
        _kill_group(proc.pid)
        proc.join(5)
    if helper is not None:
        helper.finish()
    result = _final(outcome, finished, spec, timeout, proc.exitcode, time.perf_counter() - t0)
    return _floored(result, warm_start) if warm_start is not None else result


class _Alongside:
    """A thread running work beside a solve, told when the solve is over, then joined."""

    def __init__(self, work: Callable[[Callable[[], bool]], None]) -> None:
        self.over = threading.Event()
        self.thread = threading.Thread(target=work, args=(self.over.is_set,), name="alongside", daemon=True)
        self.thread.start()

    def finish(self) -> None:
        self.over.set()
        self.thread.join()


def _final(outcome: PlanningOutcome | None, finished: bool, spec: PlannerSpec, timeout: float,
           exitcode: int | None, elapsed: float) -> PlanningOutcome:
    """The child's best outcome with the wall time, or why there is none."""
    if outcome is None:
        status = PlanStatus.ERROR if finished or exitcode not in (None, -9) else PlanStatus.TIMEOUT
        why = f"no answer within {timeout:g} s" if status is PlanStatus.TIMEOUT else \
            f"crashed (exit code {exitcode})"
        return PlanningOutcome(status, spec.name, seconds=elapsed, message=f"{spec.name} {why}")
    if outcome.status.solved and not finished:
        outcome.message = f"stopped improving after {elapsed:.1f} s"
    outcome.seconds = elapsed
    return outcome


def _floored(outcome: PlanningOutcome, warm: Plan) -> PlanningOutcome:
    """The outcome, or the warm-start plan when the planner found nothing shorter."""
    if outcome.status.solved and outcome.plan is not None and outcome.plan.makespan <= warm.makespan:
        outcome.extra["warm_start"] = "beaten" if outcome.plan.makespan < warm.makespan else "equalled"
        return outcome
    found = f"{outcome.plan.makespan} ticks" if outcome.plan is not None else outcome.status.value
    return PlanningOutcome(PlanStatus.SOLVED_SATISFICING, outcome.planner, warm, outcome.seconds,
                           f"kept the warm start ({warm.makespan} ticks; {outcome.planner}: {found})",
                           outcome.log_tail, {**outcome.extra, "warm_start": "kept"})


def _receive(conn) -> PlanningOutcome | None:
    """Read the child's outcome; None when it died before sending one."""
    try:
        return conn.recv()
    except (EOFError, OSError):
        return None
