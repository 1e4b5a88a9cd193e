"""Estimate a step list's schedule fast, without the interpreter, to pick which lists to replay.

The interpreter replay (runtime.improve_replay) is exact but costs about half
a second per party list; this estimate costs under a millisecond. It places
the steps in list order like the replay (starts never decrease) at the
earliest moment their predecessors have ended and their resources
(runtime.validate.demands: hardware items or the whole robot, the target
location, used-up facts) are free, with travel from where the robot stands.
Predecessors are learnt from exact replays: the step whose end the program
order waited for (the interpreter's ready mark), the last earlier step that
adds an atom a step's precondition needs (its supporter), and the step whose
end a start waited for when neither order nor resources explain the wait.
A list is refused when a step comes before a learnt predecessor, needs a
robot somewhere it was not last driven, or needs a fact that steps add or
delete and that the steps before it in the list do not leave (a can picked
up twice, a tray loaded with a can the loader does not hold). So the
estimate is optimistic only where a constraint was never seen binding; the
replay of a promising list is the check.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace

from compiler import model as m
from compiler.world import AT
from runtime.improve_replay import Decoded
from runtime.improve_scopes import scopes_of
from runtime.plan import Plan, PlanStep
from runtime.program import local
from runtime.timeline import step_env
from runtime.validate import Demand, demands

Busy = dict[str, int]  # resource id -> when its last holder ends
Slot = tuple[int, int]  # start, duration
INFO_CACHE = 50000  # specs remembered before the cache starts again


@dataclass(frozen=True)
class Info:
    """A spec as the estimate sees it: fixed ticks, travel target, robot, resource options, placements."""

    ticks: int
    target: str | None  # the location it drives to
    robot: str | None
    needs: tuple[tuple[str, ...], ...]  # per demand with a choice: the resource ids that can serve it
    placed: tuple[tuple[str, str], ...]  # (robot, location) its preconditions need
    needed: frozenset[int] = frozenset()  # precondition facts that steps add or delete (fact numbers)
    dels: frozenset[int] = frozenset()  # facts it deletes unconditionally
    adds: frozenset[int] = frozenset()  # facts it adds unconditionally
    fixed: tuple[str, ...] = ()  # resources of the demands without a choice

    parties: tuple[str | None, ...] = (None,)  # the robots it acts with or on (their steps keep list order)
    touches: frozenset[int] = frozenset()  # changing facts it needs, deletes or adds (likewise)


@dataclass
class Estimator:
    """Learnt predecessors per step id, and cached resource demands per step."""

    model: m.ProcessModel
    goal: str = ""  # the goal process (what tells a barrier from a plain order); none: no barriers
    free: bool = False  # starts follow the list per robot only (else in the whole list: the replay's order)
    base: dict[int, set[int]] = field(default_factory=dict)  # from the current list's replay
    extra: dict[int, set[int]] = field(default_factory=dict)  # from replays that disappointed
    _demands: dict[tuple, list[Demand]] = field(default_factory=dict)
    _ground: dict[tuple, frozenset[m.Atom]] = field(default_factory=dict)
    _merged: dict[int, frozenset[int]] = field(default_factory=dict)  # preds, rebuilt after learning
    _infos: dict[int, tuple[PlanStep, Info]] = field(default_factory=dict)  # by spec identity
    _changes: frozenset[str] | None = None
    _travel: dict[tuple[str, str, str], int] = field(default_factory=dict)
    _numbers: dict[m.Atom, int] = field(default_factory=dict)  # facts numbered: sets of ints hash fast
    _facts0: frozenset[int] | None = None
    _last: tuple = ()  # the last list scheduled and its slots: guided moves hand over what they scored

    def preds(self, sid: int) -> frozenset[int]:
        """The learnt predecessors of step id `sid`."""
        if sid not in self._merged:
            self._merged[sid] = frozenset(self.base.get(sid, set()) | self.extra.get(sid, set()))
        return self._merged[sid]

    def _forget(self) -> None:
        """Drop what depends on the learnt orders: the merged predecessors, the last schedule."""
        self._merged, self._last = {}, ()

    def learn(self, d: Decoded, ids: list[int], current: bool, only: frozenset[int] | None = None) -> None:
        """Take the predecessors an exact replay shows (ids: one per decoded step).

        The current list's replay replaces the base (an ambiguous match, e.g. two
        guests who ordered the same, may read differently next time); other
        replays add to the extras, so a disappointing list is not proposed again.
        `only` limits the learning to those ids (a rebuild's new steps).
        """
        if current:
            self.base = {}
        self._forget()
        table = self.base if current else self.extra
        floor = 0
        for k, step in enumerate(d.steps):
            if only is not None and ids[k] not in only:
                floor = step.start
                continue
            mark, before = d.marks[k], d.steps[:k]
            marked = [j for j, s in enumerate(before) if mark.step and s.end == mark.t
                      and self._name(s) == mark.step]
            found = {ids[j] for j in marked} | self._barrier(d, k, marked, ids)
            found |= self._supporters(step, before, ids) | _kin(d, k, ids)
            if step.start > max(mark.t, floor):
                mine = {r for need in self.demands(step) for r in need.options}
                found |= {ids[j] for j, s in enumerate(before) if s.end == step.start
                          and not mine & {r for need in self.demands(s) for r in need.options}}
            table.setdefault(ids[k], set()).update(found - {ids[k]})
            floor = step.start

    def _barrier(self, d: Decoded, k: int, marked: list[int], ids: list[int]) -> set[int]:
        """Ids of the steps like the one step k's program order waited for, when it waited for them all.

        The interpreter names the last step a wait ended with. When the two
        Performs share no composite (runtime.improve_scopes: the goal's own
        body orders them, as cleaning up after every detection), it stands for
        all steps of its Perform that ended by then; else (a guest's serve
        after its order) for itself.
        """
        if not self.goal:
            return set()
        table = scopes_of(self.model, self.goal)
        runs = [{sc.uri for sc in table.get(d.performs[j], ()) if not sc.is_branch} for j in (k, *marked)]
        out: set[int] = set()
        for j, theirs in zip(marked, runs[1:], strict=True):
            if not theirs & runs[0]:
                out |= {ids[x] for x in range(k) if d.performs[x] == d.performs[j]
                        and d.steps[x].end <= d.marks[k].t}
        return out

    def add_preds(self, sid: int, preds: set[int]) -> None:
        """Step `sid` must come after `preds` from now on (a replay showed the order binding)."""
        self.extra.setdefault(sid, set()).update(preds - {sid})
        self._forget()

    def keep_orders(self, ids: list[int]) -> None:
        """Forget the learnt orders that list `ids` (an exact replay's) breaks.

        Extras come from replays of other lists; one the interpreter accepted
        in another order was not binding there.
        """
        where = {sid: k for k, sid in enumerate(ids)}
        for sid, preds in self.extra.items():
            k = where.get(sid)
            if k is not None:
                preds.difference_update({p for p in preds if where.get(p, -1) > k})
        self._forget()

    def _supporters(self, step: PlanStep, before: list[PlanStep], ids: list[int]) -> set[int]:
        """Ids of the last earlier steps that add each atom the step's preconditions need."""
        needed = self._atoms(step, preconditions=True)
        out = set()
        for atom in needed:
            makers = [j for j, s in enumerate(before) if atom in self._atoms(s, preconditions=False)]
            if makers:
                out.add(ids[makers[-1]])
        return out

    def _atoms(self, step: PlanStep, preconditions: bool) -> frozenset[m.Atom]:
        """Ground positive precondition conjuncts, or unconditional added atoms, of a step (cached)."""
        key = (step.process, step.args, preconditions)
        if key not in self._ground:
            proc = self.model.processes.get(step.process)
            self._ground[key] = _ground_atoms(proc, step, preconditions) \
                if isinstance(proc, m.AtomicProcess) else frozenset()
        return self._ground[key]

    def _name(self, step: PlanStep) -> str:
        proc = self.model.processes.get(step.process)
        return proc.name if proc is not None else local(step.process)

    def demands(self, step: PlanStep) -> list[Demand]:
        """The step's resource demands (cached by process and arguments)."""
        key = (step.process, step.args)
        if key not in self._demands:
            self._demands[key] = demands(replace(step, start=0, duration=0), self.model)
        return self._demands[key]

    def info(self, spec: PlanStep) -> Info:
        """What scheduling needs of a spec (cached by identity: moves reuse unchanged specs)."""
        hit = self._infos.get(id(spec))
        if hit is None or hit[0] is not spec:
            if len(self._infos) > INFO_CACHE:
                self._infos.clear()
            hit = self._infos[id(spec)] = (spec, self._info(spec))
        return hit[1]

    def _info(self, spec: PlanStep) -> Info:
        proc = self.model.processes[spec.process]
        target = m.drive_target(proc, spec.args)
        robots = self.model.world.robots
        atoms = self._atoms(spec, preconditions=True)
        placed = tuple((str(a.args[0].value), str(a.args[1].value)) for a in atoms
                       if a.predicate == AT and len(a.args) == 2 and str(a.args[0].value) in robots)
        needed = frozenset(a for a in atoms if a.predicate in self._changing() and len(a.args) > 1
                           and str(a.args[0].value) not in robots)
        effects = _effects(proc, spec) if isinstance(proc, m.AtomicProcess) else (frozenset(), frozenset())
        needed, effects = self._number(needed), (self._number(effects[0]), self._number(effects[1]))
        options = [need.options for need in self.demands(spec)]
        parties = tuple(dict.fromkeys([spec.robot] + [str(v.value) for _, v in spec.args
                                                      if str(v.value) in robots]))
        ticks = proc.duration.ticks if isinstance(proc, m.AtomicProcess) else spec.duration
        return Info(ticks, str(target.value) if target is not None else None,
                    spec.robot, tuple(o for o in options if len(o) > 1), placed, needed, *effects,
                    fixed=tuple(dict.fromkeys(o[0] for o in options if len(o) == 1)), parties=parties,
                    touches=needed | effects[0] | effects[1])

    def _initial(self) -> frozenset[int]:
        """The world's facts by number (once)."""
        if self._facts0 is None:
            self._facts0 = self._number(frozenset(self.model.world.facts))
        return self._facts0

    def _number(self, atoms: frozenset[m.Atom]) -> frozenset[int]:
        """The facts' numbers (new facts get the next)."""
        return frozenset(self._numbers.setdefault(a, len(self._numbers)) for a in atoms)

    def _changing(self) -> frozenset[str]:
        """Predicates some process adds or deletes unconditionally (their facts follow the list)."""
        if self._changes is None:
            self._changes = frozenset(e.atom.predicate for p in self.model.atomic for r in p.results
                                      if r.condition == m.TRUE for e in r.effects)
        return self._changes

    def schedule(self, specs: tuple[PlanStep, ...], ids: tuple[int, ...]) -> list[Slot] | None:
        """(start, duration) per spec in list order; None when a step comes before a learnt predecessor."""
        if self._last and self._last[0] is specs and self._last[1] is ids:
            return self._last[2]
        self._last = (specs, ids, self._schedule(specs, ids))
        return self._last[2]

    def _schedule(self, specs: tuple[PlanStep, ...], ids: tuple[int, ...]) -> list[Slot] | None:
        ends: dict[int, int] = {}
        busy: Busy = {}
        where = {uri: r.location for uri, r in self.model.world.robots.items()}
        out: list[Slot] = []
        floors: dict[str | None, int] = {}  # the last start per robot when free, else one for all
        touched: dict[int, int] = {}  # when the last step that needs, adds or deletes a fact ends
        arrived: dict[str, int] = {}  # when each robot's last drive ends
        present = set(ids)
        facts = set(self._initial())  # in list order: a can picked up twice shows here
        free = self.free
        for spec, sid in zip(specs, ids, strict=True):
            info = self.info(spec)
            parties = info.parties if free else (None,)
            t0 = 0
            for r in parties:
                t0 = max(t0, floors.get(r, 0))
            for p in self.preds(sid):
                if p in present:  # a dropped step constrains nothing
                    end = ends.get(p)
                    if end is None:
                        return None
                    if end > t0:
                        t0 = end
            if not info.needed <= facts or any(where.get(robot) != loc for robot, loc in info.placed):
                return None
            for robot, _ in info.placed:  # it needs another robot there: once its drive there ends
                if robot != info.robot:
                    t0 = max(t0, arrived.get(robot, 0))
            facts -= info.dels
            facts |= info.adds
            if free:
                for a in info.touches:
                    t0 = max(t0, touched.get(a, 0))
            slot = self._place(info, t0, busy, where)
            end = ends[sid] = slot[0] + slot[1]
            if info.target is not None and info.robot is not None:
                arrived[info.robot] = end
            for r in parties:
                floors[r] = slot[0]
            if free:
                for a in info.touches:
                    touched[a] = end
            out.append(slot)
        return out

    def _ticks(self, info: Info, where: dict[str, str | None]) -> int:
        """Ticks the step lasts from where its robot stands."""
        origin = where.get(info.robot) if info.robot else None
        if info.target is None or origin is None:
            return info.ticks
        key = (info.robot, origin, info.target)
        if key not in self._travel:
            world = self.model.world
            known = origin in world.locations and info.target in world.locations
            self._travel[key] = world.travel_ticks(*key) if known else 0  # type: ignore[arg-type]
        return info.ticks + self._travel[key]

    def _place(self, info: Info, t0: int, busy: Busy, where: dict[str, str | None]) -> Slot:
        """The step at the first moment from t0 its resources are free; books them.

        A resource's holders are placed in list order, each after the one
        before ends, so it is free from t0 on exactly once its last holder has ended.
        """
        ticks = self._ticks(info, where)
        t, chosen = t0, list(info.fixed)
        for r in chosen:
            b = busy.get(r, 0)
            if b > t:
                t = b
        for options in info.needs:
            pick = min(options, key=lambda r: (r not in chosen, busy.get(r, 0)))
            chosen.append(pick)
            t = max(t, busy.get(pick, 0))
        end = t + ticks
        for r in chosen:
            if busy.get(r, 0) < end:
                busy[r] = end
        if info.target is not None and info.robot is not None:
            where[info.robot] = info.target
        return t, ticks


def _kin(d: Decoded, k: int, ids: list[int]) -> set[int]:
    """Ids of earlier steps sharing a variable with step k and ending by when program order let it start.

    The interpreter names only the last step a wait ended with: a tray's drive
    to the meeting point is forgotten when the pick-up there ended later.
    (Steps released together, the pick-up and the drive, stay free.)
    """
    mine = {t for _, t in d.links[k] if isinstance(t, m.Var)}
    ready = d.marks[k].t
    return {ids[j] for j in range(k) if d.steps[j].end <= ready
            and any(isinstance(t, m.Var) and t in mine for _, t in d.links[j])}


def _ground_atoms(proc: m.AtomicProcess, step: PlanStep, preconditions: bool) -> frozenset[m.Atom]:
    env = step_env(proc, step)
    if preconditions:
        atoms = [c for c in m.conjuncts(proc.preconditions) if isinstance(c, m.Atom)]
    else:
        atoms = [e.atom for r in proc.results if r.condition == m.TRUE for e in r.effects if e.positive]
    grounded = (m.Atom(a.predicate, tuple(env.get(t) if isinstance(t, m.Var) else t for t in a.args))
                for a in atoms)
    return frozenset(a for a in grounded if all(x is not None for x in a.args))


def _effects(proc: m.AtomicProcess, step: PlanStep) -> tuple[frozenset[m.Atom], frozenset[m.Atom]]:
    """The ground facts a step deletes and adds unconditionally."""
    env = step_env(proc, step)
    out: tuple[set[m.Atom], set[m.Atom]] = (set(), set())
    for e in (e for r in proc.results if r.condition == m.TRUE for e in r.effects):
        atom = m.Atom(e.atom.predicate, tuple(env.get(t) if isinstance(t, m.Var) else t for t in e.atom.args))
        if all(x is not None for x in atom.args):
            out[e.positive].add(atom)
    return frozenset(out[0]), frozenset(out[1])



def objective_of(specs: tuple[PlanStep, ...], slots: list[Slot]) -> tuple[int, int, int]:
    """The ranked objective of re-timed specs (runtime.baseline.objective without a Plan)."""
    return (max((t + d for t, d in slots), default=0), len({s.robot for s in specs if s.robot}),
            sum(d for _, d in slots))


def robot_ends(robots: Iterable[str | None], ends: Iterable[int]) -> tuple[int, ...]:
    """Each robot's last end, latest first (steps of no robot are left out)."""
    last: dict[str, int] = {}
    for robot, end in zip(robots, ends, strict=True):
        if robot is not None:
            last[robot] = max(last.get(robot, 0), end)
    return tuple(sorted(last.values(), reverse=True))


def score(specs: tuple[PlanStep, ...], slots: list[Slot]) -> tuple:
    """The search's key: makespan, robots used, each robot's end latest first, busy time, sum of ends.

    At an equal makespan the walk first lowers the next-latest robot's end:
    a robot done sooner is free sooner to take work off the latest one or to
    meet it (a tray robot the arm robot waits for), which busy time alone
    does not reward. On a plateau the sum of ends prefers compact lists.
    """
    span, robots, busy = objective_of(specs, slots)
    ends = [t + d for t, d in slots]
    return span, robots, robot_ends((s.robot for s in specs), ends), busy, sum(ends)


def plan_score(plan: Plan) -> tuple:
    """`score` of a replayed plan, without the sum of ends."""
    ends = robot_ends((s.robot for s in plan.steps), (s.start + s.duration for s in plan.steps))
    return plan.makespan, len(plan.robots), ends, plan.busy_time
