"""Improve a valid plan on the objective's second criterion: fewer robots, same times.

Planners optimise makespan only. This pass tries to hand all steps of one
robot to another robot at unchanged times, so the makespan cannot grow, and
keeps a change only when the validator accepts the new plan (capabilities,
hardware conflicts, travel times and variable bindings are all its job).
"""

from __future__ import annotations

import logging
from dataclasses import replace

from compiler import model as m
from runtime.plan import Plan, PlanStep

log = logging.getLogger(__name__)


def _reassign(step: PlanStep, old: str, new: str) -> PlanStep:
    """The step with robot `old` replaced by `new`, in its robot and its arguments."""
    if step.robot != old:
        return step
    args = tuple((uri, m.Const(new) if v.is_individual and v.value == old else v) for uri, v in step.args)
    return replace(step, robot=new, args=args)


def _candidate(plan: Plan, old: str, new: str) -> Plan:
    steps = [_reassign(s, old, new) for s in plan.steps]
    return Plan(steps, plan.tick, plan.encoding, plan.planner)


def consolidate_robots(plan: Plan, model: m.ProcessModel, goal: m.Goal) -> Plan:
    """Merge robots' work while the validator agrees; returns the best plan found."""
    from runtime.validate import validate

    improved = True
    while improved and len(plan.robots) > 1:
        improved = False
        load = {r: sum(s.duration for s in plan.steps if s.robot == r) for r in plan.robots}
        for old in sorted(load, key=lambda r: (load[r], r)):
            for new in sorted((r for r in load if r != old), key=lambda r: (-load[r], r)):
                candidate = _candidate(plan, old, new)
                if validate(candidate, model, goal).ok:
                    log.info("robots: moved the steps of %s to %s", old, new)
                    plan, improved = candidate, True
                    break
            if improved:
                break
    return plan
