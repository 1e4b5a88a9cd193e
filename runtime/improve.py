"""Improve a valid plan: local search for a shorter makespan, and fewer robots at equal times.

`improve_plan` is an anytime local search over step lists (runtime.improve_replay
decodes a list into a left-shifted plan through the interpreter,
runtime.improve_moves changes lists). A candidate is kept when it is no worse
by the ranked objective (makespan, robots used, busy time), so the search
can cross plateaus; the best lists are validated once at the end, best
first, and the input plan is returned when nothing better validates.

`consolidate_robots` serves the objective's second criterion: planners
optimise makespan only, so it hands all steps of one robot to another robot
at unchanged times (the makespan cannot grow) and keeps a change only when
the validator accepts the new plan.
"""

from __future__ import annotations

import logging
import random
import time
from dataclasses import dataclass, field, replace

from compiler import model as m
from runtime.baseline import objective
from runtime.improve_moves import WEIGHTS, create_move
from runtime.improve_replay import Decoded, Replayer, specs_of
from runtime.plan import Plan, PlanStep

log = logging.getLogger(__name__)
KEEP_BEST = 4  # improving plans remembered for the final validation (best first)


@dataclass
class Search:
    """The local search's state: the current list, the best plans found, counters."""

    replayer: Replayer
    rng: random.Random
    current: Decoded
    best: list[Plan] = field(default_factory=list)  # strictly improving, last is best
    moves: int = 0
    accepted: int = 0

    def step(self) -> None:
        """Try one random move; keep it when it is no worse than the current list."""
        names = sorted(WEIGHTS)
        name = self.rng.choices(names, weights=[WEIGHTS[n] for n in names])[0]
        move = create_move(name)(self.current, self.replayer.model, self.rng)
        self.moves += 1
        if move is None:
            return
        new = self.replayer.decode(move.specs, self.current, move.keep, move.pins)
        if new is None or objective(new.plan) > objective(self.current.plan):
            return
        self.current, self.accepted = new, self.accepted + 1
        self.offer(new.plan)

    def offer(self, plan: Plan) -> None:
        """Remember `plan` if it beats the best so far."""
        if not self.best or objective(plan) < objective(self.best[-1]):
            log.debug("improve: %s after %d moves", objective(plan), self.moves)
            self.best = (self.best + [plan])[-KEEP_BEST:]


def improve_plan(plan: Plan, model: m.ProcessModel, goal: m.Goal, seconds: float, seed: int = 0,
                 max_moves: int | None = None) -> Plan:
    """A plan at least as good as `plan` and valid, found within about `seconds` (plus one validation).

    Reproducible for a seed when `max_moves` rather than the time ends the search.
    """
    from runtime.validate import validate

    t0 = time.monotonic()
    replayer = Replayer(model, goal, plan)
    first = replayer.decode(specs_of(plan)) if plan.steps else None
    if first is None:
        return plan
    search = Search(replayer, random.Random(seed), first, [plan])
    search.offer(first.plan)
    while time.monotonic() - t0 < seconds and (max_moves is None or search.moves < max_moves):
        search.step()
    for candidate in reversed(search.best):
        if candidate is plan or validate(candidate, model, goal).ok:
            log.info("improve: makespan %d -> %d ticks (%d moves, %d kept, %d replays, %.1f s)",
                     plan.makespan, candidate.makespan, search.moves, search.accepted,
                     replayer.replays, time.monotonic() - t0)
            return candidate
        log.warning("improve: a replayed plan failed validation; trying the next best")
    return plan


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
