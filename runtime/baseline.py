"""The seed's planning method as a baseline peer: enumerate executions of the goal program.

Depth-first search with backtracking over the interpreter's executions
(runtime.program, the validator's semantics): at each point every atomic
Perform the program allows next, with every robot and binding that fits, is
scheduled at the earliest time allowed (runtime.baseline_steps) and tried in
order of start time. The search stops after `max_plans` complete plans (the
seed stopped after 100) or at the timeout, and keeps the cheapest plan by the
ranked objective: makespan, robots used, busy time. Every plan it counts has
passed runtime.validate.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass, field

from compiler import model as m
from compiler.pipeline import Compilation
from runtime.baseline_steps import Held, Placed, Scheduler, bindings, frontier
from runtime.plan import Plan
from runtime.program import Program, ProgressError, final, initial_program, progress
from runtime.validate import validate

log = logging.getLogger(__name__)

STATUSES = ("solved", "no-plan", "timeout")
MAX_PLANS = 100  # as in the seed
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


def step_limit(model: m.ProcessModel) -> int:
    """A depth bound: loops could otherwise run forever; twice the Performs plus slack is plenty."""
    performs = sum(isinstance(c, m.Perform) for p in model.composite if p.body is not None
                   for c in m.walk(p.body))
    return 2 * performs + 10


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
    best: Plan | None = None
    found: int = 0
    nodes: int = 0
    robot_rank: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.robot_rank = {uri: i for i, uri in enumerate(self.model.world.robots)}

    def run(self) -> bool:
        """Search until done, `max_plans` plans or the deadline; whether the deadline stopped it."""
        root = initial_program(self.model, self.goal)
        if final(root):
            self.record(root)
            return False
        limit, stack = step_limit(self.model), [_Frame(root, self.successors(root, ()))]
        while stack and self.found < self.max_plans:
            if time.monotonic() > self.deadline:
                return True
            child = next(stack[-1].children, None)
            if child is None:
                stack.pop()
                continue
            self.nodes += 1
            program, held = child
            if final(program):
                self.record(program)
            elif len(program.steps) < limit:
                stack.append(_Frame(program, self.successors(program, held)))
        return False

    def candidates(self, program: Program, held: Held) -> list[Placed]:
        """Every next step the program allows, at its earliest start, earliest first."""
        floor = max((s.start for s in program.steps), default=0)
        scheduler = Scheduler(self.model, program.timeline(), held, floor)
        placed: dict = {}
        for w, env in frontier(program):
            for args in bindings(w, env, self.model):
                hit = scheduler.earliest(w, args)
                if hit is not None:
                    placed.setdefault(hit[0], hit)
        rank = self.robot_rank
        return sorted(placed.values(), key=lambda p: (p[0].start, p[0].end, rank.get(p[0].robot or "", -1),
                                                      p[0].process, repr(p[0].args)))

    def successors(self, program: Program, held: Held) -> Iterator[tuple[Program, Held]]:
        """The programs after each candidate step the interpreter accepts."""
        for step, items in self.candidates(program, held):
            try:
                nxt = progress(program, [step])
            except ProgressError:
                continue
            yield nxt, held + tuple((r, step.start, step.end) for r in items)

    def record(self, program: Program) -> None:
        """Count a complete execution that the validator accepts; keep it if it is the cheapest."""
        plan = Plan(list(program.steps), tick=self.model.world.tick, planner=PLANNER_NAME)
        verdict = validate(plan, self.model, self.goal)
        if not verdict.ok:
            log.warning("baseline: a complete execution failed validation (%s); skipped", verdict.reason)
            return
        self.found += 1
        if self.best is None or objective(plan) < objective(self.best):
            self.best = plan


def plan_model(model: m.ProcessModel, goal: m.Goal, timeout: float = 60.0,
               max_plans: int = MAX_PLANS) -> BaselineResult:
    """Enumerate executions of `goal` in `model`; the cheapest of at most `max_plans` plans."""
    t0 = time.monotonic()
    search = Enumeration(model, goal, t0 + timeout, max_plans)
    timed_out = search.run()
    seconds = time.monotonic() - t0
    status = "solved" if search.best is not None else ("timeout" if timed_out else "no-plan")
    log.info("baseline: %s, %d plans in %.2f s (%d nodes)", status, search.found, seconds, search.nodes)
    return BaselineResult(status, search.best, search.found, seconds, search.nodes, timed_out)


def plan_baseline(comp: Compilation, timeout: float = 60.0, max_plans: int = MAX_PLANS) -> BaselineResult:
    """The seed's method on a compiled problem (it uses only the model and the goal)."""
    return plan_model(comp.model, comp.goal, timeout, max_plans)
