"""Re-time a list of steps: place each at its earliest start through the interpreter.

A plan is decoded from an ordered list of step specifications (PlanSteps
whose times are ignored): in list order, each step is matched to an atomic
Perform the program (runtime.program) allows next, placed at the earliest
moment its program order, resources, preconditions and the previous start
allow (runtime.baseline_steps.Scheduler; durations recomputed, so travel
follows where the robot really is), and consumed by the interpreter. That
"left-shifts" every step, and the interpreter is the legality check, so
candidates need no separate validation (accepted plans are validated once).

A spec whose values no longer fit is repaired: values the move did not pin
are re-chosen, fewest changes first, but never to a value another spec gives
the same parameter (that would take another group's can or place). A spec that fits
nowhere is dropped, and steps the program still needs are appended greedily
(earliest start first, a few alternatives tried where that leads nowhere),
so every list decodes to a complete plan or to None. Appended steps may be
forbidden some Performs: that is how a ruined Choice branch comes back as
another (runtime.improve_ruin).

A spec whose path names the composite runs it serves (runtime.program's
by_run) is placed on that run's Perform first and read as it alone; a spec
naming no run is read as the Perform it was placed on, as list scheduling
does. Every placed step names the run it was placed on, so the next replay of
the plan and the validator read it alike. Where readings stay open (a spec
placed on another run than its own), those kept per step are capped; those the
specs still to come can finish are kept first (runtime.improve_ahead), else a
big party's replay loses the reading of which guest each PickUp serves and
gets stuck.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from runtime.baseline import step_limit
from runtime.baseline_prune import Pruner
from runtime.baseline_steps import Held, Placed, Scheduler, bindings, frontier, is_done
from runtime.improve_ahead import Ahead
from runtime.plan import Plan, PlanStep
from runtime.program import Mark, Program, ProgressError, Waiting, initial_program, local, progress, type_ok
from runtime.timeline import same_value

log = logging.getLogger(__name__)

Judge = tuple[Ahead, int] | None  # the whole spec list and the index of the spec being placed
Pins = frozenset  # of (spec index, parameter URI): values a move set and the repair must keep
NO_PINS: Pins = Pins()
REPAIR_LIMIT = 400  # binding combinations tried for one spec before it is dropped
# Readings of the steps so far kept (four cans picked before anyone is served fit 4! ways, and the
# interpreter's cost grows with them: 4x12 party 33 s a replay with 32, 18 s with 8). Those the specs
# still to come can finish are kept first; a later step that needed a dropped one is repaired or dropped.
MAX_READINGS = 8
COMPLETE_WIDTH, COMPLETE_NODES = 3, 40  # appended steps tried per point, and in all, before a replay is stuck
# A replay that drops more specs than this is given up as stuck: drops cascade (a dropped step's effects
# were the next ones' preconditions), each costs a full repair search (an 8x30 party replay stuck after
# 73 drops took 61 s against 9 s for a clean one), and no replay that local search adopted on the 4x12
# party dropped any.
MIN_DROPS, DROP_SHARE = 5, 0.05


@dataclass(frozen=True)
class Point:
    """The replay before one placed step: the program so far and the resources held."""

    program: Program
    held: Held


@dataclass(frozen=True)
class Hit:
    """A placed step, the Perform it matched (and the others of its process then), the replay after it."""

    step: PlanStep
    perform: Waiting
    after: Point
    others: tuple[Waiting, ...] = ()


@dataclass
class Decoded:
    """A replayed list: the steps in placement order, what each matched, and where replay stood."""

    steps: list[PlanStep] = field(default_factory=list)
    links: list[tuple[tuple[str, m.Term], ...]] = field(default_factory=list)  # the matched terms
    marks: list[Mark] = field(default_factory=list)  # when program order let each start, and why
    points: list[Point] = field(default_factory=list)  # before each step, and after the last
    origin: list[int] = field(default_factory=list)  # the spec each step came from, -1 if appended
    others: list[tuple[Waiting, ...]] = field(default_factory=list)  # Performs of its process then
    performs: list[str] = field(default_factory=list)  # the URI of the Perform each step matched
    plan: Plan = field(default_factory=Plan)  # the steps by start; paths as relink reads them
    dropped: int = 0
    completed: int = 0

    def prefix(self, keep: int) -> Decoded:
        """The first `keep` steps, to go on from."""
        return Decoded(self.steps[:keep], self.links[:keep], self.marks[:keep], self.points[:keep + 1],
                       self.origin[:keep], self.others[:keep], self.performs[:keep])

    def pop(self) -> None:
        """Take back the last placed step."""
        for part in (self.steps, self.links, self.marks, self.points, self.origin, self.others,
                     self.performs):
            part.pop()

    def append(self, hit: Hit, origin: int) -> None:
        """Record a placed step (origin: its spec's index, -1 if appended)."""
        self.steps.append(hit.step)
        self.links.append(hit.perform.perform.args)
        self.marks.append(hit.perform.ready)
        self.points.append(hit.after)
        self.origin.append(origin)
        self.others.append(hit.others)
        self.performs.append(hit.perform.perform.uri)


@dataclass
class Replayer:
    """Decodes step lists for one model and goal; `template` gives the plan's tick and labels."""

    model: m.ProcessModel
    goal: m.Goal
    template: Plan
    limit: int = 0
    deadline: float = float("inf")  # time.monotonic() after which a decode gives up (returns None)
    max_readings: float = MAX_READINGS
    replays: int = field(default=0, init=False)
    stuck: Decoded | None = field(default=None, init=False)  # the last replay that got stuck, so far
    pruner: Pruner = field(init=False)
    max_drops: int = field(init=False)  # dropped specs beyond which a replay is stuck

    def __post_init__(self) -> None:
        self.pruner = Pruner(self.model)
        self.limit = self.limit or max(step_limit(self.model, self.goal), 2 * len(self.template.steps) + 10)
        self.max_drops = max(MIN_DROPS, int(DROP_SHARE * len(self.template.steps)))

    def decode(self, specs: list[PlanStep], base: Decoded | None = None, keep: int = 0,
               pins: Pins = NO_PINS, forbid: frozenset[str] = frozenset(),
               excused: frozenset[str] = frozenset()) -> Decoded | None:
        """Replay `specs`; the first `keep` are `base`'s own first steps (their points are reused).

        Appended steps match no Perform whose URI is in `forbid` (so a removed
        Choice branch is rebuilt as another branch); `excused` names the
        Performs whose steps were removed for the repair to rebuild.
        """
        self.replays += 1
        self.stuck = None
        keep = min(keep, len(base.steps)) if base is not None else 0
        out = base.prefix(keep) if base is not None and keep else Decoded(points=[self.start()])
        out.origin = list(range(keep))
        taken = {(u, v) for spec in specs for u, v in spec.args}
        look = Ahead.of(self.model, specs, excused)
        for i in range(keep, len(specs)):
            if time.monotonic() > self.deadline:
                return None
            hit = self._place(out.points[-1], specs[i], {u for j, u in pins if j == i}, taken, (look, i))
            if hit is not None:
                out.append(hit, i)
                continue
            log.debug("replay: spec %d dropped: %s %s on %s", i, local(specs[i].process),
                      [local(str(v)) for _, v in specs[i].args], local(specs[i].robot or "-"))
            if i + 1 - len(out.steps) > self.max_drops:
                log.debug("replay: stuck, %d of the first %d specs dropped", i + 1 - len(out.steps), i + 1)
                self.stuck = out
                return None
        placed = len(out.steps)
        if not self._complete(out, forbid):
            log.debug("replay: stuck after %d of %d specs (%d dropped)", len(out.steps), len(specs),
                      len(specs) - placed)
            self.stuck = out
            return None
        out.plan = Plan(list(out.steps), self.template.tick, self.template.encoding, self.template.planner)
        out.dropped, out.completed = len(specs) - placed, len(out.steps) - placed
        return out

    def start(self) -> Point:
        """The replay before any step."""
        return Point(initial_program(self.model, self.goal), ())

    def _place(self, at: Point, spec: PlanStep, pinned: set[str], taken: set, ahead: Judge) -> Hit | None:
        """The spec placed at its earliest start (repaired if needed) and the replay after it."""
        timeline = at.program.timeline()
        scheduler = self._scheduler(at, timeline)
        options = [(w, env) for w, env in frontier(at.program, timeline) if w.perform.process == spec.process]
        wanted = dict(spec.args)
        once: dict[tuple, tuple] = {}  # the same Perform in several configurations is placed alike
        for w, env in options:
            if _fits(w, env, wanted, self.model.world):
                once.setdefault((w.perform, w.ready.t), (w, env, wanted))
        run = at.program.static.run_of_step(spec)
        exact = sorted(once.values(), key=lambda t: at.program.static.run_of_waiting(t[0]) != run)
        hit = self._first(at, scheduler, exact, spec, ahead)
        if hit is None:
            hit = self._first(at, scheduler, self._repairs(options, wanted, pinned, taken), spec, ahead)
        return replace(hit, others=tuple(w for w, _ in options)) if hit is not None else None

    def _scheduler(self, at: Point, timeline) -> Scheduler:
        steps = at.program.steps
        floor = max((s.start for s in steps), default=0)
        # every end is a moment a step may start (agent-less steps hold no resource)
        ends = tuple((f"end:{i}", s.end, s.end) for i, s in enumerate(steps))
        return Scheduler(self.model, timeline, at.held + ends, floor)

    def _first(self, at: Point, scheduler: Scheduler, tries, spec: PlanStep, ahead: Judge) -> Hit | None:
        """The earliest placement among `tries` (the first 8 that fit) the interpreter accepts."""
        return next(self._hits(at, scheduler, tries, spec, 8, ahead), None)

    def _hits(self, at: Point, scheduler: Scheduler, tries, spec: PlanStep, enough: int,
              ahead: Judge = None) -> Iterator[Hit]:
        """Placements among `tries` (the first `enough` that fit) the interpreter accepts, earliest first."""
        placed: list[tuple[Placed, Waiting]] = []
        for w, _env, args in tries:
            hit = scheduler.earliest(w, args)
            if hit is not None:
                placed.append((hit, w))
            if len(placed) >= enough:  # repairs come fewest changes first: the first few will do
                break
        static = at.program.static
        run = static.run_of_step(spec)
        placed.sort(key=lambda p: (static.run_of_waiting(p[1]) != run, p[0][0].start, p[0][0].end))
        for (step, items), w in placed:
            # read the step as the Perform it was placed on alone (other readings would multiply) when
            # that is the spec's own run or the spec names none; the step names that run
            commit = len(run) <= 1 or static.run_of_waiting(w) == run
            step = replace(step, path=static.run_of_waiting(w))
            try:
                program = self.pruner.live(progress(at.program, [step], by_run=commit))
            except ProgressError:
                continue
            if not program.configs:  # e.g. a tray run given to a robot without a tray
                continue
            if len(program.configs) > self.max_readings:
                program = replace(program, configs=self._cap(program.configs, ahead))
            held = at.held + tuple((r, step.start, step.end) for r in items)
            yield Hit(step, w, Point(program, held), (w,))

    def _cap(self, configs: tuple, ahead: Judge) -> tuple:
        """The first max_readings readings, those the specs still to come can finish first.

        On big parties the readings of which guest a PickUp serves outgrow the
        cap long before a Deliver settles it; cutting blindly loses the true one.
        """
        if ahead is not None:
            configs = ahead[0].rank(configs, ahead[1])
        return configs[:int(self.max_readings)]

    def _repairs(self, options, wanted: dict[str, m.Const], pinned: set[str], taken: set):
        """Other bindings of the spec's Performs: pinned values kept, no taken value, fewest changes first."""
        out = []
        for w, env in options:
            for n, args in enumerate(bindings(w, env, self.model)):
                if n >= REPAIR_LIMIT:
                    break
                changed = [u for u, v in args.items() if u in wanted and not same_value(v, wanted[u])]
                if not set(changed) & pinned and not any((u, args[u]) in taken for u in changed):
                    out.append((len(changed), len(out), (w, env, {**wanted, **args})))
        return [t for _, _, t in sorted(out, key=lambda o: o[:2])]

    def relink(self, d: Decoded) -> Decoded:
        """The decode with each step's Perform as a finished configuration reads it.

        While two Performs fit a step (two guests who ordered the same), the
        replay keeps both readings; the moves need the one that finished. The
        plan's steps take their paths from that reading too, so the plan names
        the runs its steps served (the run a step was placed on may be
        another). The list the search moves keeps the paths it was placed by:
        with these paths written into it too, 15 s searches from the first 4x12
        party plan ended within 12 ticks of before (10 seeds), and 30 s ones
        at 8x30 the same in 3 of 5 seeds and longer in 2 (3869 against 3681,
        3910 against 3835 ticks).
        """
        program = d.points[-1].program
        if len(program.configs) == 1 and all(len(o) <= 1 for o in d.others):
            return d
        timeline = program.timeline()
        done = [env for cfg in program.configs
                for env in [dict(cfg[1])] if is_done(replace(program, configs=(cfg,)), timeline)]
        if not done:
            return d
        static = program.static
        shown, links, marks, performs = list(d.steps), list(d.links), list(d.marks), list(d.performs)
        for k, step in enumerate(d.steps):
            fits = [w for w in d.others[k] if _read_by(w, step, done[0])]
            if fits:
                w = fits[0]
                links[k], marks[k], performs[k] = w.perform.args, w.ready, w.perform.uri
                runs = [static.run_of_waiting(w) for w in fits]
                # two runs' drives to one place fit alike: the run it was placed on, if it fits
                shown[k] = step if step.path in runs else replace(step, path=runs[0])
        plan = replace(d.plan, steps=list(shown)) if d.plan.steps else d.plan  # Plan sorts its list
        return replace(d, links=links, marks=marks, performs=performs, plan=plan)

    def _complete(self, out: Decoded, forbid: frozenset[str] = frozenset()) -> bool:
        """Append the steps the program still needs, earliest first; False when stuck.

        A choice that leads nowhere (a tray robot sent where no can stands) is
        taken back: up to COMPLETE_WIDTH steps are tried at each point, within
        COMPLETE_NODES placements in all.
        """
        return self._extend(out, forbid, [COMPLETE_NODES])

    def _extend(self, out: Decoded, forbid: frozenset[str], budget: list[int]) -> bool:
        at = out.points[-1]
        if is_done(at.program, at.program.timeline()):
            return True
        if len(out.steps) >= self.limit or time.monotonic() > self.deadline:
            return False
        for n, hit in enumerate(self._greedy(at, forbid)):
            if n >= COMPLETE_WIDTH or budget[0] <= 0:
                break
            budget[0] -= 1
            out.append(hit, -1)
            if self._extend(out, forbid, budget):
                return True
            out.pop()
        return False

    def _greedy(self, at: Point, forbid: frozenset[str] = frozenset()) -> Iterator[Hit]:
        """The steps any Perform allowed next (and not forbidden) can take, any binding, earliest first."""
        timeline = at.program.timeline()
        scheduler = self._scheduler(at, timeline)
        found = [(w, env) for w, env in frontier(at.program, timeline) if w.perform.uri not in forbid]
        tries = [(w, env, args) for w, env in found
                 for n, args in enumerate(bindings(w, env, self.model)) if n < REPAIR_LIMIT]
        for hit in self._hits(at, scheduler, tries, PlanStep(0, 0, "", ()), enough=len(tries)):
            yield replace(hit, others=tuple(w for w, _ in found if w.perform.process == hit.step.process))


def _fits(w: Waiting, env: dict[m.Var, m.Const], args: dict[str, m.Const], world: m.World) -> bool:
    """Whether the spec's values agree with the Perform's constants, bound variables and types."""
    for uri, term in w.perform.args:
        value = args.get(uri)
        bound = term if isinstance(term, m.Const) else env.get(term)
        if value is None:
            continue
        if bound is not None and not same_value(bound, value):
            return False
        if bound is None and isinstance(term, m.Var) and not type_ok(term.type, value, world):
            return False
    return True


def _read_by(w: Waiting, step: PlanStep, env: dict[m.Var, m.Const]) -> bool:
    """Whether a finished configuration's bindings say the step ran this Perform."""
    values = dict(step.args)
    for u, t in w.perform.args:
        bound = t if isinstance(t, m.Const) else env.get(t)
        if u in values and (bound is None or not same_value(bound, values[u])):
            return False
    return True


def specs_of(plan: Plan) -> list[PlanStep]:
    """A plan's steps in start order: the list the replay decodes."""
    return sorted(plan.steps, key=lambda s: (s.start, s.end, s.process))
