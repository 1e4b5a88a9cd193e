"""The seed's planning method as a baseline peer: enumerate executions of the goal program.

Depth-first search with backtracking over the interpreter's executions
(runtime.program, the validator's semantics): at each point every atomic
Perform the program allows next, with every robot and binding that fits, is
scheduled at the earliest time allowed (runtime.baseline_steps) and tried in
order of start time. The search stops after `max_plans` complete plans (the
seed stopped after 100) or at the timeout, and keeps the cheapest plan by the
ranked objective: makespan, robots used, busy time. Sound prunes drop
configurations that commit a must-run step to an incapable robot or to
static facts that do not hold (runtime.baseline_prune). The plan it returns has
passed runtime.validate (checked once at the end: validation costs as much as
a whole execution).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from compiler.pipeline import Compilation
from runtime.baseline_prune import Pruner
from runtime.baseline_steps import Held, Placed, Scheduler, bindings, frontier, is_done
from runtime.plan import Plan
from runtime.program import Program, ProgressError, initial_program, progress
from runtime.timeline import Timeline
from runtime.validate import validate

log = logging.getLogger(__name__)

STATUSES = ("solved", "no-plan", "timeout")
MAX_PLANS = 100  # as in the seed
KEEP = 5  # cheapest complete executions kept for validation at the end
PLANNER_NAME = "baseline"


@dataclass
class BaselineResult:
    """What the enumeration found: the cheapest plan, how many complete plans, how long."""

    status: str  # one of STATUSES: solved (a plan, even at the timeout), no-plan (space exhausted), timeout
    plan: Plan | None
    plans_found: int
    seconds: float
    nodes: int = 0  # executions tried (search nodes)
    timed_out: bool = False

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown baseline status {self.status!r} (known: {', '.join(STATUSES)})")
        if (self.status == "solved") != (self.plan is not None):
            raise ValueError(f"baseline status {self.status} does not fit plan={self.plan is not None}")


def objective(plan: Plan) -> tuple[int, int, int]:
    """The ranked objective: makespan, robots used, total busy time (lower is better)."""
    return plan.makespan, len(plan.robots), plan.busy_time


def execution_size(model: m.ProcessModel, c: m.Construct | None) -> int:
    """Steps of the longest execution of `c`, loops iterating once (composites expanded)."""
    if c is None:
        return 0
    if isinstance(c, m.Perform):
        proc = model.processes.get(c.process)
        return execution_size(model, proc.body) if isinstance(proc, m.CompositeProcess) else 1
    sizes = [execution_size(model, x) for x in m.children(c)]
    if isinstance(c, (m.Choice, m.IfThenElse)):
        return max(sizes, default=0)
    return sum(sizes)


def step_limit(model: m.ProcessModel, goal: m.Goal) -> int:
    """A depth bound, since loops could run forever: twice the longest single-pass execution, plus slack."""
    return 2 * execution_size(model, m.Perform(goal.process, process=goal.process)) + 10


@dataclass
class _Frame:
    program: Program
    children: Iterator[tuple[Program, Held]]


@dataclass
class Enumeration:
    """Depth-first enumeration of executions; keeps the cheapest valid complete plan."""

    model: m.ProcessModel
    goal: m.Goal
    deadline: float
    max_plans: int
    complete: list[tuple[tuple[int, int, int], int, Plan]] = field(default_factory=list)
    found: int = 0
    nodes: int = 0
    robot_rank: dict[str, int] = field(default_factory=dict)
    pruner: Pruner = field(init=False)

    def __post_init__(self) -> None:
        self.robot_rank = {uri: i for i, uri in enumerate(self.model.world.robots)}
        self.pruner = Pruner(self.model)

    def run(self) -> bool:
        """Search until done, `max_plans` plans or the deadline; whether the deadline stopped it."""
        limit = step_limit(self.model, self.goal)
        stack = self.visit(initial_program(self.model, self.goal), ())
        while stack and self.found < self.max_plans:
            if time.monotonic() > self.deadline:
                return True
            child = next(stack[-1].children, None)
            if child is None:
                stack.pop()
            elif len(child[0].steps) <= limit:
                stack += self.visit(*child)
        return False

    def visit(self, program: Program, held: Held) -> list[_Frame]:
        """Record a complete execution, else the frame that expands it."""
        self.nodes += 1
        timeline = program.timeline()  # one per node: frontier, final test and scheduling share it
        if is_done(program, timeline):
            self.record(program)
            return []
        return [_Frame(program, self.successors(program, held, timeline))]

    def candidates(self, program: Program, held: Held, timeline: Timeline) -> list[Placed]:
        """Every next step the program allows, at its earliest start, earliest first."""
        floor = max((s.start for s in program.steps), default=0)
        scheduler = Scheduler(self.model, timeline, held, floor)
        placed: dict = {}
        for w, env in frontier(program, timeline):
            for args in bindings(w, env, self.model):
                hit = scheduler.earliest(w, args)
                if hit is not None:
                    # one step for identical Performs (anonymous twin branches): the interpreter
                    # keeps every reading, so trying each twin would only repeat the search
                    placed.setdefault(replace(hit[0], path=()), hit)
        rank = self.robot_rank
        return sorted(placed.values(), key=lambda p: (p[0].start, p[0].end, rank.get(p[0].robot or "", -1),
                                                      p[0].process, repr(p[0].args)))

    def successors(self, program: Program, held: Held, timeline: Timeline) -> Iterator[tuple[Program, Held]]:
        """The programs after each candidate step the interpreter accepts."""
        for step, items in self.candidates(program, held, timeline):
            try:
                nxt = self.pruner.live(progress(program, [step]))
            except ProgressError:
                continue
            if not nxt.configs:
                continue
            yield nxt, held + tuple((r, step.start, step.end) for r in items)

    def record(self, program: Program) -> None:
        """Count a complete execution; keep the cheapest few (validated once the search ends)."""
        self.found += 1
        plan = Plan(list(program.steps), tick=self.model.world.tick, planner=PLANNER_NAME)
        self.complete.append((objective(plan), self.found, plan))
        self.complete.sort(key=lambda c: c[:2])
        del self.complete[KEEP:]

    def cheapest_valid(self) -> Plan | None:
        """The cheapest complete execution the validator accepts (all should be)."""
        for _, _, plan in self.complete:
            verdict = validate(plan, self.model, self.goal)
            if verdict.ok:
                return plan
            log.warning("baseline: an execution failed validation (%s); next cheapest", verdict.reason)
        return None


def plan_model(model: m.ProcessModel, goal: m.Goal, timeout: float = 60.0,
               max_plans: int = MAX_PLANS) -> BaselineResult:
    """Enumerate executions of `goal` in `model`; the cheapest of at most `max_plans` plans."""
    t0 = time.monotonic()
    search = Enumeration(model, goal, t0 + timeout, max_plans)
    timed_out = search.run()
    best = search.cheapest_valid()
    seconds = time.monotonic() - t0
    status = "solved" if best is not None else ("timeout" if timed_out else "no-plan")
    log.info("baseline: %s, %d plans in %.2f s (%d nodes)", status, search.found, seconds, search.nodes)
    return BaselineResult(status, best, search.found, seconds, search.nodes, timed_out)


def plan_baseline(comp: Compilation, timeout: float = 60.0, max_plans: int = MAX_PLANS) -> BaselineResult:
    """The seed's method on a compiled problem (it uses only the model and the goal)."""
    return plan_model(comp.model, comp.goal, timeout, max_plans)
