"""Improve a valid plan: local search for a shorter makespan, and fewer robots at equal times.

`improve_plan` is an anytime local search over step lists. The interpreter
replay (runtime.improve_replay) turns a list into a left-shifted plan, exactly
but slowly; an estimate (runtime.improve_estimate) times a list a thousand
times faster with predecessors learnt from replays. Each round walks a few
hundred moves (runtime.improve_moves) on estimates, keeping moves no worse by
the search's key (makespan, robots used, each robot's end latest first, busy
time; then compactness: runtime.improve_estimate.score), so it crosses
plateaus; improving walks are replayed, and a replay that disagrees teaches
the estimate and sends the search back. Those moves keep
the plan's set of steps; when the walks stall, the search instead rebuilds
one composite run or Choice branch (runtime.improve_ruin: another branch,
another robot, fewer loop passes) or kicks the list with random moves. The
best replayed plans are validated at the end, best first, and the input
plan comes back when nothing better validates.

`consolidate_robots` serves the objective's second criterion: planners
optimise makespan only, so it hands all steps of one robot to another robot
at unchanged times (the makespan cannot grow) and keeps a change only when
the validator accepts the new plan.
"""

from __future__ import annotations

import logging
import random
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

from compiler import model as m
from runtime.baseline import objective
from runtime.improve_estimate import Estimator, plan_score, score
from runtime.improve_menu import WEIGHTS, create_move
from runtime.improve_moves import Context, Draft
from runtime.improve_regroup import Regrouper
from runtime.improve_replay import Decoded, Replayer, specs_of
from runtime.improve_ruin import Rebuilder, pick_ruin
from runtime.improve_scopes import scopes_of
from runtime.plan import Plan, PlanStep

log = logging.getLogger(__name__)
KEEP_BEST = 4  # improving plans remembered for the final validation (best first)
WALK = 300  # estimated moves per round (about 1 ms each on the party) before its best list is replayed
UPHILL, UPHILL_RATE = 0.05, 0.02  # walks take a move up to 5 % longer one time in 50
CONFIRM_STALL = 2  # an improvement is replayed after 2 rounds without another (a replay costs ~6 walks)
STALL, KICK = 3, 4  # after 3 rounds without gain, 4 random moves shake the draft
BATCH = 4  # improving rounds between replays: the estimate is rarely wrong
RUIN_EVERY = 3  # every third stall (from the first) is met by rebuilding a scope instance rather than a kick
RUIN_COST = 1.0  # timed searches rebuild only where a replay takes under a second (big parties: kicks)
# A candidate is checked within this many first-replay times (at least MIN_CHECK_SECONDS): readings can
# multiply past any budget in a list the replay, capping readings, took in its stride. Up to CHECK_TRIES
# candidates get that long, best first: the next best is a shorter plan than the input one too (an 8x30
# run lost a 3708-tick plan and kept the 4224-tick input when the one check ran out of time).
CHECK_REPLAYS, MIN_CHECK_SECONDS, CHECK_TRIES = 2.0, 2.0, 3
RUIN_SLACK = 0.1  # a rebuilt list estimated more than 10 % longer than the current one is not walked on
MIN_PATIENCE_SECONDS = 1.0  # a search runs at least this long after its last gain before it is converged
RESTART_PATIENCE = 1.0  # a converged search (`converged` with this patience) restarts from the best plan
RESTART_REPLAYS = 10  # ... but not before it went this many replays' time without a shorter current list
FRUITLESS = 2  # a patient search ends after this many searches in a row found nothing shorter
# Every third fruitless search in a row is followed by one from the input plan rather than the best: restarts
# from the best stay in its basin (a 300 s search at 4x12 made 83 of them and stayed at 2576 ticks, where
# 10 s searches of other seeds got down to 2417). 60 s searches from the first 4x12 plan, 12 seeds: mean
# 2479 -> 2454 ticks, the worst 2617 -> 2525; shorter in 8, the same in 1, up to 46 ticks longer in 3.
# On the 4x12 party of seed 2, 40 s, 8 seeds: mean 2513 -> 2470, the worst 2613 -> 2586.
FRESH_EVERY = 3


def converged(since_gain: float, to_gain: float, patience: float,
              floor: float = MIN_PATIENCE_SECONDS) -> bool:
    """Whether a search has waited long enough for its next gain: `patience` times as long as it took to
    reach its last one (`to_gain`, from its start), and at least `floor` seconds.

    Gains come ever more slowly (8x30 party: 4220 -> 3969 -> 3818 ticks by 9 and 17 s, 3791 at 55 s), so
    a search that has gone as long again without one is likely done; a small party's is done in a
    second or two.
    """
    return since_gain >= max(floor, patience * to_gain)


def _key(step: PlanStep) -> tuple:
    return step.process, step.args, step.robot


def common_prefix(a: tuple[PlanStep, ...], b: list[PlanStep]) -> int:
    """How many leading steps two lists share (times aside)."""
    n = 0
    while n < min(len(a), len(b)) and _key(a[n]) == _key(b[n]):
        n += 1
    return n


def by_start(d: Draft) -> Draft:
    """The draft in estimated start order (list order on ties): the order the replay consumes steps in.

    The estimate keeps list order only among steps that share a robot, a fact
    or an order, so sorting changes no estimated time.
    """
    if not d.slots:
        return d
    order = sorted(range(len(d.specs)), key=lambda k: (d.slots[k][0], k))
    if order == list(range(len(order))):
        return d
    return d.permuted(order)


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
    pending: int = 0  # improving rounds since the draft was last replayed
    stalled: int = 0  # rounds since the estimate last improved
    stalls: int = 0  # times the walks stalled
    gains: dict[str, int] = field(default_factory=dict)  # estimated gains per move name (for the log)
    timed: bool = False  # the clock ends the search: replay when walking has cost a replay's time
    walked: float = 0.0  # seconds walked since the last replay
    replay_cost: float = 0.0  # seconds the last replay took
    kicks: int = 0
    ruins: int = 0
    gained: bool = False  # whether the best plan improved since the search began
    moved_at: float = 0.0  # when the current list last got shorter (or used fewer robots or less time)
    begun: float = 0.0
    best_replay: Decoded | None = None  # the exact replay of best[-1], if this search made it

    def __post_init__(self) -> None:
        self.context = Context(self.replayer.model, self.estimator.preds, self.estimator.schedule)
        self.scopes = scopes_of(self.replayer.model, self.replayer.goal.process)
        self.rebuilder = Rebuilder(self.replayer, self.estimator, self.context, self._fresh)
        self.ids = list(range(len(self.current.steps)))
        self.fresh = len(self.ids)
        self.adopt(self.current, self.ids)
        self.begun = self.moved_at = time.monotonic()
        self.gained = False  # the adoption above is the start, not a gain

    def adopt(self, d: Decoded, ids: list[int]) -> None:
        """Make an exact replay the current list."""
        d = self.replayer.relink(d)
        self.current, self.ids = d, ids
        self.estimator.learn(d, ids, current=True)
        self.estimator.keep_orders(ids)  # an exact list breaks no learnt order: else no move from it would
        draft = Draft.of(d, ids)
        slots = self.estimator.schedule(draft.specs, draft.ids)
        self.draft = draft.with_slots(slots) if slots is not None else draft
        self.score = score(draft.specs, slots) if slots is not None else plan_score(d.plan) + (0,)
        self.estimate = self.score[:-1]
        log.debug("improve: adopted %s, estimated %s", objective(d.plan), self.estimate)
        self.offer(d.plan, d)

    def round(self) -> None:
        """One walk from the draft; replayed after BATCH improving rounds, or before the walks stall."""
        self.rounds += 1
        t0 = time.monotonic()
        self.draft, self.score = self.walk()
        self.walked += time.monotonic() - t0
        improved = self.score[:-1] < self.estimate
        if improved:
            self.estimate, self.pending = self.score[:-1], self.pending + 1
        self.stalled = 0 if improved else self.stalled + 1
        if self.pending >= BATCH or (self.pending and self.stalled >= CONFIRM_STALL) or self.due():
            self.confirm()
        if self.stalled >= STALL:
            self.stalls += 1
            dear = self.timed and self.replay_cost > RUIN_COST
            ruin = self.stalls % RUIN_EVERY == 1 % RUIN_EVERY and not dear
            if not (ruin and self.ruin()):
                self.kick()

    def due(self) -> bool:
        """Whether the walks since the last replay took as long as one (timed searches only).

        Where replays are cheap (small parties) improvements are replayed at
        once; where dear (a 4x12 party's take seconds) the walks batch them.
        """
        return self.timed and self.pending > 0 and self.walked >= self.replay_cost

    def ruin(self) -> bool:
        """Stuck: walk on from the current list with one scope instance rebuilt (like a kick); False if none.

        The rebuilt list is usually longer at first (its new steps were placed
        by the estimate alone); it is replayed once a walk from it beats the current list.
        """
        ruin = pick_ruin(self.current, self.scopes, self.rng)
        draft = self.rebuilder.rebuild(self.current, self.ids, ruin) if ruin is not None else None
        value = score(draft.specs, list(draft.slots)) if draft is not None else None
        if value is None or value[0] > self.estimate[0] * (1 + RUIN_SLACK):
            return False
        self.ruins, self.stalled = self.ruins + 1, 0
        self.draft, self.score = draft, value
        return True

    def kick(self) -> None:
        """Stuck: walk on from a few random feasible moves, however much worse (the best is kept)."""
        self.stalled, self.kicks = 0, self.kicks + 1
        draft, names, done = self.draft, sorted(WEIGHTS), 0
        for _ in range(KICK * 10):
            candidate = create_move(self.rng.choice(names))(draft, self.context, self.rng)
            slots = self.estimator.schedule(candidate.specs, candidate.ids) if candidate else None
            if slots is not None:
                draft, done = candidate.with_slots(slots), done + 1  # type: ignore[union-attr]
                if done == KICK:
                    break
        self.draft, self.score = draft, score(draft.specs, list(draft.slots))

    def walk(self) -> tuple[Draft, tuple]:
        """WALK estimated moves (no worse, rarely a little worse); the best draft met, the last on ties."""
        draft, value = self.draft, self.score
        best, best_value = draft, value
        names = sorted(WEIGHTS)
        weights = [WEIGHTS[n] for n in names]
        for _ in range(WALK):
            name = self.rng.choices(names, weights=weights)[0]
            candidate = create_move(name)(draft, self.context, self.rng)
            self.moves += 1
            slots = self.estimator.schedule(candidate.specs, candidate.ids) if candidate else None
            if slots is None:
                continue
            new = score(candidate.specs, slots)  # type: ignore[union-attr]
            if not self.accept(new, value):
                continue
            draft, value = candidate.with_slots(slots), new  # type: ignore[union-attr]
            if value[:-1] < best_value[:-1]:
                self.gains[name] = self.gains.get(name, 0) + 1
            if value <= best_value:
                best, best_value = draft, value
        return best, best_value

    def accept(self, new: tuple, old: tuple) -> bool:
        """No worse, or now and then a little longer (a walk may climb out of a dip)."""
        if new <= old:
            return True
        return new[0] <= old[0] * (1 + UPHILL) and self.rng.random() < UPHILL_RATE

    def confirm(self) -> None:
        """Replay the draft exactly; adopt it when no worse than the current list, else go back."""
        if not self.pending:
            return
        self.pending = 0
        draft = by_start(self.draft)
        keep = common_prefix(draft.specs, self.current.steps)
        t0 = time.monotonic()
        new = self.replayer.decode(list(draft.specs), self.current, keep, draft.spec_pins())
        self.replay_cost, self.walked = time.monotonic() - t0, 0.0
        log.debug("improve: replayed %d of %d steps in %.1f s (%s dropped, %s appended)",
                  len(draft.specs) - keep, len(draft.specs), self.replay_cost,
                  new.dropped if new else "-", new.completed if new else "-")
        if new is not None and plan_score(new.plan) <= plan_score(self.current.plan):
            if objective(new.plan) < objective(self.current.plan):
                self.moved_at = time.monotonic()
            self.adopt(new, self._ids(draft, new))
            return
        self.disappointed += 1
        log.debug("improve: estimated %s, replayed %s", self.estimate, objective(new.plan) if new else None)
        seen = new or self.replayer.stuck
        if seen is not None:
            self.blame(draft, seen)
        if new is not None:  # a stuck replay's waits are a broken program's: they teach nothing
            self.estimator.learn(new, self._ids(draft, new), current=False)
        self.adopt(self.current, self.ids)  # back to the last exact list

    def blame(self, draft: Draft, seen: Decoded) -> None:
        """The first spec the replay dropped keeps the current list's order with the specs moved past it.

        A barrier (cleaning up waits for every detection) shows in a replay as
        one predecessor, the last; a move that puts another one last breaks it.
        """
        placed = set(seen.origin)
        k = next((k for k in range(len(draft.specs)) if k not in placed), None)
        if k is None:
            return
        was = {sid: n for n, sid in enumerate(self.ids)}
        mine = was.get(draft.ids[k])
        if mine is not None:
            passed = {sid for sid in draft.ids[k + 1:] if was.get(sid, mine) < mine}
            self.estimator.add_preds(draft.ids[k], passed)

    def _ids(self, draft: Draft, d: Decoded) -> list[int]:
        """Step ids of a replay of `draft`: the spec's own, new ones for appended steps."""
        return [draft.ids[o] if o >= 0 else self._fresh() for o in d.origin]

    def _fresh(self) -> int:
        self.fresh += 1
        return self.fresh

    def offer(self, plan: Plan, replay: Decoded | None = None) -> None:
        """Remember `plan` (and its exact replay, to restart from) if it beats the best so far."""
        if not self.best or objective(plan) < objective(self.best[-1]):
            log.debug("improve: %s after %d moves", objective(plan), self.moves)
            self.best = (self.best + [plan])[-KEEP_BEST:]
            self.best_replay, self.gained = replay, True


def restart(search: Search, seed: int, origin: Decoded | None = None) -> Search:
    """A fresh search (a new estimate, a new random stream) from the best plan so far, with its runs
    regrouped where that cuts travel (runtime.improve_regroup; as it was if that does not replay); or
    from `origin` (the input plan's replay), keeping the best plans so far to beat.

    Measured on the 8x30 party: 60 s of search reached 3758 ticks; 60 s more went on to 3748 in the same
    search, but to 3589 in a fresh one and to 3488 in a fresh one from a regrouped list (3853; regrouped
    by a prototype of runtime.improve_regroup). Likely the predecessors a long search learns from its
    failed replays forbid more and more moves.
    """
    search.confirm()  # what the walks found since the last replay
    replayer, best = search.replayer, search.best_replay or search.current  # current: nothing beat the input
    if origin is not None:
        start = origin
    else:
        specs = Regrouper(replayer.model, best).regrouped()
        start = (replayer.decode(specs) if specs is not None else None) or best
    fresh = Search(replayer, Estimator(replayer.model, replayer.goal.process, free=True), random.Random(seed),
                   start, list(search.best), timed=search.timed)
    fresh.replay_cost = search.replay_cost
    if fresh.best_replay is None:  # the start is longer: the best stays the last search's
        fresh.best_replay = best
    log.debug("improve: restarted from %d ticks (%s)", start.plan.makespan,
              "the input plan" if origin is not None else f"the best, {best.plan.makespan}, regrouped")
    return fresh


def improve_plan(plan: Plan, model: m.ProcessModel, goal: m.Goal, seconds: float, seed: int = 0,
                 max_rounds: int | None = None, stop: Callable[[], bool] | None = None,
                 patience: float | None = None) -> Plan:
    """A plan at least as good as `plan` and valid, found within about `seconds`.

    The first replay of the plan (what removes needless waits) must fit in
    `seconds`, else `plan` comes back as it was; the last replay (of the best
    walk since the one before) may run past it by about one replay's time, and
    the checks of the best plans by CHECK_REPLAYS replays' time each (one
    check, unless a candidate runs out of time; at most CHECK_TRIES).

    Reproducible for a seed when `max_rounds` rather than the time ends the search.
    `stop()` turning true ends the search after the current round (e.g. once
    a planner searching alongside has answered). A timed search that has
    `converged` (no shorter plan for as long again as the last one took to
    find) starts afresh from the best plan (`restart`; after FRESH_EVERY
    fruitless searches in a row, from the input plan), and so does one
    halfway through a long budget (each half at least 20 replays' time);
    with `patience` (the factor instead of RESTART_PATIENCE) it ends there
    when the last FRUITLESS searches found nothing shorter.
    """
    from runtime.validate import VALID, Verdict, validate

    t0 = time.monotonic()
    replayer = Replayer(model, goal, plan, deadline=t0 + seconds)
    first = replayer.decode(specs_of(plan)) if plan.steps else None
    if first is None and replayer.stuck is not None:  # it needed a reading the cap dropped
        replayer.max_readings = float("inf")
        first = replayer.decode(specs_of(plan))
    if first is None:  # not replayable, or the budget is too small for one replay
        return plan
    search = Search(replayer, Estimator(model, goal.process, free=True), random.Random(seed), first, [plan],
                    timed=max_rounds is None)
    replay = search.replay_cost = time.monotonic() - t0  # what one replay costs here and now
    restarts = fruitless = 0

    def over() -> bool:
        out_of_rounds = max_rounds is not None and search.rounds >= max_rounds
        return time.monotonic() >= t0 + seconds - replay or out_of_rounds or (stop is not None and stop())

    while not over():
        search.round()
        since, took = time.monotonic() - search.moved_at, search.moved_at - search.begun
        floor = max(MIN_PATIENCE_SECONDS, RESTART_REPLAYS * search.replay_cost)
        halfway = restarts == 0 and time.monotonic() - t0 >= seconds / 2 >= 2 * floor
        if max_rounds is None and (halfway or converged(since, took, patience or RESTART_PATIENCE, floor)):
            fruitless = 0 if search.gained else fruitless + 1
            if patience is not None and fruitless >= FRUITLESS:
                break  # patient, and the last searches found nothing shorter: done
            origin = first if fruitless and fruitless % FRESH_EVERY == 0 else None
            search, restarts = restart(search, seed + restarts + 1, origin), restarts + 1
    replayer.deadline = max(replayer.deadline, time.monotonic() + replay)  # the last replay may finish
    search.confirm()
    tries = 0
    for candidate in reversed(search.best):
        checks_end = time.monotonic() + max(MIN_CHECK_SECONDS, CHECK_REPLAYS * replay)
        verdict = VALID if candidate is plan else validate(candidate, model, goal, deadline=checks_end)
        if verdict.verdict is Verdict.UNDECIDED:
            tries += 1
            log.info("improve: no verdict on the %d-tick plan in the time allowed (%s)", candidate.makespan,
                     verdict.reason)
            if tries >= CHECK_TRIES:
                break  # the input plan stands
            continue
        if verdict.ok:
            log.info("improve: makespan %d -> %d ticks (%d restarts; the last search: %d rounds, %d moves, "
                     "%d rebuilds; %d replays, %d worse than estimated, %.1f s)", plan.makespan,
                     candidate.makespan, restarts, search.rounds, search.moves, search.ruins,
                     replayer.replays, search.disappointed, time.monotonic() - t0)
            log.debug("improve: estimated gains by move %s", search.gains)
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
