"""Candidate next steps for the baseline search: bindings and the earliest start allowed.

The interpreter (runtime.program) says which atomic Performs may run next; this
module turns each into concrete PlanSteps: every way to fill its unbound inputs
(the acting robot among the robots with the required capabilities, other
inputs among the world's individuals of their type), each scheduled at the
earliest time at which the program order allows it, its hardware (or the whole
robot), its target location and the facts it uses up are free, and its
preconditions hold. Steps come in nondecreasing start order, because the
interpreter consumes them so. (The search validates its final plan.)
"""

from __future__ import annotations

import itertools
import logging
from bisect import bisect_right
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from runtime.plan import PlanStep

# the interpreter's frontier and final test are private there; the search needs them with bindings
from runtime.program import NOTHING_SEEN, Ctx, Program, Waiting, _final, _frontier, as_dict, type_ok
from runtime.timeline import State, Timeline, step_env
from runtime.validate import Demand, StepCheck, demands, expected_duration

log = logging.getLogger(__name__)

Held = tuple[tuple[str, int, int], ...]  # resource id, start, end of the step holding it
Placed = tuple[PlanStep, tuple[str, ...]]  # a scheduled step and the resources it takes


def frontier(program: Program, timeline: Timeline) -> list[tuple[Waiting, dict[m.Var, m.Const]]]:
    """The atomic Performs that may run next, with the bindings of their configuration.

    Mirrors runtime.program.next_performs (which returns only the Perform URIs);
    `timeline` is program.timeline(), built once per search node. The
    bindings dicts are the configurations' own (shared: read only).
    """
    ctx = Ctx(program.static, timeline, consumed=len(program.steps))
    seen: dict[tuple, tuple[Waiting, dict[m.Var, m.Const]]] = {}
    for node, env in program.configs:
        bound = as_dict(env)  # hundreds of pairs on big parties: a copy rehashed every variable
        for w in _frontier(node, env, ctx, program.now, NOTHING_SEEN):
            seen.setdefault((w, env), (w, bound))
    return list(seen.values())


def is_done(program: Program, timeline: Timeline) -> bool:
    """Whether the program may stop here: runtime.program.final with a timeline built once."""
    ctx = Ctx(program.static, timeline, consumed=len(program.steps))
    return any(_final(node, env, ctx) for node, env in program.configs)


def _choices(term: m.Term, param: m.Parameter, proc: m.AtomicProcess,
             world: m.World) -> list[m.Const] | None:
    """Values a Perform argument may take; None when the argument is left to the step (an output)."""
    if isinstance(term, m.Const):
        return [term]
    if param.role is not m.Role.INPUT:
        assumed = dict(proc.assumed).get(param.uri)
        return [assumed] if isinstance(assumed, m.Const) else None
    if param.uri == proc.agent:
        pool = [m.Const(r.uri) for r in world.robots.values()
                if all(r.has_capability(c) for c in proc.requires)]
    elif param.is_data:
        return []  # a data input the program leaves open cannot be enumerated
    else:
        pool = [m.Const(i.uri) for i in world.individuals()]
    return [v for v in pool if type_ok(param.type, v, world) and type_ok(term.type, v, world)]


def bindings(w: Waiting, env: dict[m.Var, m.Const], model: m.ProcessModel) -> Iterator[dict[str, m.Const]]:
    """Every assignment of values to the Perform's parameters (bound variables keep their value)."""
    proc = model.processes[w.perform.process]
    if not isinstance(proc, m.AtomicProcess):  # the frontier yields atomic Performs only
        return
    def options(uri: str, term: m.Term) -> list[m.Const] | None:
        value = env.get(term) if isinstance(term, m.Var) else None
        return [value] if value is not None else _choices(term, proc.parameter(uri), proc, model.world)

    yield from assignments((uri, options(uri, term)) for uri, term in w.perform.args)


def assignments(pools: Iterable[tuple[str, list[m.Const] | None]]) -> Iterator[dict[str, m.Const]]:
    """Every choice of one value per parameter URI from its pool; None pools leave the parameter out."""
    kept = [(uri, pool) for uri, pool in pools if pool is not None]
    for combo in itertools.product(*(pool for _, pool in kept)):
        yield dict(zip((uri for uri, _ in kept), combo, strict=True))


@dataclass(frozen=True)
class Scheduler:
    """Places steps at the earliest time after `floor` the plan so far allows."""

    model: m.ProcessModel
    timeline: Timeline
    held: Held
    floor: int  # the start of the last step: starts never decrease
    states: dict[int, State] = field(default_factory=dict)  # state_at is costly: once per time
    by_end: list = field(default_factory=list)  # [held sorted by end, their ends], made once (_by_end)

    def state(self, t: int) -> State:
        """The state at `t`, computed once."""
        if t not in self.states:
            self.states[t] = self.timeline.state_at(t)
        return self.states[t]

    def earliest(self, w: Waiting, args: dict[str, m.Const]) -> Placed | None:
        """The step at the first moment it fits with the resources it takes, or None when it never does."""
        proc = self.model.processes[w.perform.process]
        if not isinstance(proc, m.AtomicProcess):
            return None
        robot = acting_robot(proc, args, self.model.world)
        if robot == "":
            return None
        t0 = max(self.floor, w.ready.t)
        _, ends = self._by_end()
        for t in sorted({t0, *ends[bisect_right(ends, t0):]}):
            step = self._at(t, proc, args, robot, (w.perform.uri,))
            if step is not None:
                return step
        return None

    def _at(self, t: int, proc: m.AtomicProcess, args: dict[str, m.Const], robot: str | None,
            path: tuple[str, ...]) -> Placed | None:
        """The step starting at `t` if its preconditions, duration and resources allow it."""
        step = self.timed(t, proc, tuple(args.items()), robot, path)  # path: the Perform only
        if step is None:
            return None
        items = self.assign(step)
        return (step, items) if items is not None else None

    def timed(self, t: int, proc: m.AtomicProcess, args: tuple[tuple[str, m.Const], ...], robot: str | None,
              path: tuple[str, ...]) -> PlanStep | None:
        """The step starting at `t` with its duration if its preconditions and duration allow it
        (resources aside)."""
        draft = PlanStep(t, 0, proc.uri, args, robot, path)
        if not self.state(t).holds(proc.preconditions, step_env(proc, draft)):
            return None
        ticks = expected_duration(StepCheck(draft, proc, self.model, self.timeline))
        return None if isinstance(ticks, str) else replace(draft, duration=ticks)

    def _by_end(self) -> tuple[list, list[int]]:
        """The held items sorted by the end of their steps, and those ends: a step overlaps only those
        ending after its start, and on a long plan most ended long before."""
        if not self.by_end:
            held = sorted(self.held, key=lambda h: h[2])
            self.by_end.extend((held, [e for _, _, e in held]))
        return self.by_end[0], self.by_end[1]

    def overlapping(self, start: int, end: int) -> frozenset[str]:
        """The items held by steps (s, e) with s < end and start < e: overlapping a step from `start`
        to `end`, or running across `start` when the two are equal."""
        held, ends = self._by_end()
        return frozenset(r for r, s, _ in held[bisect_right(ends, start):] if s < end)

    def assign(self, step: PlanStep) -> tuple[str, ...] | None:
        """Free resources for each of the step's demands (greedy; one item may serve several)."""
        return choose(demands(step, self.model), self.overlapping(step.start, step.end))


def acting_robot(proc: m.AtomicProcess, args: dict[str, m.Const], world: m.World) -> str | None:
    """The acting robot's URI; None for agent-less steps, "" when it is no capable robot."""
    agent = args.get(proc.agent) if proc.agent else None
    if agent is None:
        return None
    robot = world.robots.get(str(agent.value))
    if robot is None or not all(robot.has_capability(c) for c in proc.requires):
        return ""
    return robot.uri


def choose(needs: Iterable[Demand], busy: frozenset[str]) -> tuple[str, ...] | None:
    """For each demand the first option no overlapping step holds (or this step already took); None
    when one has none."""
    chosen: list[str] = []
    for need in needs:
        pick = next((r for r in need.options if r in chosen or r not in busy), None)
        if pick is None:
            return None
        chosen.append(pick)
    return tuple(chosen)
