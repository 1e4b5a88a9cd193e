"""Estimate a step list's schedule fast, without the interpreter, to pick which lists to replay.

The interpreter replay (runtime.improve_replay) is exact but costs a tenth of
a second or more per list; this estimate costs about a millisecond. It places
the steps in list order like the replay (starts never decrease) at the
earliest moment their predecessors have ended and their resources
(runtime.validate.demands: hardware items or the whole robot, the target
location, used-up facts) are free, with travel from where the robot stands.
Predecessors are learnt from exact replays: the step whose end the program
order waited for (the interpreter's ready mark), the last earlier step that
adds an atom a step's precondition needs (its supporter), and the step whose
end a start waited for when neither order nor resources explain the wait.
So the estimate is optimistic only where a constraint was never seen
binding; the replay of a promising list is the check.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from compiler import model as m
from compiler.world import AT
from runtime.improve_replay import Decoded
from runtime.plan import PlanStep
from runtime.program import local
from runtime.timeline import step_env
from runtime.validate import Demand, demands

Busy = dict[str, list[tuple[int, int]]]  # resource id -> intervals held


@dataclass
class Estimator:
    """Learnt predecessors per step id, and cached resource demands per step."""

    model: m.ProcessModel
    base: dict[int, set[int]] = field(default_factory=dict)  # from the current list's replay
    extra: dict[int, set[int]] = field(default_factory=dict)  # from replays that disappointed
    _demands: dict[tuple, list[Demand]] = field(default_factory=dict)
    _ground: dict[tuple, frozenset[m.Atom]] = field(default_factory=dict)

    def preds(self, sid: int) -> set[int]:
        """The learnt predecessors of step id `sid`."""
        return self.base.get(sid, set()) | self.extra.get(sid, set())

    def learn(self, d: Decoded, ids: list[int], current: bool) -> None:
        """Take the predecessors an exact replay shows (ids: one per decoded step).

        The current list's replay replaces the base (an ambiguous match, e.g. two
        guests who ordered the same, may read differently next time); other
        replays add to the extras, so a disappointing list is not proposed again.
        """
        if current:
            self.base = {}
        table = self.base if current else self.extra
        floor = 0
        for k, step in enumerate(d.steps):
            mark, before = d.marks[k], d.steps[:k]
            found = {ids[j] for j, s in enumerate(before) if mark.step and s.end == mark.t
                     and self._name(s) == mark.step}
            found |= self._supporters(step, before, ids)
            if step.start > max(mark.t, floor):
                mine = {r for need in self.demands(step) for r in need.options}
                found |= {ids[j] for j, s in enumerate(before) if s.end == step.start
                          and not mine & {r for need in self.demands(s) for r in need.options}}
            table.setdefault(ids[k], set()).update(found - {ids[k]})
            floor = step.start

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

    def schedule(self, specs: list[PlanStep], ids: list[int]) -> list[PlanStep] | None:
        """The specs re-timed in list order; None when a step comes before a learnt predecessor."""
        ends: dict[int, int] = {}
        busy: Busy = {}
        where = {uri: r.location for uri, r in self.model.world.robots.items()}
        out, floor = [], 0
        present = set(ids)
        for spec, sid in zip(specs, ids, strict=True):
            preds = self.preds(sid) & present  # a dropped step constrains nothing
            if any(p not in ends for p in preds):
                return None
            t0 = max([floor] + [ends[p] for p in preds])
            if not self._positioned(spec, where):
                return None
            step = self._place(spec, t0, busy, where)
            ends[sid] = step.end
            floor = step.start
            out.append(step)
        return out

    def _positioned(self, spec: PlanStep, where: dict[str, str | None]) -> bool:
        """Whether the robots the step's preconditions place somewhere were last driven there."""
        robots = self.model.world.robots
        return all(where.get(str(a.args[0].value)) == str(a.args[1].value)
                   for a in self._atoms(spec, preconditions=True)
                   if a.predicate == AT and len(a.args) == 2 and str(a.args[0].value) in robots)

    def _duration(self, spec: PlanStep, where: dict[str, str | None]) -> tuple[int, str | None]:
        """Ticks the step lasts from where its robot stands, and where the robot ends up."""
        proc = self.model.processes[spec.process]
        d = proc.duration if isinstance(proc, m.AtomicProcess) else None
        if d is None or d.travel_to is None or spec.robot is None:
            return (d.ticks if d else spec.duration), None
        target = dict(spec.args).get(d.travel_to)
        origin, world = where.get(spec.robot), self.model.world
        if target is None:
            return d.ticks, None
        goal = str(target.value)
        if origin is None or origin not in world.locations or goal not in world.locations:
            return d.ticks, goal
        return d.ticks + world.travel_ticks(spec.robot, origin, goal), goal

    def _place(self, spec: PlanStep, t0: int, busy: Busy, where: dict[str, str | None]) -> PlanStep:
        """The step at the first moment from t0 its resources are free; books them."""
        ticks, arrives = self._duration(spec, where)
        needs = self.demands(spec)
        ends = {e for need in needs for r in need.options for _, e in busy.get(r, ()) if e > t0}
        times = sorted({t0} | ends)
        for t in times:
            chosen = _free(needs, busy, t, t + ticks)
            if chosen is not None:
                break
        else:  # unreachable: after the last end everything is free
            t, chosen = times[-1], []
        for r in chosen:
            busy.setdefault(r, []).append((t, t + ticks))
        if arrives is not None:
            where[spec.robot] = arrives  # type: ignore[index]
        return replace(spec, start=t, duration=ticks)


def _ground_atoms(proc: m.AtomicProcess, step: PlanStep, preconditions: bool) -> frozenset[m.Atom]:
    env = step_env(proc, step)
    if preconditions:
        atoms = [c for c in _conjuncts(proc.preconditions) if isinstance(c, m.Atom)]
    else:
        atoms = [e.atom for r in proc.results if r.condition == m.TRUE for e in r.effects if e.positive]
    grounded = (m.Atom(a.predicate, tuple(env.get(t) if isinstance(t, m.Var) else t for t in a.args))
                for a in atoms)
    return frozenset(a for a in grounded if all(x is not None for x in a.args))


def _conjuncts(c: m.Condition) -> list[m.Condition]:
    return [x for a in c.args for x in _conjuncts(a)] if isinstance(c, m.And) else [c]


def _free(needs: list[Demand], busy: Busy, start: int, end: int) -> list[str] | None:
    """An option per demand free over [start, end) (one item may serve several), or None."""
    chosen: list[str] = []
    for need in needs:
        pick = next((r for r in need.options if r in chosen or
                     all(e <= start or end <= s for s, e in busy.get(r, ()))), None)
        if pick is None:
            return None
        chosen.append(pick)
    return chosen


def objective_of(steps: list[PlanStep]) -> tuple[int, int, int]:
    """The ranked objective of re-timed steps (runtime.baseline.objective without a Plan)."""
    return (max((s.end for s in steps), default=0), len({s.robot for s in steps if s.robot}),
            sum(s.duration for s in steps))
