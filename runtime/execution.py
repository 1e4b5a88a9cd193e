"""What the executive sees of the robots: a clock in ticks, steps started and finished.

`ExecutionWorld` is the interface (the public methods check, the private hooks
implement, STYLE #4); `MemoryWorld` is the fast in-memory twin and
`sim.world.BulletWorld` the PyBullet one. Both apply the same faults
(`--fault`, grammar in docs/formats.md "Faults").

Conventions:
- `start(step)` raises `ExecutionError` for calls that are bugs of the caller
  (unknown robot or process, a start in the past). A step that cannot start in
  the world (broken robot, hardware still busy, skill impossible for the
  robot) is not an exception: it ends at once with status REFUSED, returned by
  the next `advance()`.
- A step whose `start` lies ahead of `now()` waits and begins at its `start`.
- Faults name individuals by local name or URI; seconds are converted to ticks.
"""

from __future__ import annotations

import logging
import math
from abc import ABC, abstractmethod
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from enum import Enum

from compiler import model as m
from compiler.errors import OwlsError, UsageError
from runtime.plan import PlanStep
from runtime.validate import demands

log = logging.getLogger(__name__)

Outcomes = Mapping[str, Mapping[str, m.Const]]
"""Observed outputs per run: key = process URI, or an input individual of the step (a guest)."""


class ExecutionError(OwlsError):
    """The executive asked the world for something impossible: a bug of the caller."""


class StepStatus(Enum):
    SUCCEEDED = "succeeded"
    FAILED = "failed"
    REFUSED = "refused"  # could not even start (robot broken, hardware busy, ...)


@dataclass(frozen=True)
class StepResult:
    """How one started step really went, times in ticks."""

    step: PlanStep
    status: StepStatus
    start: int
    end: int
    outputs: tuple[tuple[str, m.Const], ...] = ()  # observed output values
    message: str = ""

    def __post_init__(self) -> None:
        if self.end < self.start:
            raise ValueError(f"result of {self.step.process} ends at {self.end} before {self.start}")
        if self.status is not StepStatus.SUCCEEDED and not self.message:
            raise ValueError(f"a {self.status.value} result of {self.step.process} needs a message")

    @property
    def ok(self) -> bool:
        return self.status is StepStatus.SUCCEEDED


# ---------------------------------------------------------------- faults --
class FaultKind(Enum):
    BREAKS = "breaks"
    SPEED = "speed"  # slower=F / faster=F
    FAILS = "fails"
    MISSING = "missing"
    MOVED = "moved"
    BLOCKED = "blocked"


@dataclass(frozen=True)
class Fault:
    """One injected fault; `subject` (and `to`) are local names or URIs."""

    kind: FaultKind
    subject: str
    at: float = 0.0  # BREAKS: seconds of sim time
    factor: float = 1.0  # SPEED: every step takes factor x modelled time
    count: int = 0  # FAILS: the first `count` tries fail
    to: str = ""  # MOVED: the location the object really is at


def _number(text: str, key: str, fault: str, kind: Callable[[str], float] = float) -> float:
    """Parse `key`'s value of a fault, positive."""
    try:
        value = kind(text)
    except ValueError:
        value = -1
    if value < 0 or (key != "at" and value == 0):
        raise UsageError(f"--fault {fault!r}: {key}={text} is not a positive number")
    return value


def _speed(sign: int) -> Callable[[str, dict[str, str], str], Fault]:
    def build(subject: str, opts: dict[str, str], text: str) -> Fault:
        key = "slower" if sign > 0 else "faster"
        f = _number(opts[key], key, text)
        return Fault(FaultKind.SPEED, subject, factor=f if sign > 0 else 1 / f)
    return build


def _fails(subject: str, opts: dict[str, str], text: str) -> Fault:
    return Fault(FaultKind.FAILS, subject, count=int(_number(opts["fails"], "fails", text, int)))


def _moved(subject: str, opts: dict[str, str], text: str) -> Fault:
    if not opts.get("to"):
        raise UsageError(f"--fault {text!r}: 'moved' needs to=LOCATION (e.g. object=cola_1 moved to=fridge)")
    return Fault(FaultKind.MOVED, subject, to=opts["to"])


FAULT_VERBS: dict[str, tuple[str, Callable[[str, dict[str, str], str], Fault]]] = {
    "breaks": ("robot", lambda s, o, t: Fault(FaultKind.BREAKS, s, at=_number(o.get("at", "0"), "at", t))),
    "slower": ("robot", _speed(+1)),
    "faster": ("robot", _speed(-1)),
    "fails": ("action", _fails),
    "missing": ("object", lambda s, o, t: Fault(FaultKind.MISSING, s)),
    "moved": ("object", _moved),
    "blocked": ("location", lambda s, o, t: Fault(FaultKind.BLOCKED, s)),
}
"""Fault verb -> (subject key it needs, builder)."""

FAULT_HELP = ("robot=R breaks at=S | robot=R slower=F | robot=R faster=F | action=P fails=N"
              " | object=O missing | object=O moved to=L | location=L blocked")


def parse_fault(text: str) -> Fault:
    """Parse one --fault string such as "robot=PICO breaks at=20"."""
    tokens = text.split()
    opts = dict(t.split("=", 1) if "=" in t else (t, "") for t in tokens)
    verbs = [t.split("=", 1)[0] for t in tokens if t.split("=", 1)[0] in FAULT_VERBS]
    if len(verbs) != 1 or not tokens or "=" not in tokens[0]:
        raise UsageError(f"--fault {text!r}: expected one of: {FAULT_HELP}")
    key, subject = tokens[0].split("=", 1)
    need, build = FAULT_VERBS[verbs[0]]
    if key != need or not subject:
        raise UsageError(f"--fault {text!r}: '{verbs[0]}' applies to {need}=NAME, not {key}= ({FAULT_HELP})")
    return build(subject, opts, text)


def _resolve(name: str, pool: Sequence[str], what: str, fault: Fault) -> str:
    """The one URI in `pool` that `name` is (URI or local name)."""
    hits = [u for u in pool if u == name or u.rsplit("#", 1)[-1].rsplit("/", 1)[-1] == name]
    if len(hits) != 1:
        why = "no" if not hits else "more than one"
        raise UsageError(f"--fault {fault.kind.value} {name!r}: {why} {what} of that name in the model")
    return hits[0]


def resolve_fault(fault: Fault, model: m.ProcessModel) -> Fault:
    """The fault with its subject (and target) as URIs of the model."""
    w = model.world
    pools = {
        FaultKind.BREAKS: (list(w.robots), "robot"), FaultKind.SPEED: (list(w.robots), "robot"),
        FaultKind.FAILS: ([p.uri for p in model.atomic], "atomic process"),
        FaultKind.MISSING: (list(w.things), "object"), FaultKind.MOVED: (list(w.things), "object"),
        FaultKind.BLOCKED: (list(w.locations), "location"),
    }
    pool, what = pools[fault.kind]
    subject = _resolve(fault.subject, pool, what, fault)
    to = _resolve(fault.to, list(w.locations), "location", fault) if fault.to else ""
    return replace(fault, subject=subject, to=to)


@dataclass
class FaultBook:
    """The faults of one run, resolved, with the questions worlds ask of them."""

    faults: tuple[Fault, ...]
    tick: float

    def of(self, kind: FaultKind) -> list[Fault]:
        return [f for f in self.faults if f.kind is kind]

    def breaks(self) -> dict[str, int]:
        """Robot URI -> tick it breaks at (the earliest if given twice)."""
        out: dict[str, int] = {}
        for f in self.of(FaultKind.BREAKS):
            out[f.subject] = min(out.get(f.subject, math.inf), round(f.at / self.tick))  # type: ignore[arg-type]
        return out

    def factor(self, robot: str | None) -> float:
        return math.prod(f.factor for f in self.of(FaultKind.SPEED) if f.subject == robot)

    def failing_tries(self, process: str) -> int:
        return sum(f.count for f in self.of(FaultKind.FAILS) if f.subject == process)

    def missing(self) -> set[str]:
        return {f.subject for f in self.of(FaultKind.MISSING)}

    def moved(self) -> dict[str, str]:
        return {f.subject: f.to for f in self.of(FaultKind.MOVED)}

    def blocked(self) -> set[str]:
        return {f.subject for f in self.of(FaultKind.BLOCKED)}

    def object_locations(self, world: m.World) -> dict[str, str]:
        """Where each placed object really is at the start: moved ones elsewhere, missing ones gone."""
        where = {t.uri: t.location for t in world.things.values() if t.location is not None}
        where.update(self.moved())
        return {o: loc for o, loc in where.items() if o not in self.missing()}


# ------------------------------------------------------------- interface --
@dataclass(eq=False)
class Active:
    """A started step: when it really began, the hardware it holds, whether a fault dooms it."""

    step: PlanStep
    begin: int
    held: tuple[str, ...]
    doomed: str = ""  # non-empty: the step FAILS at its end with this message


def local(uri: str | None) -> str:
    return str(uri).rsplit("#", 1)[-1].rsplit("/", 1)[-1]


class ExecutionWorld(ABC):
    """What the executive sees of the robots: a clock in ticks, steps started and finished."""

    def __init__(self, model: m.ProcessModel, seed: int = 0, faults: Sequence[Fault] = ()):
        self.model, self.seed = model, seed
        self.faults = FaultBook(tuple(resolve_fault(f, model) for f in faults), model.world.tick)
        self._now = 0
        self._active: list[Active] = []
        self._refused: list[StepResult] = []
        self._broken: set[str] = set()
        self._tries: Counter[str] = Counter()
        self._trail: dict[str, list[tuple[int, float, float, float]]] = {r: [] for r in model.world.robots}
        self._breakdowns()

    # ------------------------------------------------------------ public --
    def now(self) -> int:
        return self._now

    def running(self) -> list[PlanStep]:
        return [a.step for a in self._active]

    def broken(self) -> set[str]:
        return set(self._broken)

    def trajectory(self, robot: str) -> list[tuple[int, float, float, float]]:
        """(tick, x, y, yaw) samples of `robot` so far, for plots."""
        return list(self._trail[robot])

    def start(self, step: PlanStep) -> None:
        """Begin `step` (at its start if that lies ahead); a step that cannot begin is REFUSED."""
        self._check_call(step)
        held = self._free_items(step)
        why = held if isinstance(held, str) else self._refusal(step)
        active = Active(step, max(step.start, self._now), () if isinstance(held, str) else held)
        if why is None:
            why = self._start(active)
        if why is not None:
            log.info("refused %s: %s", local(step.process), why)
            self._refused.append(StepResult(step, StepStatus.REFUSED, self._now, self._now, message=why))
            return
        self._tries[step.process] += 1
        if self._tries[step.process] <= self.faults.failing_tries(step.process):
            active.doomed = f"injected fault: try {self._tries[step.process]} of {local(step.process)} fails"
        self._active.append(active)

    def advance(self, until: int) -> list[StepResult]:
        """Run until tick `until` or until steps end (the earliest); return the results of ended steps."""
        if until < self._now:
            raise ExecutionError(f"advance to t={until}: the clock is already at t={self._now}")
        if self._refused:
            out, self._refused = self._refused, []
            return out
        while True:
            due = [t for r, t in self.faults.breaks().items() if r not in self._broken and t > self._now]
            results = [self._finish(r) for r in self._advance(min([until, *due]))]
            results += self._breakdowns()
            if results or self._now >= until:
                return results

    @abstractmethod
    def robot_location(self, robot: str) -> str | None:
        """The location URI the robot is at (None: between locations)."""

    @abstractmethod
    def robot_pose(self, robot: str) -> tuple[float, float, float]:
        """x, y, yaw of the robot."""

    # ------------------------------------------------------------- hooks --
    @abstractmethod
    def _start(self, active: Active) -> str | None:
        """Begin the step in the world; return why it cannot, or None."""

    @abstractmethod
    def _advance(self, until: int) -> list[StepResult]:
        """Move `self._now` to the earliest step end <= until (else until); return the ended steps."""

    @abstractmethod
    def _abort(self, active: Active) -> None:
        """Stop a step of a robot that just broke (the robot stands still)."""

    # ----------------------------------------------------------- helpers --
    def _check_call(self, step: PlanStep) -> None:
        """Reject calls that are bugs of the caller."""
        if not isinstance(self.model.processes.get(step.process), m.AtomicProcess):
            raise ExecutionError(f"{step.process}: not an atomic process of the model; only atomic steps run")
        if step.robot is not None and step.robot not in self.model.world.robots:
            raise ExecutionError(f"{step.robot}: not a robot of the world (step {local(step.process)})")
        if step.start < self._now:
            raise ExecutionError(f"{local(step.process)} planned at t={step.start}, "
                                 f"but the clock is at t={self._now}: replan from now")

    def _refusal(self, step: PlanStep) -> str | None:
        if step.robot in self._broken:
            return f"{local(step.robot)} is broken"
        proc = self.model.processes.get(step.process)
        robot = self.model.world.robots.get(step.robot) if step.robot else None
        if isinstance(proc, m.AtomicProcess) and robot is not None:
            lacking = [local(c) for c in proc.requires if not robot.has_capability(c)]
            if lacking:  # whole-robot demands (driving steps) would not notice
                return f"{robot.name}'s {' and '.join(lacking)}: the robot has none"
        return None

    def _free_items(self, step: PlanStep) -> tuple[str, ...] | str:
        """Hardware items (or the robot token) for the step, or why they are not free."""
        busy = {r: a for a in self._active for r in a.held}
        chosen: list[str] = []
        for need in demands(step, self.model):
            if need.options and need.options[0].startswith("loc:"):
                continue  # locations are the planner's business, not the robots'
            free = [r for r in need.options if r in chosen or r not in busy]
            free.sort(key=lambda r: r not in chosen)  # reuse an item this step already holds
            if not need.options:
                return f"{need.what}: the robot has none"
            if not free:
                other = busy[need.options[0]].step
                return f"{need.what} is busy with {local(other.process)} (started t={other.start})"
            if free[0] not in chosen:
                chosen.append(free[0])
        return tuple(chosen)

    def _finish(self, result: StepResult) -> StepResult:
        """Release the step's hardware; turn a doomed success into the injected failure."""
        active = next(a for a in self._active if a.step is result.step)
        self._active.remove(active)
        if active.doomed and result.ok:
            result = replace(result, status=StepStatus.FAILED, outputs=(), message=active.doomed)
        log.info("t=%d %s %s %s", self._now, local(result.step.process), result.status.value, result.message)
        return result

    def _breakdowns(self) -> list[StepResult]:
        """Break the robots whose time has come; their running steps FAIL now."""
        out = []
        for robot, tick in sorted(self.faults.breaks().items()):
            if robot in self._broken or tick > self._now:
                continue
            self._broken.add(robot)
            for a in [a for a in self._active if a.step.robot == robot]:
                self._abort(a)
                self._active.remove(a)
                out.append(StepResult(a.step, StepStatus.FAILED, min(a.begin, self._now), self._now,
                                      message=f"injected fault: {local(robot)} broke down at t={self._now}"))
        return out

    def _process(self, step: PlanStep) -> m.AtomicProcess:
        return self.model.processes[step.process]  # type: ignore[return-value]

    def _target(self, step: PlanStep) -> str | None:
        """The location the step travels to, if any."""
        value = m.drive_target(self._process(step), step.args)
        return str(value.value) if value is not None else None

    def _modelled(self, step: PlanStep, origin: str | None) -> int:
        """Modelled ticks from `origin`, times the robot's speed fault factor."""
        proc, world, target = self._process(step), self.model.world, self._target(step)
        ticks = proc.duration.ticks
        if target is not None and step.robot is not None:
            if origin in world.locations and target in world.locations:
                ticks += world.travel_ticks(step.robot, origin, target)
            else:
                ticks = step.duration  # a robot between locations: trust the plan
        return round(ticks * self.faults.factor(step.robot))

    def _observed(self, step: PlanStep, outcomes: Outcomes) -> tuple[tuple[str, m.Const], ...]:
        """Output values: the run's outcome table, else the assumed value, else the planned one."""
        proc, planned = self._process(step), dict(step.args)
        assumed = {u: t for u, t in proc.assumed if isinstance(t, m.Const)}
        inputs = {p.uri for p in proc.inputs}
        keys = [str(v.value) for u, v in step.args if u in inputs and v.is_individual] + [proc.uri]
        out = []
        for p in proc.outputs:
            table = [outcomes[k][p.uri] for k in keys if p.uri in outcomes.get(k, {})]
            value = table[0] if table else assumed.get(p.uri, planned.get(p.uri))
            if value is not None:
                out.append((p.uri, value))
        return tuple(out)

    def _record(self, robot: str) -> None:
        self._trail[robot].append((self._now, *self.robot_pose(robot)))


# ------------------------------------------------------------ the twin ----
SEEING_SKILLS = ("perceive", "pick")
"""Skills that fail when the object they name is not where the step looks."""
PUTTING_SKILLS = ("place", "serve", "carry")
"""Skills that leave the object they name at the step's location."""


class MemoryWorld(ExecutionWorld):
    """The in-memory twin: modelled durations (faults applied), robots teleport on arrival."""

    def __init__(self, model: m.ProcessModel, seed: int = 0, faults: Sequence[Fault] = (),
                 outcomes: Outcomes | None = None):
        super().__init__(model, seed, faults)
        self.outcomes: Outcomes = outcomes or {}
        self._where = {r.uri: r.location for r in model.world.robots.values()}
        self._objects = self.faults.object_locations(model.world)
        self._ends: list[tuple[Active, int]] = []
        for robot in model.world.robots:
            self._record(robot)

    def robot_location(self, robot: str) -> str | None:
        return self._where[robot]

    def robot_pose(self, robot: str) -> tuple[float, float, float]:
        loc = self.model.world.locations.get(self._where[robot] or "")
        x, y = (tuple(loc.coords) + (0.0, 0.0))[:2] if loc is not None else (0.0, 0.0)
        return float(x), float(y), 0.0

    def _start(self, active: Active) -> str | None:
        step = active.step
        origin = self._where.get(step.robot) if step.robot else None
        self._ends.append((active, active.begin + self._modelled(step, origin)))
        return None

    def _abort(self, active: Active) -> None:
        self._ends = [(a, t) for a, t in self._ends if a is not active]

    def _advance(self, until: int) -> list[StepResult]:
        end = min([t for _, t in self._ends if t <= until], default=until)
        self._now = end
        done = [a for a, t in self._ends if t == end]
        self._ends = [(a, t) for a, t in self._ends if t != end]
        return [self._outcome(a) for a in done]

    def _outcome(self, active: Active) -> StepResult:
        """What the world did with the step: blocked target, unseen object, or done."""
        step, target = active.step, self._target(active.step)
        here = target or (self._where.get(step.robot) if step.robot else None)
        why = f"location {local(target)} is blocked" if target in self.faults.blocked() else None
        skill = self._process(step).skill
        objects = [str(v.value) for _, v in step.args if str(v.value) in self.model.world.things]
        placed = [o for o in objects if self.model.world.things[o].location is not None]
        if why is None and skill in SEEING_SKILLS:
            unseen = [o for o in placed if self._objects.get(o) != here]
            why = f"{local(unseen[0])} not found at {local(here)}" if unseen else None
        if why is not None:
            return StepResult(step, StepStatus.FAILED, active.begin, self._now, message=why)
        self._apply(step, skill, placed, here)
        outputs = self._observed(step, self.outcomes)
        return StepResult(step, StepStatus.SUCCEEDED, active.begin, self._now, outputs)

    def _apply(self, step: PlanStep, skill: str | None, objects: list[str], here: str | None) -> None:
        """Move the robot and the objects the step handled."""
        if step.robot is not None and self._target(step) is not None:
            self._where[step.robot] = self._target(step)
            self._record(step.robot)
        for o in objects:
            if skill == "pick":
                self._objects.pop(o, None)
            elif skill in PUTTING_SKILLS and here is not None:
                self._objects[o] = here


def _bullet(model: m.ProcessModel, **kw) -> ExecutionWorld:
    from sim.world import BulletWorld  # lazy: only sim/ imports pybullet (STYLE #8)

    return BulletWorld(model, **kw)


WORLDS: dict[str, Callable[..., ExecutionWorld]] = {"memory": MemoryWorld, "bullet": _bullet}
"""Execution backends by name."""


def create_world(name: str, model: m.ProcessModel, **kw) -> ExecutionWorld:
    """Build the execution world called `name` ("memory", "bullet")."""
    if name not in WORLDS:
        raise UsageError(f"unknown world {name!r}: choose one of {', '.join(WORLDS)}")
    return WORLDS[name](model, **kw)
