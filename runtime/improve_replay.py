"""Re-time a list of steps: place each at its earliest start through the interpreter.

A plan is decoded from an ordered list of step specifications (PlanSteps
whose times are ignored): in list order, each step is matched to an atomic
Perform the program (runtime.program) allows next, placed at the earliest
moment its program order, resources, preconditions and the previous start
allow (runtime.baseline_steps.Scheduler; durations recomputed, so travel
follows where the robot really is), and consumed by the interpreter. That
"left-shifts" every step, and the interpreter is the legality check, so
candidates need no separate validation (accepted plans are validated once).

A spec whose values no longer fit (a drink moved to another robot's group,
a location left over from an older binding) is repaired: values the move
did not pin are re-chosen, nearest to the spec first. A spec that fits
nowhere is dropped, and steps the program still needs are appended greedily
(earliest start first), so every list decodes to a complete plan or to None.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

from compiler import model as m
from runtime.baseline import step_limit
from runtime.baseline_steps import Held, Placed, Scheduler, bindings, frontier, is_done
from runtime.plan import Plan, PlanStep
from runtime.program import Program, ProgressError, Waiting, initial_program, progress
from runtime.timeline import same_value

log = logging.getLogger(__name__)

Pins = frozenset  # of (spec index, parameter URI): values a move set and the repair must keep
NO_PINS: Pins = Pins()
REPAIR_LIMIT = 400  # binding combinations tried for one spec before it is dropped


@dataclass(frozen=True)
class Point:
    """The replay before one placed step: the program so far and the resources held."""

    program: Program
    held: Held


@dataclass
class Decoded:
    """A replayed list: the steps in placement order, what each matched, and where replay stood."""

    steps: list[PlanStep]
    links: list[tuple[tuple[str, m.Term], ...]]  # per step: the matched Perform's terms
    points: list[Point]  # points[i]: before steps[i], the last after all (reused by later decodes)
    origin: list[int]  # per step: the index of the spec it came from, -1 when appended
    plan: Plan
    dropped: int = 0
    completed: int = 0


@dataclass
class Replayer:
    """Decodes step lists for one model and goal; `template` gives the plan's tick and labels."""

    model: m.ProcessModel
    goal: m.Goal
    template: Plan
    limit: int = 0
    replays: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        self.limit = self.limit or max(step_limit(self.model, self.goal), 2 * len(self.template.steps) + 10)

    def start(self) -> Point:
        return Point(initial_program(self.model, self.goal), ())

    def decode(self, specs: list[PlanStep], base: Decoded | None = None, keep: int = 0,
               pins: Pins = NO_PINS) -> Decoded | None:
        """Replay `specs`; the first `keep` are `base`'s own first steps (their points are reused)."""
        self.replays += 1
        keep = min(keep, len(base.steps)) if base is not None else 0
        steps = list(base.steps[:keep]) if base else []
        links = list(base.links[:keep]) if base else []
        points = list(base.points[:keep + 1]) if base and keep else [self.start()]
        origin = list(range(keep))
        for i in range(keep, len(specs)):
            hit = self._place(points[-1], specs[i], {u for j, u in pins if j == i})
            if hit is not None:
                self._append(hit, steps, links, points)
                origin.append(i)
        placed = len(steps)
        completed = self._complete(steps, links, points)
        if completed is None:
            return None
        plan = Plan(list(steps), self.template.tick, self.template.encoding, self.template.planner)
        return Decoded(steps, links, points, origin + [-1] * completed, plan,
                       len(specs) - placed, completed)

    def _append(self, hit: tuple[PlanStep, tuple, Point], steps: list, links: list, points: list) -> None:
        step, terms, after = hit
        steps.append(step)
        links.append(terms)
        points.append(after)

    def _place(self, at: Point, spec: PlanStep, pinned: set[str]) -> tuple[PlanStep, tuple, Point] | None:
        """The spec placed at its earliest start (repaired if needed) and the replay after it."""
        timeline = at.program.timeline()
        scheduler = self._scheduler(at, timeline)
        options = [(w, env) for w, env in frontier(at.program, timeline) if w.perform.process == spec.process]
        wanted = dict(spec.args)
        exact = [(w, env, wanted) for w, env in options if _fits(w, env, wanted)]
        hit = self._first(at, scheduler, exact, spec)
        if hit is None:
            hit = self._first(at, scheduler, self._repairs(options, wanted, pinned), spec)
        return hit

    def _scheduler(self, at: Point, timeline) -> Scheduler:
        steps = at.program.steps
        floor = max((s.start for s in steps), default=0)
        # every end is a moment a step may start (agent-less steps hold no resource)
        ends = tuple((f"end:{i}", s.end, s.end) for i, s in enumerate(steps))
        return Scheduler(self.model, timeline, at.held + ends, floor)

    def _first(self, at: Point, scheduler: Scheduler, tries, spec: PlanStep, enough: int = 8):
        """The earliest placement among `tries` (the first `enough` that fit) the interpreter accepts."""
        placed: list[tuple[Placed, Waiting]] = []
        for w, _env, args in tries:
            hit = scheduler.earliest(w, args)
            if hit is not None:
                placed.append((hit, w))
            if len(placed) >= enough:  # repairs come fewest changes first: the first few will do
                break
        placed.sort(key=lambda p: (p[0][0].start, p[0][0].end))
        for (step, items), w in placed:
            step = replace(step, path=spec.path if spec.path[-1:] == (w.perform.uri,) else step.path)
            try:
                program = progress(at.program, [step])
            except ProgressError:
                continue
            held = at.held + tuple((r, step.start, step.end) for r in items)
            return step, w.perform.args, Point(program, held)
        return None

    def _repairs(self, options, wanted: dict[str, m.Const], pinned: set[str]):
        """Other bindings of the spec's Performs, pinned values kept, fewest changes first."""
        out = []
        for w, env in options:
            for n, args in enumerate(bindings(w, env, self.model)):
                if n >= REPAIR_LIMIT:
                    break
                if all(u not in wanted or u not in args or same_value(args[u], wanted[u]) for u in pinned):
                    changed = sum(1 for u, v in args.items() if u in wanted and not same_value(v, wanted[u]))
                    out.append((changed, len(out), (w, env, {**wanted, **args})))
        return [t for _, _, t in sorted(out, key=lambda o: o[:2])]

    def _complete(self, steps: list, links: list, points: list) -> int | None:
        """Append the steps the program still needs, earliest first; how many, or None if stuck."""
        added = 0
        while not is_done(points[-1].program, points[-1].program.timeline()):
            if len(steps) >= self.limit:
                return None
            hit = self._greedy(points[-1])
            if hit is None:
                return None
            self._append(hit, steps, links, points)
            added += 1
        return added

    def _greedy(self, at: Point) -> tuple[PlanStep, tuple, Point] | None:
        """The earliest step any Perform allowed next can take, with any binding."""
        timeline = at.program.timeline()
        scheduler = self._scheduler(at, timeline)
        tries = [(w, env, args) for w, env in frontier(at.program, timeline)
                 for n, args in enumerate(bindings(w, env, self.model)) if n < REPAIR_LIMIT]
        return self._first(at, scheduler, tries, PlanStep(0, 0, "", ()), enough=len(tries))


def _fits(w: Waiting, env: dict[m.Var, m.Const], args: dict[str, m.Const]) -> bool:
    """Whether the spec's values agree with the Perform's constants and bound variables."""
    for uri, term in w.perform.args:
        value = args.get(uri)
        bound = term if isinstance(term, m.Const) else env.get(term)
        if value is not None and bound is not None and not same_value(bound, value):
            return False
    return True


def specs_of(plan: Plan) -> list[PlanStep]:
    """A plan's steps in start order: the list the replay decodes."""
    return sorted(plan.steps, key=lambda s: (s.start, s.end, s.process))
