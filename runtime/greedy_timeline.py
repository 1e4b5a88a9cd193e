"""Timelines that grow by one step, and the interpreter's progress on them.

The constructive planner adds one step at a time, each starting no earlier
than the ones before, so the world before the new step's start is unchanged:
`GrowingTimeline.extend` keeps those states and replays only the events from
the new start on (the plain runtime.timeline.Timeline replays every step, and
the interpreter asks it for the same states again and again, so both caches
matter on long plans). `advance` is runtime.program.progress for one step on
such a timeline; the validator still checks the finished plan the plain way.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Iterable
from dataclasses import replace
from itertools import groupby

from compiler import model as m
from runtime.plan import PlanStep

# progress's own loop, for one step on a given timeline: the interpreter keeps these private
from runtime.program import Ctx, Program, _trans
from runtime.timeline import State, Timeline, apply_step, consumed


class GrowingTimeline(Timeline):
    """A Timeline that remembers states and locations and can be extended by a later-starting step."""

    def __init__(self, model: m.ProcessModel, steps: Iterable[PlanStep]):
        super().__init__(model, steps)
        self.model = model
        self._seen_states: dict[float, State] = {}
        self._seen_where: dict[tuple[str, float], str | None] = {}

    def state_at(self, t: float) -> State:
        if t not in self._seen_states:
            self._seen_states[t] = super().state_at(t)
        return self._seen_states[t]

    def location_at(self, robot: str, t: float) -> str | None:
        key = (robot, t)
        if key not in self._seen_where:
            self._seen_where[key] = super().location_at(robot, t)
        return self._seen_where[key]

    def extend(self, step: PlanStep) -> GrowingTimeline:
        """This timeline plus `step`, which starts no earlier than any step here."""
        new = object.__new__(GrowingTimeline)
        new.model, new.world, new._initial = self.model, self.world, self._initial
        new.steps = sorted([*self.steps, step], key=lambda s: (s.end, s.start, s.process))
        new._travel = {**self._travel, step: self.model.processes.get(step.process)}
        new._seen_states, new._seen_where = {}, {}
        split = (step.start, 0 if step.duration == 0 else 1)  # the new step's first event
        keep = bisect_left(self._times, split)
        new._times, new._states = self._times[:keep], self._states[:keep]
        facts = set(self._states[keep - 1] if keep else self._initial)
        later = [e for e in new._events() if e[:2] >= split]
        for when, group in groupby(later, key=lambda e: e[:2]):
            for _, start, s in group:
                proc = new._travel[s]
                if isinstance(proc, m.AtomicProcess):
                    if start:
                        facts -= consumed(proc, s)
                    else:
                        apply_step(facts, proc, s, new.world)
            new._times.append(when)
            new._states.append(frozenset(facts))
        return new


def advance(program: Program, step: PlanStep, timeline: Timeline) -> Program | None:
    """The program after `step` (runtime.program.progress for one step); None if it does not fit.

    `timeline` must hold the program's steps and `step`.
    """
    ctx = Ctx(program.static, timeline, consumed=len(program.steps), now=step.start)
    following = dict.fromkeys(c for node, env in program.configs for c in _trans(node, env, step, ctx))
    if not following:
        return None
    return replace(program, configs=tuple(following), steps=program.steps + (step,))
