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
from runtime.improve_estimate import Estimator, objective_of
from runtime.improve_moves import WEIGHTS, Draft, create_move
from runtime.improve_replay import Decoded, Replayer, specs_of
from runtime.plan import Plan, PlanStep

log = logging.getLogger(__name__)
KEEP_BEST = 4  # improving plans remembered for the final validation (best first)
WALK = 40  # estimated moves per round before the round's list is replayed or dropped
EXPLORE = 0.05  # share of rounds replayed although the estimate did not improve (learning)


def _key(step: PlanStep) -> tuple:
    return step.process, step.args, step.robot


def common_prefix(a: tuple[PlanStep, ...], b: list[PlanStep]) -> int:
    """How many leading steps two lists share (times aside)."""
    n = 0
    while n < min(len(a), len(b)) and _key(a[n]) == _key(b[n]):
        n += 1
    return n


@dataclass
class Search:
    """The local search's state: the current list, its draft and estimate, the best plans."""

    replayer: Replayer
    estimator: Estimator
    rng: random.Random
    current: Decoded
    best: list[Plan] = field(default_factory=list)  # strictly improving, last is best
    ids: list[int] = field(default_factory=list)
    moves: int = 0
    rounds: int = 0
    fresh: int = 0
    disappointed: int = 0

    def __post_init__(self) -> None:
        self.ids = list(range(len(self.current.steps)))
        self.fresh = len(self.ids)
        self.adopt(self.current, self.ids)

    def adopt(self, d: Decoded, ids: list[int]) -> None:
        """Make an exact replay the current list."""
        d = self.replayer.relink(d)
        self.current, self.ids = d, ids
        self.estimator.learn(d, ids, current=True)
        timed = self.estimator.schedule(d.steps, ids) or d.steps
        self.draft = Draft.of(d, ids).with_specs(timed)
        self.estimate = objective_of(timed)
        log.debug("improve: adopted %s, estimated %s", objective(d.plan), self.estimate)
        self.offer(d.plan)

    def round(self) -> None:
        """A walk of estimated moves from the current list; replay it if the estimate improved."""
        self.rounds += 1
        draft, value = self.draft, self.estimate
        names = sorted(WEIGHTS)
        for _ in range(WALK):
            name = self.rng.choices(names, weights=[WEIGHTS[n] for n in names])[0]
            candidate = create_move(name)(draft, self.replayer.model, self.rng)
            self.moves += 1
            timed = self.estimator.schedule(candidate.specs, candidate.ids) if candidate else None
            if timed is None or objective_of(timed) > value:
                continue
            draft, value = candidate.with_specs(timed), objective_of(timed)  # type: ignore[union-attr]
            if value < self.estimate:
                break
        if value < self.estimate or (draft is not self.draft and self.rng.random() < EXPLORE):
            self.replay(draft)

    def replay(self, draft: Draft) -> None:
        """Decode a draft exactly; adopt it when no worse, else learn why it disappointed."""
        keep = common_prefix(draft.specs, self.current.steps)
        new = self.replayer.decode(list(draft.specs), self.current, keep, draft.spec_pins())
        if new is None:
            log.debug("improve: a replay got stuck (estimated %s)", objective_of(list(draft.specs)))
            return
        ids = [draft.ids[o] if o >= 0 else self._fresh() for o in new.origin]
        if objective(new.plan) <= objective(self.current.plan):
            self.adopt(new, ids)
        else:
            self.disappointed += 1
            log.debug("improve: estimated %s, replayed %s", objective_of(list(draft.specs)),
                      objective(new.plan))
            self.estimator.learn(new, ids, current=False)

    def _fresh(self) -> int:
        self.fresh += 1
        return self.fresh

    def offer(self, plan: Plan) -> None:
        """Remember `plan` if it beats the best so far."""
        if not self.best or objective(plan) < objective(self.best[-1]):
            log.debug("improve: %s after %d moves", objective(plan), self.moves)
            self.best = (self.best + [plan])[-KEEP_BEST:]


def improve_plan(plan: Plan, model: m.ProcessModel, goal: m.Goal, seconds: float, seed: int = 0,
                 max_rounds: int | None = None) -> Plan:
    """A plan at least as good as `plan` and valid, found within about `seconds` (plus one validation).

    Reproducible for a seed when `max_rounds` rather than the time ends the search.
    """
    from runtime.validate import validate

    t0 = time.monotonic()
    replayer = Replayer(model, goal, plan)
    first = replayer.decode(specs_of(plan)) if plan.steps else None
    if first is None:
        return plan
    search = Search(replayer, Estimator(model), random.Random(seed), first, [plan])
    while time.monotonic() - t0 < seconds and (max_rounds is None or search.rounds < max_rounds):
        search.round()
    for candidate in reversed(search.best):
        if candidate is plan or validate(candidate, model, goal).ok:
            log.info("improve: makespan %d -> %d ticks (%d rounds, %d moves, %d replays, %d worse than "
                     "estimated, %.1f s)", plan.makespan, candidate.makespan, search.rounds, search.moves,
                     replayer.replays, search.disappointed, time.monotonic() - t0)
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
