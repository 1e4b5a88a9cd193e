"""The online executive: plan the remaining program, dispatch what starts now, replan on every result.

Loop (DESIGN.md "Runtime"): residual program from the results so far ->
compile -> plan_compiled (wall time = replanning latency; the world's clock
only moves in `advance`, so sim time is paused while planning) -> shift the
plan to absolute time and check it combined with the history against the
ORIGINAL goal -> dispatch every step due now -> advance to the next planned
start or expected end -> replan after every result (success, failure,
refusal: real times and observed outputs enter the next residual) and when
a robot breaks down.

Running steps are committed: the residual sees them as succeeded at their
expected end, and the new plan is accepted only if the combined plan
(history at real times + running steps + new steps) passes the validator's
checks; else the new plan is delayed as a whole to the earliest expected end
of a running step at which it passes (the last one at worst); else the
executive waits for the running steps to end.
A running step past the end the last accepted plan assumed for it holds
back every planned step due at or after that end: they may depend on its
effects.

Three refinements. A result that is exactly what the plan assumed
(succeeded, ending at most KEEP_EARLY ticks early or KEEP_LATE ticks late,
outputs equal to the planned values, no breakdown) keeps the plan instead of
searching again, its unstarted steps later by the lateness, provided they
still pass the combined check: a "plan" record of kind "keep" stands for
that round. When broken robots rule the remaining program
out, the executive keeps planning and executing its still-feasible part
(runtime.degrade; a "degrade" record says what was dropped and why) and
ends FAILED with those reasons once that part is done. When the planner
runs out of time on the whole remaining program, it plans a few top-level
branches at a time (runtime.horizon; a "horizon" record says how many).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

from compiler import model as m
from compiler.encodings import create_encoding
from compiler.errors import NoPlan
from compiler.pipeline import Compilation
from runtime.degrade import degrade, without_robots
from runtime.execution import ExecutionWorld, StepResult, StepStatus, local
from runtime.feasibility import no_plan_reason
from runtime.horizon import branches, first_branches, top_processes
from runtime.journal import Journal, Record, RunStatus, RunSummary, result_json, step_json, summarize
from runtime.plan import Plan, PlanStep
from runtime.planning import PlannerFailure, plan_compiled
from runtime.program import ProgressError, initial_program, is_final, progress
from runtime.residual import Residual, as_executed, residual
from runtime.timeline import Timeline
from runtime.validate import check_step, resource_problem

log = logging.getLogger(__name__)

DEFAULT_TIMEOUT = 20.0  # seconds per planning call
MAX_REPLANS = 200
REPLAN_IMPROVE = 1.0  # anytime planners improve a replan for as long as its first plan took
FIRST_IMPROVE = 3.0  # the opening plan, as `owlsplan plan`: it is kept while results go as planned
MAX_TICKS = 36_000  # one hour of sim time at 0.1 s per tick
MAX_SAME_FAILURES = 5  # the same step failing the same way this often: the world will not change its mind
TRAIL_EVERY = 5  # ticks between journaled trajectory samples
KEEP_EARLY = 5  # ticks early a step may end and still count as planned (a replan gains at most that)
KEEP_LATE = 5  # ticks late, likewise (the kept plan's unstarted steps move by that)

Listener = Callable[[Record], None]


class _Stop(Exception):
    """The run is over: DONE, or FAILED with the reason."""

    def __init__(self, status: RunStatus, reason: str = ""):
        super().__init__(reason)
        self.status, self.reason = status, reason


@dataclass
class Decision:
    """What one planning round decided: run `steps` (absolute times), wait, or stop because done."""

    kind: str  # "plan" | "wait" | "done"
    steps: list[PlanStep] = field(default_factory=list)
    note: str = ""
    planner: str = ""
    searched: bool = False  # a planner ran (the round's wall time is a replanning latency)


# ------------------------------------------------------------- helpers ----
def combined_problem(model: m.ProcessModel, goal: m.Goal, history: list[PlanStep],
                     committed: list[PlanStep], new: list[PlanStep], complete: bool = True) -> str:
    """Why history + committed + new steps are not a legal (complete) execution of `goal`, or ''.

    The validator's checks, except the per-step checks of history and committed
    steps: they already happened (or started), and real durations differ from
    modelled ones under speed faults. With `complete` False (a degraded goal,
    or only the first branches planned) the steps need only be a legal beginning.
    """
    steps = Plan(history + committed + new, tick=model.world.tick).steps
    timeline = Timeline(model, steps)
    for step in new:
        problem = check_step(step, model, timeline)
        if problem:
            return problem
    try:
        program = progress(initial_program(model, goal), steps)
    except ProgressError as err:
        return err.reason
    conflict = resource_problem(steps, model)
    if conflict:
        return conflict[0]
    return is_final(program)[1] if complete else ""


def shifted(steps: list[PlanStep], offset: int) -> list[PlanStep]:
    return [replace(s, start=s.start + offset) for s in steps]


def fast_forward(world: ExecutionWorld, results: list[StepResult]) -> list[StepResult]:
    """Rebuild a fresh world's state by replaying journaled results at their times; the replayed results.

    Worlds are deterministic for a seed, so the replay reproduces the journal;
    a mismatch is logged and the journal stays the record of what happened.
    """
    out: list[StepResult] = []
    for r in sorted(results, key=lambda r: (r.step.start, r.step.process)):
        while world.now() < r.step.start:
            out += world.advance(r.step.start)
        world.start(r.step)
    end = max((r.end for r in results), default=0)
    while world.now() < end:
        out += world.advance(end)
    out += world.advance(world.now())
    seen = {(r.step, r.status, r.end) for r in results}
    for r in out:
        if (r.step, r.status, r.end) not in seen:
            log.warning("replay of %s gave %s at t=%d, unlike the journal", local(r.step.process),
                        r.status.value, r.end)
    return out


def lateness(result: StepResult) -> int | None:
    """Ticks a step ended after its planned end (negative: early); None unless it went as planned.

    As planned: succeeded, within KEEP_EARLY/KEEP_LATE of the planned end, outputs as planned.
    """
    planned = dict(result.step.args)
    late = result.end - result.step.end
    if (result.ok and -KEEP_EARLY <= late <= KEEP_LATE
            and all(planned.get(uri) == value for uri, value in result.outputs)):
        return late
    return None


def describe(result: StepResult) -> str:
    who = f" by {local(result.step.robot)}" if result.step.robot else ""
    why = f": {result.message}" if result.message else ""
    return f"{local(result.step.process)}{who} {result.status.value}{why}"


# ----------------------------------------------------------- executive ----
class Executive:
    """Run a goal on an execution world, replanning after every result (see the module docstring)."""

    def __init__(self, model: m.ProcessModel, goal: m.Goal, world: ExecutionWorld, planner: str = "auto",
                 encoding: str = "htn", timeout: float = DEFAULT_TIMEOUT, journal: Journal | None = None,
                 history: list[StepResult] | None = None, records: list[Record] | None = None,
                 listener: Listener | None = None, max_replans: int = MAX_REPLANS,
                 max_ticks: int = MAX_TICKS, max_same_failures: int = MAX_SAME_FAILURES):
        self.model, self.goal, self.world = model, goal, world
        self.planner, self.timeout, self.journal, self.listener = planner, timeout, journal, listener
        self.encoder, self.encoding = create_encoding(encoding), encoding
        self.max_replans, self.max_ticks, self.max_same_failures = max_replans, max_ticks, max_same_failures
        self.results: list[StepResult] = list(history or [])
        self.records: list[Record] = list(records or [])
        self.pending: list[PlanStep] = []
        self.assumed: dict[PlanStep, int] = {}  # running step -> the end the accepted plan assumed
        self.rounds = 0
        self.dropped: tuple[str, ...] = ()  # why parts of the goal were dropped (degraded goal)
        self.horizon = 0  # plan this many top-level branches at a time (0: all; see runtime.horizon)
        self.partial = False  # the last plan covers only some branches
        self.fresh = top_processes(model, goal)
        self.as_planned: int | None = None  # the last results went as planned: their lateness (see _keep)
        self.known_broken = world.broken()
        # a resumed world's past trail is in the journal already
        self._seen = {r: len(world.trajectory(r)) if self.results else 0 for r in model.world.robots}

    # ------------------------------------------------------------ loop ----
    def run(self) -> RunSummary:
        """Execute until the mission is done or cannot be completed; the summary (also journaled)."""
        why = "resume" if self.results else "start"
        try:
            while True:
                if why:
                    self._replan(why)
                why = self._dispatch()
                if why:
                    self.as_planned = None
                    continue
                if not self.pending and not self.world.running():
                    why, self.as_planned = "every planned step has ended", None
                    continue
                why = self._advance()
        except _Stop as stop:
            return self._finish(stop.status, stop.reason)

    def _replan(self, why: str) -> None:
        """One planning round: the pending steps become the new plan's (or none while waiting)."""
        if self.rounds > self.max_replans:
            raise _Stop(RunStatus.FAILED, f"gave up after {self.max_replans} replans")
        if self._keep(why):
            return
        if self.rounds or why == "resume":
            self._emit("replan", why=why)
        self.rounds += 1
        t0 = time.perf_counter()
        decision = self._decide()
        latency = time.perf_counter() - t0
        self.pending = decision.steps
        self._emit("plan", kind=decision.kind, note=decision.note, planner=decision.planner,
                   encoding=self.encoding, searched=decision.searched, latency_s=round(latency, 4),
                   makespan=max((s.end for s in decision.steps), default=None),
                   steps=[step_json(s) for s in decision.steps])
        if decision.note:
            log.info("t=%d %s", self.world.now(), decision.note)
        if decision.kind == "done":
            raise _Stop(RunStatus.DONE)

    def _keep(self, why: str) -> bool:
        """Keep the plan (no search) when the results went as planned and the rest still validates.

        As planned: see `lateness`, and no breakdown. The unstarted steps move
        by the lateness and must pass the combined check with the real history
        and the running steps.
        """
        if self.as_planned is None or not self.pending or not self.rounds:
            return False
        t0 = time.perf_counter()
        steps = shifted(self.pending, self.as_planned)
        if self._combined(self._committed(self.world.now()), steps):
            return False
        self.pending = steps
        self._emit("plan", kind="keep", note=f"{why}: as planned; the rest of the plan still holds",
                   planner="", encoding=self.encoding, searched=False,
                   latency_s=round(time.perf_counter() - t0, 4),
                   makespan=max(s.end for s in self.pending), steps=[step_json(s) for s in self.pending])
        return True

    # -------------------------------------------------------- planning ----
    def _committed(self, now: int) -> list[PlanStep]:
        """Running steps as they are expected to end (an overdue one: not before the next tick)."""
        self.assumed = {s: max(s.end, now + 1) for s in self.world.running()}
        return [replace(s, duration=end - s.start) for s, end in self.assumed.items()]

    def _decide(self) -> Decision:
        """Plan the remaining program from now (see the module docstring)."""
        now, committed = self.world.now(), self._committed(self.world.now())
        done = [StepResult(s, StepStatus.SUCCEEDED, s.start, s.end) for s in committed]
        res = residual(self.model, self.goal, self.results + done, now)
        if res.done:
            if committed:
                return Decision("wait", note="the program may end once the running steps end")
            return Decision("done", note="mission done")
        reason = no_plan_reason(res.model, res.goal)
        if reason:  # not for want of the broken robots: nothing to degrade to
            return self._no_plan(reason, committed)
        res = self._degraded(res)
        if res.done:
            if committed:
                return Decision("wait", note="only the running steps are still feasible")
            raise _Stop(RunStatus.FAILED, self._unfinished())
        return self._search(res, committed)

    def _search(self, res: Residual, committed: list[PlanStep]) -> Decision:
        """Plan `res`; once the planner ran out of time on it, its first branches only (runtime.horizon)."""
        while True:
            part = first_branches(res, self.horizon, self.fresh) if self.horizon else res
            self.partial = part is not res
            world_now = without_robots(part.model, self.world.broken())
            comp = Compilation(world_now, part.goal, self.encoder.compile(world_now, part.goal))
            try:
                improve = REPLAN_IMPROVE if self.results or self.pending else FIRST_IMPROVE
                result = plan_compiled(comp, self.planner, self.timeout, improve=improve)
            except (NoPlan, PlannerFailure) as err:
                reason = getattr(err, "reason", str(err))
                fewer = min(self.horizon or branches(res), branches(res)) // 2
                if fewer < 1 or getattr(err, "status", None) != NoPlan.TIMEOUT:  # out of time: try less
                    return self._no_plan(reason, committed)
                self.horizon = fewer
                self._emit("horizon", branches=fewer, why=reason)
                continue
            decision = self._accept(result.plan.steps, committed)
            decision.planner, decision.searched = result.plan.planner, True
            return decision

    def _degraded(self, res: Residual) -> Residual:
        """The residual's still-feasible part when broken robots rule the whole out (journaled on change)."""
        broken = self.world.broken()
        if not broken or not no_plan_reason(without_robots(res.model, broken), res.goal):
            self.dropped = ()
            return res
        part = degrade(res, broken)
        if not part.reasons:  # the checks and the pruning disagree: say what the checks say
            part = replace(part, reasons=(no_plan_reason(without_robots(res.model, broken), res.goal),))
        if part.reasons != self.dropped:
            self._emit("degrade", reasons=list(part.reasons), goal=part.outline)
        self.dropped = part.reasons
        return part.residual

    def _unfinished(self) -> str:
        """The run's end when only dropped parts are left."""
        return "no plan: " + "; ".join(self.dropped)

    def _no_plan(self, reason: str, committed: list[PlanStep]) -> Decision:
        if committed:  # their results may change the picture (a failure reopens a loop, ...)
            return Decision("wait", note=f"no plan now ({reason}); waiting for the running steps")
        dropped = f"; {'; '.join(self.dropped)}" if self.dropped else ""
        raise _Stop(RunStatus.FAILED, f"no plan: {reason}{dropped}")

    def _accept(self, relative: list[PlanStep], committed: list[PlanStep]) -> Decision:
        """The new plan at absolute times if the combined plan is valid, else delayed, else wait."""
        now = self.world.now()
        steps = shifted(relative, now)
        problem = self._combined(committed, steps)
        if not problem:
            return Decision("plan", steps)
        for end in sorted({s.end for s in committed if s.end > now}):  # the earliest that works
            delayed = shifted(relative, end)
            if not self._combined(committed, delayed):
                return Decision("plan", delayed, f"plan delayed to t={end} (at once: {problem})")
        if not committed:
            raise _Stop(RunStatus.FAILED, f"the new plan does not continue the run: {problem}")
        return Decision("wait", note=f"combined plan rejected ({problem}); waiting for the running steps")

    def _combined(self, committed: list[PlanStep], steps: list[PlanStep]) -> str:
        """combined_problem for history + `committed` + `steps` (a degraded goal: a legal beginning)."""
        history = [as_executed(r) for r in self.results if r.ok]
        complete = not self.dropped and not self.partial
        return combined_problem(self.model, self.goal, history, committed, steps, complete=complete)

    # -------------------------------------------------------- dispatch ----
    def _dispatch(self) -> str:
        """Start every pending step due now whose robot is not broken; why to replan, or ''."""
        now, broken = self.world.now(), self.world.broken()
        ends = [self.assumed.get(s, s.end) for s in self.world.running()]
        overdue = min((end for end in ends if end <= now), default=None)
        keep, why = [], ""
        for s in self.pending:
            if s.start > now or (overdue is not None and s.start >= overdue):
                keep.append(s)
            elif s.robot in broken:
                why = f"{local(s.robot)} is broken: {local(s.process)} not dispatched"
            else:
                started = replace(s, start=now)
                self.world.start(started)
                self.assumed[started] = started.end
                self._emit("dispatch", planned=s.start, step=step_json(started))
        self.pending = keep
        return why

    def _advance(self) -> str:
        """Run the world to the next planned start or expected end; why to replan, or ''."""
        now = self.world.now()
        marks = [s.start for s in self.pending if s.start > now]
        marks += [s.end for s in self.world.running() if s.end > now]
        until = min(marks, default=self.max_ticks)
        if min(until, self.max_ticks) <= now:
            raise _Stop(RunStatus.FAILED, f"sim time limit of {self.max_ticks * self.model.world.tick:g} s "
                                          "reached before the mission was done")
        results = self.world.advance(min(until, self.max_ticks))
        self._observe()
        for r in results:
            self.results.append(r)
            self._emit("result", **result_json(r))
            self._give_up_on_repeats(r)
        broke = self.world.broken() - self.known_broken
        self.known_broken |= broke
        lates = [lateness(r) for r in results]
        self.as_planned = None if broke or None in lates else max([0, *lates])  # type: ignore[type-var]
        if broke:
            return f"{', '.join(sorted(map(local, broke)))} broke down"
        return "; ".join(map(describe, results))

    def _give_up_on_repeats(self, result: StepResult) -> None:
        """Stop when a step failed MAX_SAME_FAILURES times with the same message (a loop retrying in vain)."""
        if result.ok:
            return
        same = [r for r in self.results if not r.ok and r.step.process == result.step.process
                and r.step.args == result.step.args and r.message == result.message]
        if len(same) >= self.max_same_failures:
            raise _Stop(RunStatus.FAILED, f"{describe(result)} ({len(same)} times; giving up)")

    # --------------------------------------------------------- records ----
    def _emit(self, type_: str, **fields) -> None:
        record = {"type": type_, "t": self.world.now(), **fields}
        self.records.append(record)
        if self.journal is not None:
            self.journal.write(record)
        if self.listener is not None:
            self.listener(record)

    def _observe(self) -> None:
        """Journal the robots' new trajectory samples (every TRAIL_EVERY ticks and the last)."""
        trail = {}
        for robot in self.model.world.robots:
            samples = self.world.trajectory(robot)[self._seen[robot]:]
            self._seen[robot] += len(samples)
            kept = [s for s in samples if s[0] % TRAIL_EVERY == 0 or s is samples[-1]]
            if kept:
                trail[robot] = [[t, round(x, 3), round(y, 3), round(a, 3)] for t, x, y, a in kept]
        if trail:
            self._emit("observe", trail=trail)

    def close(self) -> None:
        """Close the journal and the world (a PyBullet world holds a physics client)."""
        if self.journal is not None:
            self.journal.close()
        close = getattr(self.world, "close", None)
        if close is not None:
            close()

    def _finish(self, status: RunStatus, reason: str) -> RunSummary:
        now = self.world.now()
        summary = summarize(self.records, status, reason, now)
        self._emit("end", summary=summary.to_json())
        if status is RunStatus.FAILED:
            log.info("t=%d run failed: %s", now, reason)
        return summary


# -------------------------------------------------------------- starts ----
def start_record(model: m.ProcessModel, goal: m.Goal, **provenance) -> Record:
    """The journal's first line: provenance, goal, and the world layout that plots need."""
    from compiler import __version__

    w = model.world
    layout = {
        "robots": {u: r.name for u, r in w.robots.items()},
        "locations": {loc.name: list(loc.coords[:2]) for loc in w.locations.values() if loc.coords},
        "objects": {t.name: w.locations[t.location].name for t in w.things.values()
                    if t.location in w.locations},
    }
    return {"type": "start", "format": "owlsplan-journal/1", "tool": f"owlsplan {__version__}",
            **provenance, "goal": goal.process,
            "goal_inputs": [[u, v.value, v.datatype] for u, v in goal.inputs if isinstance(v, m.Const)],
            "tick_seconds": w.tick, "layout": layout}


def resume_run(run_dir: Path, listener: Listener | None = None, gui: bool = False) -> Executive:
    """An executive that continues the journaled run in `run_dir` (completed steps are not repeated)."""
    from compiler.load import load
    from runtime.journal import results_of

    journal, records = Journal.reopen(run_dir)
    start = records[0]
    model = load([Path(p) for p in start["inputs"]])
    goal = m.Goal(start["goal"], tuple((u, m.Const(v, dt)) for u, v, dt in start["goal_inputs"]))
    world = _world(start["world"], model, start["seed"], start["faults"], gui)
    history = results_of(records)
    fast_forward(world, history)
    resumed = {"type": "resume", "t": world.now(), "results": len(history)}
    journal.write(resumed)
    return Executive(model, goal, world, start["planner"], start["encoding"], start["timeout"], journal,
                     history, records + [resumed], listener)


def _world(name: str, model: m.ProcessModel, seed: int, faults: list[str], gui: bool) -> ExecutionWorld:
    from runtime.execution import create_world, parse_fault

    extra = {"gui": gui} if name == "bullet" else {}
    return create_world(name, model, seed=seed, faults=[parse_fault(f) for f in faults], **extra)


def new_run(inputs: list[Path], goal: str | None = None, goal_inputs: tuple[str, ...] = (),
            encoding: str = "htn", planner: str = "auto", timeout: float = DEFAULT_TIMEOUT, seed: int = 0,
            faults: tuple[str, ...] = (), world: str = "bullet", gui: bool = False,
            runs_dir: Path = Path("runs"), command: tuple[str, ...] = (),
            listener: Listener | None = None) -> Executive:
    """An executive for a new run, journaled under runs_dir/<id>/ (its start record written)."""
    from compiler.limits import check_ground_size
    from compiler.load import load
    from compiler.pipeline import resolve_goal
    from runtime.planning import check_planner

    create_encoding(encoding)  # usage errors (encoding, planner, goal, faults) before a run folder exists
    check_planner(planner)
    model = load(inputs)
    the_goal = resolve_goal(model, goal, goal_inputs)
    check_ground_size(model, the_goal, encoding, the_goal.process)  # "too large" before a run folder exists
    the_world = _world(world, model, seed, list(faults), gui)
    journal = Journal.create(runs_dir, local(the_goal.process))
    start = start_record(model, the_goal, command=list(command), inputs=[str(p.resolve()) for p in inputs],
                         seed=seed, faults=list(faults), world=world, encoding=encoding, planner=planner,
                         timeout=timeout)
    journal.write(start)
    return Executive(model, the_goal, the_world, planner, encoding, timeout, journal, records=[start],
                     listener=listener)
