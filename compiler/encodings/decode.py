"""UP plans -> runtime.plan.Plan: model processes, arguments, robots, ticks, construct paths."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

from unified_planning.plans import HierarchicalPlan, SequentialPlan, TimeTriggeredPlan

from compiler.encodings.base import ActionInfo, CompiledProblem
from compiler.errors import UnsupportedError
from runtime.plan import Plan, PlanStep

Timed = tuple[int | None, Any, int | None]  # start ticks, action instance, duration ticks


def decode_plan(cp: CompiledProblem, up_plan: Any) -> Plan:
    """Drop control actions; keep one PlanStep per atomic process execution."""
    paths: dict[int, tuple[str, ...]] = {}
    if isinstance(up_plan, HierarchicalPlan):
        _collect_paths(cp, "", up_plan.decomposition, (), paths)
        up_plan = up_plan.action_plan
    steps, clock = [], 0
    for start, inst, dur in _timed(up_plan):
        info = cp.actions.get(inst.action.name)
        objs = [p.object().name for p in inst.actual_parameters]
        duration = dur if dur is not None else _duration(cp, info, objs)
        if start is None:  # sequential plan: one action after the other
            start, clock = clock, clock + duration
        if info is None or info.process is None:
            continue
        path = paths.get(id(inst), info.path)
        steps.append(_step(cp, info, objs, start, duration, path))
    return Plan(steps, tick=cp.tick, encoding=cp.encoding)


def _timed(up_plan: Any) -> list[Timed]:
    if isinstance(up_plan, TimeTriggeredPlan):
        return [(_ticks(s), a, None if d is None else _ticks(d))
                for s, a, d in up_plan.timed_actions]
    if isinstance(up_plan, SequentialPlan):
        return [(None, a, None) for a in up_plan.actions]
    raise UnsupportedError(type(up_plan).__name__, "plan kind", "use a time-triggered, "
                           "sequential or hierarchical plan")


def _ticks(x: Fraction | float | int) -> int:
    """Planner times to ticks: floor is monotone, so orderings survive aries' 0.1 epsilons."""
    return math.floor(Fraction(x))


def _duration(cp: CompiledProblem, info: ActionInfo | None, objs: list[str]) -> int:
    if info is None:
        return 0
    if info.travel is None:
        return info.ticks
    r, f, t = info.travel
    return info.ticks + cp.travel.get((objs[r], objs[f], objs[t]), 0)


def _step(cp: CompiledProblem, info: ActionInfo, objs: list[str], start: int, duration: int,
          path: tuple[str, ...]) -> PlanStep:
    args = tuple((u, cp.consts[o]) for u, o in zip(info.param_uris, objs, strict=True) if u is not None)
    robot = None if info.robot_index is None else str(cp.consts[objs[info.robot_index]].value)
    return PlanStep(start, duration, str(info.process), args, robot, path)


def _collect_paths(cp: CompiledProblem, method: str, dec: Any, prefix: tuple[str, ...],
                   out: dict[int, tuple[str, ...]]) -> None:
    """Walk the decomposition; a step's path is the concatenation of its subtasks' paths."""
    for ident, inst in dec.subtasks.items():
        here = prefix + cp.subtask_paths.get((method, ident), ())
        if hasattr(inst, "decomposition"):
            _collect_paths(cp, inst.method.name, inst.decomposition, here, out)
        else:
            out[id(inst)] = here
