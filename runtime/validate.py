"""Check a timed plan against OWL-S semantics: the independent oracle.

It never looks at an encoding: it replays the plan on the intermediate model.
Each step is checked on its own (atomic process, argument types, agent,
capabilities, duration with travel, preconditions), then the program: the
steps must be a legal execution of the goal program (runtime.program); then
the plan's use of hardware and target locations; last, the steps must leave
the program finished. The plan is complete, so readings of its steps that
later steps cannot finish are dropped on the way (runtime.lookahead).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from compiler import model as m
from runtime.collection import fewer_collections
from runtime.lookahead import Lookahead, OutOfTime
from runtime.plan import Plan, PlanStep
from runtime.program import (
    Program,
    ProgressError,
    initial_program,
    is_final,
    local,
    progress,
    step_order,
    type_ok,
)
from runtime.timeline import Timeline, consumed, step_env

log = logging.getLogger(__name__)


WITNESS_READINGS = 16  # readings the first, capped replay keeps per step


class Verdict(Enum):
    VALID = "valid"
    INVALID = "invalid"
    UNDECIDED = "undecided"  # the check ran out of the time it was given


@dataclass(frozen=True)
class ValidationResult:
    """The verdict and, when invalid, the first violation in OWL-S terms."""

    verdict: Verdict
    reason: str = ""
    step: PlanStep | None = None

    def __post_init__(self) -> None:
        if self.verdict is not Verdict.VALID and not self.reason:
            raise ValueError(f"an {self.verdict.name} result needs a reason")

    @property
    def ok(self) -> bool:
        return self.verdict is Verdict.VALID


VALID = ValidationResult(Verdict.VALID)


def _invalid(reason: str, step: PlanStep | None = None) -> ValidationResult:
    return ValidationResult(Verdict.INVALID, reason, step)


# ------------------------------------------------------------ one step ----
@dataclass(frozen=True)
class StepCheck:
    """What a per-step check sees."""

    step: PlanStep
    process: m.AtomicProcess
    model: m.ProcessModel
    timeline: Timeline

    @property
    def who(self) -> str:
        by = f" by {local(self.step.robot)}" if self.step.robot else ""
        return f"{self.process.name}{by} at t={self.step.start}"

    def robot(self) -> m.Robot | None:
        """The acting robot (the agent argument), None for agent-less steps."""
        if self.process.agent is None:
            return None
        agent = dict(self.step.args).get(self.process.agent)
        return self.model.world.robots.get(str(agent.value)) if agent is not None else None


def _check_args(c: StepCheck) -> str | None:
    """Every input is given, and every argument fits its parameter's type."""
    values = dict(c.step.args)
    for p in c.process.parameters:
        value = values.get(p.uri)
        if value is None:
            if p.role is m.Role.INPUT:
                return f"{c.who} lacks its input {p.name}"
        elif not type_ok(p.type, value, c.model.world):
            return f"{c.who} has {p.name}={value}, which is not a {local(p.type)}"
    return None


def _check_agent(c: StepCheck) -> str | None:
    """The step's robot is the process's agent argument, and a robot of the world."""
    if c.process.agent is None:
        return None
    robot = c.robot()
    if robot is None:
        return f"{c.who}: its agent argument is not a robot of the world"
    if c.step.robot is not None and c.step.robot != robot.uri:
        return f"{c.who}: the step names robot {local(c.step.robot)} but its agent is {robot.name}"
    return None


def _check_capabilities(c: StepCheck) -> str | None:
    """The robot has hardware of every required class (subclasses qualify)."""
    robot = c.robot()
    for cls in c.process.requires if robot is not None else ():
        if not robot.has_capability(cls):
            return f"{c.who}: {robot.name} has no {local(cls)}, required by {c.process.name}"
    return None


def expected_duration(c: StepCheck) -> int | str:
    """The modelled duration of the step in ticks, or why it cannot be computed."""
    d = c.process.duration
    if d.travel_to is None:
        return d.ticks
    robot, target = c.robot(), m.drive_target(c.process, c.step.args)
    if robot is None or target is None:
        return d.ticks
    world = c.model.world
    origin = c.timeline.location_at(robot.uri, c.step.start)
    for uri in (origin, str(target.value)):
        if uri is not None and uri not in world.locations:
            return f"{c.who}: {local(uri)} is not a location with coordinates"
    if origin is None:  # a robot placed nowhere starts where it first drives to
        return d.ticks
    return d.ticks + world.travel_ticks(robot.uri, origin, str(target.value))


def _check_duration(c: StepCheck) -> str | None:
    """The step lasts as long as modelled (fixed ticks plus travel)."""
    want = expected_duration(c)
    if isinstance(want, str):
        return want
    if c.step.duration != want:
        return f"{c.who} lasts {c.step.duration} ticks, modelled {want}"
    return None


def _check_preconditions(c: StepCheck) -> str | None:
    """The preconditions hold when the step starts."""
    state = c.timeline.state_at(c.step.start)
    if not state.holds(c.process.preconditions, step_env(c.process, c.step)):
        return f"{c.who}: the preconditions of {c.process.name} do not hold at t={c.step.start}"
    return None


STEP_CHECKS: tuple[Callable[[StepCheck], str | None], ...] = (
    _check_args, _check_agent, _check_capabilities, _check_duration, _check_preconditions,
)


def check_step(step: PlanStep, model: m.ProcessModel, timeline: Timeline) -> str | None:
    """The first problem of one step on its own, or None."""
    proc = model.processes.get(step.process)
    if not isinstance(proc, m.AtomicProcess):
        what = "a composite process" if proc is not None else "not a process of the model"
        return f"{local(step.process)} at t={step.start}: {what}; plan steps are atomic processes"
    c = StepCheck(step, proc, model, timeline)
    for check in STEP_CHECKS:
        problem = check(c)
        if problem:
            return problem
    return None


# ----------------------------------------------------------- resources ----
@dataclass(frozen=True)
class Demand:
    """One resource a step holds from start to end: any one of `options`."""

    what: str  # for messages: "AMIGO's Kinect", "location near", "robot AMIGO"
    options: tuple[str, ...]  # resource ids, least capable first


def demands(step: PlanStep, model: m.ProcessModel) -> list[Demand]:
    """The hardware items (or the whole robot), target location and used-up facts of a step."""
    proc = model.processes.get(step.process)
    if not isinstance(proc, m.AtomicProcess):  # reported by check_step
        return []
    c = StepCheck(step, proc, model, Timeline(model, ()))
    out = []
    robot = c.robot()
    if robot is not None:
        if not proc.requires or proc.duration.travel_to:  # no hardware named, or driving: all of it
            out += _whole_robot(robot)
        else:
            for cls in dict.fromkeys(proc.requires):
                items = sorted((h for h in robot.hardware if cls in h.types), key=lambda h: len(h.types))
                out.append(Demand(f"{robot.name}'s {local(cls)}", tuple(h.uri for h in items)))
    target = m.drive_target(proc, step.args)
    if target is not None:
        out.append(Demand(f"location {local(str(target.value))}", ("loc:" + str(target.value),)))
    for atom in sorted(consumed(proc, step), key=repr):  # e.g. a can two arms would hand over
        out.append(Demand(f"the fact {_show(atom)} it uses up", ("fact:" + repr(atom),)))
    return out


def _show(atom: m.Atom) -> str:
    return f"{local(atom.predicate)}({', '.join(local(str(a.value)) for a in atom.args)})"


def _whole_robot(robot: m.Robot) -> list[Demand]:
    """The robot token and every item it carries: no other action of the robot may overlap."""
    what = f"robot {robot.name}"
    return [Demand(what, (robot.uri,))] + [Demand(what, (h.uri,)) for h in robot.hardware]


Holding = tuple[str, PlanStep]  # resource id, the step holding it


class _Assigner:
    """Find items for every step so that no item serves two overlapping steps (DFS)."""

    BUDGET = 20000  # search nodes; plans are small, this only guards pathological cases

    def __init__(self, steps: list[PlanStep], model: m.ProcessModel):
        self.items = [(s, demands(s, model)) for s in steps]
        self.deepest: tuple[int, str, PlanStep] | None = None
        self.left = self.BUDGET

    def blocked(self, i: int, why: str) -> None:
        if self.deepest is None or i > self.deepest[0]:
            self.deepest = (i, why, self.items[i][0])

    def run(self, i: int = 0, held: tuple[Holding, ...] = ()) -> bool:
        if i == len(self.items):
            return True
        self.left -= 1
        if self.left < 0:
            return False
        step, needs = self.items[i]
        held = tuple(h for h in held if h[1].end > step.start)
        return any(self.run(i + 1, held + tuple((r, step) for r in choice))
                   for choice in self.choices(i, needs, held, ()))

    def choices(self, i: int, needs: list[Demand], held: tuple[Holding, ...],
                chosen: tuple[str, ...]):
        """Every way to pick a free option for each demand (one item may serve several)."""
        if not needs:
            yield chosen
            return
        need, busy = needs[0], {r: s for r, s in held}
        free = [r for r in need.options if r not in busy or r in chosen]
        if not free:
            other = busy[need.options[0]] if need.options else None
            self.blocked(i, f"overlaps {_who(other)} on {need.what}" if other else need.what)
        for r in free:
            yield from self.choices(i, needs[1:], held, chosen + (r,))


def _who(step: PlanStep) -> str:
    by = f" by {local(step.robot)}" if step.robot else ""
    return f"{local(step.process)}{by} at t={step.start}..{step.end}"


def resource_problem(steps: list[PlanStep], model: m.ProcessModel) -> tuple[str, PlanStep] | None:
    """The first resource conflict that no assignment of items avoids, or None."""
    assigner = _Assigner(sorted(steps, key=lambda s: (s.start, s.end, s.process)), model)
    if assigner.run() or assigner.deepest is None:
        if assigner.left < 0:
            log.warning("resource check gave up after %d search nodes", assigner.BUDGET)
        return None
    _, why, step = assigner.deepest
    return f"{_who(step)} {why}", step


# ------------------------------------------------------------ validate ----
@fewer_collections()
def validate(plan: Plan, model: m.ProcessModel, goal: m.Goal, deadline: float = math.inf) -> ValidationResult:
    """Whether `plan` is a legal, complete execution of `goal` in `model`.

    With a `deadline` (time.monotonic()) only the verdict counts: the check
    is UNDECIDED once past it, and an invalid plan's reason is the pruned
    replay's (not necessarily the first violation). A caller choosing among
    candidates (runtime.improve) sets one; a plan shown or run is checked
    without.
    """
    if abs(plan.tick - model.world.tick) > 1e-9:
        return _invalid(f"the plan counts ticks of {plan.tick} s, the world {model.world.tick} s")
    timeline = Timeline(model, plan.steps)
    for step in plan.steps:
        problem = check_step(step, model, timeline)
        if problem:
            return _invalid(problem, step)
    try:
        program = _replay(plan, model, goal, deadline)
    except OutOfTime:
        return ValidationResult(Verdict.UNDECIDED, "the readings of the steps outgrew the time allowed")
    if isinstance(program, ProgressError):
        return _invalid(program.reason, program.step)
    conflict = resource_problem(plan.steps, model)
    if conflict:
        return _invalid(*conflict)
    done, why = is_final(program)
    if not done:
        return _invalid(why)
    log.info("plan of %d steps is valid (makespan %d ticks)", len(plan.steps), plan.makespan)
    return VALID


def _replay(plan: Plan, model: m.ProcessModel, goal: m.Goal, deadline: float) -> Program | ProgressError:
    """The goal program after the plan's steps, or why they are not a legal execution.

    Cheapest pass first. When the steps' paths name the composite runs they
    serve, a replay reading each step as that run's Perform alone (few readings),
    or as any Perform where no reading can take it so (a stale path), proves
    the plan valid when it ends finished; paths are hints, so when it fails it
    proves nothing. A replay keeping the first WITNESS_READINGS readings
    later steps can finish (runtime.lookahead) proves the plan valid when it
    ends finished; when it fails it proves nothing, unless the cap never cut.
    Then all readings later steps can finish: when that replay ends finished,
    that is the verdict. Otherwise, if it dropped any and no deadline asks for
    the verdict alone, every reading is replayed, so the first violation is the
    one all readings meet.
    """
    steps = sorted(plan.steps, key=step_order)
    first = Lookahead(model, steps, deadline=deadline, cap=WITNESS_READINGS)  # the passes share its tables
    if any(len(s.path) > 1 for s in steps):
        outcome = _progress(model, goal, plan.steps, first, by_run=True, loose=True)
        if _finished(outcome):
            return outcome
        log.debug("replay by the steps' runs failed: replaying any reading")
    look = first.again(cap=WITNESS_READINGS)
    outcome = _progress(model, goal, plan.steps, look)
    if look.cut and not _finished(outcome):
        log.debug("capped replay failed after cutting %d readings: replaying all that can finish", look.cut)
        look = first.again()
        outcome = _progress(model, goal, plan.steps, look)
    if _finished(outcome) or not look.pruned or deadline < math.inf:
        return outcome
    log.debug("pruned replay failed after dropping %d readings: replaying all", look.pruned)
    return _progress(model, goal, plan.steps, None)


def _progress(model: m.ProcessModel, goal: m.Goal, steps: list[PlanStep],
              keep: Lookahead | None, by_run: bool = False, loose: bool = False) -> Program | ProgressError:
    """The goal program after `steps`, or the error that stopped it."""
    try:
        return progress(initial_program(model, goal), steps, keep=keep, by_run=by_run, loose=loose)
    except ProgressError as err:
        return err


def _finished(outcome: Program | ProgressError) -> bool:
    return isinstance(outcome, Program) and is_final(outcome)[0]
