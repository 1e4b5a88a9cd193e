"""The plan improver: never an invalid or worse plan, shorter where the input wastes time, reproducible."""

from __future__ import annotations

import functools
import itertools
import logging
import random
from dataclasses import replace
from pathlib import Path

import pytest
from party_model import party, party_plan

from compiler import model as m
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime import improve
from runtime.baseline import objective, plan_model
from runtime.improve import by_start, consolidate_robots, improve_plan
from runtime.improve_estimate import Estimator, objective_of, plan_score, score
from runtime.improve_menu import create_move
from runtime.improve_moves import Context
from runtime.improve_replay import Replayer, specs_of
from runtime.improve_ruin import Rebuilder, Ruin, instance
from runtime.improve_scopes import scopes_of
from runtime.improve_shift import reverse, shift
from runtime.plan import Plan, PlanStep
from runtime.program import local
from runtime.validate import validate

ROOT = Path(__file__).resolve().parent.parent
CATALOGUE = ROOT / "domains" / "catalogue"
ROUNDS = 4  # rounds end these searches, not the clock: results do not depend on the machine's load
SECONDS = 120.0  # only a guard

# the baseline's plans for these are optimal (tests/test_baseline.py checks them against expected.json)
OPTIMAL = ["A1.1", "A1.3", "A1.4", "A1.5", "A1.6.2", "A1.7", "A1.8", "B1.2.2", "B1.2.3", "B1.2.6",
           "B3", "C1.1", "C3", "D1.1", "D1.2.1", "D2", "E2"]


@functools.cache
def folder(test_id: str) -> tuple[m.ProcessModel, m.Goal, Plan]:
    """Model, default goal and the baseline's (optimal) plan of a catalogue folder."""
    model = load([CATALOGUE / test_id])
    goal = resolve_goal(model, None, ())
    result = plan_model(model, goal, timeout=60.0)
    assert result.plan is not None
    return model, goal, result.plan


@functools.cache
def party_replayed():
    """The party plan replayed once, with an estimator that learnt from it (ids = positions)."""
    model, goal = party()
    decoded = Replayer(model, goal, party_plan()).decode(specs_of(party_plan()))
    assert decoded is not None
    ids = list(range(len(decoded.steps)))
    estimator = Estimator(model)
    estimator.learn(decoded, ids, current=True)
    return decoded, ids, estimator


def padded(plan: Plan, factor: int = 3, gap: int = 10) -> Plan:
    """The plan with gaps: starts multiplied, plus a gap per rank (same order; ends before starts stay so)."""
    steps = [replace(s, start=s.start * factor + gap * k) for k, s in enumerate(specs_of(plan))]
    return Plan(steps, plan.tick, plan.encoding, plan.planner)


def one_robot(plan: Plan, model: m.ProcessModel, goal: m.Goal, robot: str) -> Plan | None:
    """The plan's steps all handed to `robot`, re-timed (None if that is not a plan)."""
    moved = [replace(s, robot=robot, args=tuple((u, m.Const(robot) if v.value in model.world.robots else v)
                                                for u, v in s.args)) for s in plan.steps]
    decoded = Replayer(model, goal, plan).decode(specs_of(Plan(moved)))
    return decoded.plan if decoded is not None else None


@pytest.mark.parametrize("test_id", OPTIMAL)
def test_never_invalid_or_worse_and_keeps_optima(test_id: str) -> None:
    model, goal, plan = folder(test_id)
    better = improve_plan(plan, model, goal, SECONDS, max_rounds=ROUNDS)
    assert validate(better, model, goal).ok
    assert objective(better) == objective(plan)  # optimal already: no better plan exists


@pytest.mark.parametrize("test_id", ["A1.1", "A1.5", "B1.2.2", "B1.2.6", "B3", "C3", "D2", "E2"])
def test_padded_plan_shrinks_to_the_optimum(test_id: str) -> None:
    model, goal, best = folder(test_id)
    slow = padded(best)
    assert validate(slow, model, goal).ok and slow.makespan > best.makespan
    better = improve_plan(slow, model, goal, SECONDS, max_rounds=ROUNDS)
    assert validate(better, model, goal).ok
    assert better.makespan == best.makespan
    assert (better.tick, better.encoding, better.planner) == (slow.tick, slow.encoding, slow.planner)


def test_hands_work_to_an_idle_robot() -> None:
    """C3: one robot taking both orders is valid but slow; the improver gives one order to the other."""
    model, goal, best = folder("C3")
    robot = sorted(model.world.robots)[0]
    alone = one_robot(best, model, goal, robot)
    assert alone is not None and validate(alone, model, goal).ok
    assert alone.robots == {robot} and alone.makespan > best.makespan
    better = improve_plan(alone, model, goal, SECONDS, max_rounds=20)
    assert validate(better, model, goal).ok
    assert better.makespan == best.makespan and len(better.robots) == 2


def test_party_plan_gets_shorter_and_stays_valid() -> None:
    model, goal = party()
    plan = party_plan()
    assert validate(plan, model, goal).ok
    better = improve_plan(plan, model, goal, SECONDS, max_rounds=2)
    assert validate(better, model, goal).ok
    assert better.makespan < party_replayed()[0].plan.makespan < plan.makespan  # moves beat re-timing


def test_replay_left_shifts_the_party_plan() -> None:
    """Re-timing alone (no move) already removes waits, and the estimate reproduces it exactly.

    (Two Delivers are re-read: a can placed earlier now serves the guest who ordered earlier.)
    """
    model, goal = party()
    plan = party_plan()
    decoded, ids, estimator = party_replayed()
    assert len(decoded.steps) == len(plan.steps)
    assert decoded.plan.makespan < plan.makespan
    assert validate(decoded.plan, model, goal).ok
    slots = estimator.schedule(tuple(decoded.steps), tuple(ids))
    assert slots == [(s.start, s.duration) for s in decoded.steps]
    assert objective_of(tuple(decoded.steps), slots) == objective(decoded.plan)
    assert score(tuple(decoded.steps), slots)[:-1] == plan_score(decoded.plan)


def test_the_search_key_lowers_the_next_latest_robot_before_busy_time() -> None:
    """Of two timings with one makespan, the one whose other robot is done sooner comes first, if busier."""
    specs = (PlanStep(0, 50, "P", (), "r1"), PlanStep(0, 30, "P", (), "r2"), PlanStep(0, 5, "Q", ()))
    sooner = score(specs, [(0, 50), (0, 30), (0, 5)])
    later = score(specs, [(0, 50), (20, 25), (0, 5)])  # r2 busy 5 ticks less, done at 45
    assert sooner[:2] == later[:2] == (50, 2)
    assert sooner[2:4] == ((50, 30), 85) and later[2:4] == ((50, 45), 80)
    assert sooner < later


@pytest.mark.parametrize("extra", [0, 1])
def test_a_replay_that_drops_too_many_specs_is_stuck(extra: int) -> None:
    """Specs that fit nowhere (repeats of steps already done) are dropped; past max_drops the replay
    gives up at once, with the steps it placed kept as `stuck` (the search blames the first drop)."""
    model, goal = party()
    specs = specs_of(party_plan())
    replayer = Replayer(model, goal, party_plan())
    alone = replayer.decode(specs)  # drops, re-appends two Delivers (test_replay_left_shifts_the_party_plan)
    assert alone is not None and alone.dropped < replayer.max_drops
    repeats = [specs[k % len(specs)] for k in range(replayer.max_drops - alone.dropped + extra)]
    decoded = replayer.decode(specs + repeats)
    if extra:
        assert decoded is None and replayer.stuck is not None
        assert len(replayer.stuck.steps) == len(specs) - alone.dropped  # nothing appended
    else:
        assert decoded is not None and decoded.dropped == replayer.max_drops
        assert decoded.completed == alone.completed
        assert validate(decoded.plan, model, goal).ok


def test_estimate_refuses_a_step_before_its_predecessor() -> None:
    decoded, ids, estimator = party_replayed()
    k = next(k for k in ids if estimator.preds(k))
    j = min(estimator.preds(k))
    order = list(ids)
    order.insert(j, order.pop(k))  # k now comes before its predecessor j
    assert estimator.schedule(tuple(decoded.steps[i] for i in order), tuple(order)) is None


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("test_id", ["C3", "D1.2.1", "E2"])
def test_longer_searches_stay_valid(test_id: str, seed: int) -> None:
    """More rounds and other seeds: every move kind runs many times, the answer stays valid and no worse."""
    model, goal, best = folder(test_id)
    slow = padded(best)
    better = improve_plan(slow, model, goal, SECONDS, seed=seed, max_rounds=8)
    assert validate(better, model, goal).ok
    assert objective(better) <= objective(slow) and better.makespan == best.makespan


def test_same_seed_same_plan() -> None:
    model, goal, best = folder("B1.2.6")
    slow = padded(best)
    runs = [improve_plan(slow, model, goal, SECONDS, seed=7, max_rounds=ROUNDS) for _ in range(2)]
    assert runs[0].steps == runs[1].steps


def test_an_unreplayable_plan_is_returned_unchanged() -> None:
    """A plan the replay cannot read (here: empty for a goal with steps) comes back as it was."""
    model, goal, best = folder("A1.1")
    empty = Plan([], best.tick, best.encoding, best.planner)
    assert improve_plan(empty, model, goal, SECONDS, max_rounds=ROUNDS) is empty


def test_a_candidate_without_a_verdict_is_never_returned(monkeypatch) -> None:
    """When the checks run out of time on the improved plans, the input plan (validated) stands."""
    import runtime.improve as improve
    import runtime.validate as checks

    model, goal = party()
    asked = []

    def undecided(plan, model, goal, deadline=float("inf")):
        asked.append(deadline)
        return checks.ValidationResult(checks.Verdict.UNDECIDED, "no time")

    monkeypatch.setattr(checks, "validate", undecided)
    assert improve_plan(party_plan(), model, goal, SECONDS, max_rounds=4) is party_plan()
    assert 1 <= len(asked) <= improve.CHECK_TRIES and max(asked) < float("inf")  # bounded checks, a few


def test_the_next_best_plan_stands_when_the_best_gets_no_verdict(monkeypatch) -> None:
    """A check that runs out of time on the best plan leaves the next best, shorter than the input plan
    too, to be checked in its own time."""
    import runtime.validate as checks

    model, goal = party()
    real, asked = checks.validate, []

    def first_undecided(plan, model, goal, deadline=float("inf")):
        asked.append(plan)
        if len(asked) == 1:
            return checks.ValidationResult(checks.Verdict.UNDECIDED, "no time")
        return real(plan, model, goal, deadline)

    monkeypatch.setattr(checks, "validate", first_undecided)
    out = improve_plan(party_plan(), model, goal, SECONDS, max_rounds=ROUNDS)
    assert len(asked) >= 2, "the search found only one shorter plan: nothing to fall back on"
    assert out is asked[1] and asked[0].makespan < out.makespan < party_plan().makespan
    assert real(out, model, goal).ok


def _converged_from(n: int, asked: list):
    """A stand-in for improve.converged that says yes from its n-th question on (and notes each)."""
    def converged(since_gain: float, to_gain: float, patience: float, floor: float = 0.0) -> bool:
        asked.append(patience)
        return len(asked) >= n
    return converged


def test_a_converged_search_restarts_from_its_best_plan(monkeypatch, caplog) -> None:
    """A timed search asks `converged` after each round; yes starts a fresh search from the best plan
    (the party's runs regrouped), which goes on improving until the time is up; the best plan stands."""
    asked: list = []
    monkeypatch.setattr(improve, "converged", _converged_from(3, asked))
    monkeypatch.setattr(improve, "restart", _counting(improve.restart, restarts := []))
    model, goal = party()
    with caplog.at_level(logging.INFO, logger="runtime.improve"):
        better = improve_plan(party_plan(), model, goal, 3.0)
    assert len(restarts) >= 1 and f"({len(restarts)} restarts;" in caplog.text
    assert asked[:3] == [improve.RESTART_PATIENCE] * 3
    assert validate(better, model, goal).ok and better.makespan < party_plan().makespan


def test_a_patient_search_ends_once_a_restart_finds_nothing_shorter(monkeypatch, caplog) -> None:
    """With patience: a converged search restarts; once FRUITLESS searches in a row (each asked after its
    first round) have found nothing shorter, the search ends, long before its time is up. Rounds, not the
    clock, end a search with max_rounds: it never asks and never restarts (reproducible)."""
    asked: list = []
    monkeypatch.setattr(improve, "converged", _converged_from(3, asked))
    monkeypatch.setattr(improve, "restart", _counting(improve.restart, restarts := []))
    model, goal = party()
    with caplog.at_level(logging.INFO, logger="runtime.improve"):
        better = improve_plan(party_plan(), model, goal, SECONDS, patience=1.5)
    n = len(restarts)  # each search after the first is asked after its first round
    assert n >= improve.FRUITLESS - 1 and asked == [1.5] * (3 + n)
    assert f"({n} restarts; the last search: 1 rounds," in caplog.text
    assert validate(better, model, goal).ok and better.makespan < party_plan().makespan
    asked.clear()
    improve_plan(party_plan(), model, goal, SECONDS, max_rounds=2)
    assert asked == [] and len(restarts) == n


def test_every_third_fruitless_restart_goes_back_to_the_input_plan(monkeypatch) -> None:
    """Restarts from the best plan stay in its basin: after FRESH_EVERY fruitless searches in a row the
    next one starts from the input plan's replay, with the best plans so far still to beat."""
    asked: list = []
    restart = improve.restart
    monkeypatch.setattr(improve, "converged", _converged_from(3, asked))
    monkeypatch.setattr(improve, "restart", _counting(restart, calls := []))
    model, goal = party()
    better = improve_plan(party_plan(), model, goal, 3.0)  # about 35 restarts here
    origins = [c[2] for c in calls]
    fresh = [o for o in origins if o is not None]
    assert len(calls) >= 2 * improve.FRESH_EVERY and fresh, "too few restarts to see one from the input"
    assert all(o is fresh[0] for o in fresh) and fresh[0].plan.makespan <= party_plan().makespan
    assert not any(a is not None and b is not None for a, b in itertools.pairwise(origins))  # not in a row
    assert validate(better, model, goal).ok and better.makespan < fresh[0].plan.makespan
    search = calls[-1][0]
    again = restart(search, 7, fresh[0])
    assert [s.start for s in again.current.steps] == [s.start for s in fresh[0].steps]
    assert again.best == search.best and again.best_replay is (search.best_replay or search.current)


def _counting(fn, calls: list):
    def counted(*args, **kwargs):
        calls.append(args)
        return fn(*args, **kwargs)
    return counted


def test_no_time_no_change() -> None:
    """A budget too small for one replay returns the input plan itself."""
    model, goal = party()
    assert improve_plan(party_plan(), model, goal, 0.0) is party_plan()


def test_consolidate_robots_still_merges() -> None:
    """A1.1: a1 then a2 by two robots at unchanged times becomes a one-robot plan (same makespan)."""
    model, goal, best = folder("A1.1")
    first, second = specs_of(best)
    other = next(r for r in sorted(model.world.robots) if r != second.robot)
    moved = replace(second, robot=other, args=tuple((u, m.Const(other) if v.value == second.robot else v)
                                                   for u, v in second.args))
    two = Plan([first, moved], best.tick, best.encoding, best.planner)
    assert validate(two, model, goal).ok and len(two.robots) == 2
    merged = consolidate_robots(two, model, goal)
    assert validate(merged, model, goal).ok
    assert len(merged.robots) == 1 and merged.makespan == two.makespan


# ------------------------------------------------ changing the step set ----
def dearer_b3() -> tuple[m.ProcessModel, m.Goal, Plan, Plan]:
    """B3 (a Choice of three procedures) with a plan taking procedure 1 (20 s; procedure 2 takes 6 s)."""
    model, goal, best = folder("B3")
    robot = sorted(model.world.robots)[0]
    steps = [_step(model, "Arbitrary_Action_1", robot, 0), _step(model, "Arbitrary_Action_2", robot, 100)]
    return model, goal, Plan(steps, best.tick, best.encoding, best.planner), best


def _step(model: m.ProcessModel, name: str, robot: str, start: int) -> PlanStep:
    proc = next(p for p in model.atomic if p.name == name)
    args = ((proc.parameters[0].uri, m.Const(robot)),)
    return PlanStep(start, 100, proc.uri, args, robot=robot)


def test_scopes_name_the_choice_branches_of_the_party() -> None:
    model, goal = party()
    table = scopes_of(model, goal.process)
    pick = next(uri for uri in table if uri.endswith("ServeByArm_pick"))
    branches = [s for s in table[pick] if s.is_branch]
    assert len(branches) == 1 and branches[0].uri.endswith("ServeDrink_choice") and branches[0].branch == 0
    assert sorted(local(u) for u in branches[0].forbid) == ["ServeByArm_hand_over", "ServeByArm_pick"]
    assert all(s.uri != goal.process for scopes in table.values() for s in scopes)  # the goal is no scope


def test_a_take_order_instance_is_one_guest_s_find_and_ask() -> None:
    model, goal = party()
    decoded, _, _ = party_replayed()
    table = scopes_of(model, goal.process)
    k = next(k for k, uri in enumerate(decoded.performs) if uri.endswith("TakeOrder_find"))
    scope = next(s for s in table[decoded.performs[k]] if s.uri.endswith("#TakeOrder"))
    group = instance(decoded, k, scope)
    assert sorted(local(decoded.steps[j].process) for j in group) == ["AskOrder", "FindGuest"]
    guests = {v for j in group for _, v in decoded.steps[j].args if "guest" in str(v.value)}
    assert len(guests) == 1


@pytest.mark.parametrize(("forbidden", "taken"), [
    (["procedure_B3_1_perform1"], ["Arbitrary_Action_3", "Arbitrary_Action_4"]),  # the earliest end next
    (["procedure_B3_1_perform1", "procedure_B3_2_perform1"], ["Arbitrary_Action_5", "Arbitrary_Action_6"]),
])
def test_a_rebuild_without_a_branch_takes_another(forbidden: list[str], taken: list[str]) -> None:
    """The replay's repair, forbidden the Performs of some branches of B3's Choice, completes with another."""
    model, goal, dear, _ = dearer_b3()
    table = scopes_of(model, goal.process)
    forbid = frozenset().union(*(next(s for s in table[uri] if s.is_branch).forbid
                                 for uri in table if uri.rsplit("#", 1)[-1] in forbidden))
    again = Replayer(model, goal, dear).decode([], forbid=forbid)
    assert again is not None and [local(s.process) for s in again.steps] == taken
    assert validate(again.plan, model, goal).ok


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_search_switches_to_the_cheaper_branch(seed: int) -> None:
    model, goal, dear, best = dearer_b3()
    assert validate(dear, model, goal).ok and dear.makespan == 200
    better = improve_plan(dear, model, goal, SECONDS, seed=seed, max_rounds=30)
    assert validate(better, model, goal).ok
    assert better.makespan == best.makespan == 60
    assert {local(s.process) for s in better.steps} == {"Arbitrary_Action_3", "Arbitrary_Action_4"}


def test_branch_switches_are_reproducible() -> None:
    model, goal, dear, _ = dearer_b3()
    runs = [improve_plan(dear, model, goal, SECONDS, seed=3, max_rounds=6) for _ in range(2)]
    assert runs[0].steps == runs[1].steps


def test_rebuilt_party_plans_stay_valid_and_no_worse(monkeypatch, caplog) -> None:
    """A rebuild after every round on the party, however long the rebuilt list: the answer validates."""
    monkeypatch.setattr(improve, "STALL", 0)
    monkeypatch.setattr(improve, "RUIN_EVERY", 1)
    monkeypatch.setattr(improve, "RUIN_SLACK", 10.0)  # walk on from every rebuilt list, however long
    model, goal = party()
    start = party_replayed()[0].plan
    with caplog.at_level(logging.INFO, logger="runtime.improve"):
        better = improve_plan(start, model, goal, SECONDS, seed=5, max_rounds=4)
    assert validate(better, model, goal).ok and objective(better) <= objective(start)
    done = next(r.getMessage() for r in caplog.records if "rebuilds" in r.getMessage())
    assert int(done.split(" moves, ")[1].split(" rebuilds")[0]) >= 1


def test_a_rebuilt_party_guest_is_served_by_arm() -> None:
    """The aries plan serves every guest by tray; ruining the last guest's tray run brings a HandOver."""
    model, goal = party()
    decoded, ids, _ = party_replayed()
    estimator = Estimator(model)  # its own: the rebuild teaches it the new steps
    estimator.learn(decoded, ids, current=True)
    replayer = Replayer(model, goal, party_plan())
    last = max(range(len(decoded.steps)), key=lambda k: decoded.steps[k].end)
    scope = next(s for s in scopes_of(model, goal.process)[decoded.performs[last]] if s.is_branch)
    group = instance(decoded, last, scope)
    assert sorted(local(decoded.steps[k].process) for k in group) == \
        ["Deliver", "DriveTo", "PickUp", "PlaceOnTray"]
    guest = next(v for _, v in decoded.steps[last].args if "guest" in str(v.value))
    fresh = iter(range(1000, 2000))
    rebuilder = Rebuilder(replayer, estimator, Context(model, estimator.preds), lambda: next(fresh))
    ruin = Ruin(frozenset(group), scope.forbid, scope.performs | scope.others)
    draft = rebuilder.rebuild(decoded, ids, ruin)
    assert draft is not None
    again = replayer.decode(list(draft.specs))
    assert again is not None and validate(again.plan, model, goal).ok
    assert any(local(s.process) == "HandOver" and guest in dict(s.args).values() for s in again.steps)


# ------------------------------------------- the estimate and the guided moves ----
@functools.cache
def party_search() -> improve.Search:
    """A search on the replayed party plan, as improve_plan starts it (free estimate, guided moves)."""
    model, goal = party()
    decoded, _, _ = party_replayed()
    replayer = Replayer(model, goal, party_plan())
    return improve.Search(replayer, Estimator(model, goal.process, free=True), random.Random(0), decoded,
                          [party_plan()])


def test_sorting_by_estimated_start_keeps_every_estimated_time() -> None:
    """The free estimate keeps list order only where steps share a robot, a fact or an order."""
    search = party_search()
    draft = search.draft
    for name in ["relocate", "reverse", "shift"] * 5:
        moved_draft = create_move(name)(draft, search.context, random.Random(len(name)))
        slots = search.estimator.schedule(moved_draft.specs, moved_draft.ids) if moved_draft else None
        if slots is None:
            continue
        ordered = by_start(moved_draft.with_slots(slots))
        again = search.estimator.schedule(ordered.specs, ordered.ids)
        assert again == list(ordered.slots)
        assert [t for t, _ in again] == sorted(t for t, _ in again)


def test_the_free_estimate_matches_the_replay_of_its_sorted_list() -> None:
    """Compaction: the replay of the list sorted by free estimate is no longer than the estimate promised."""
    search = party_search()
    model, goal = party()
    ordered = by_start(search.draft)
    again = search.replayer.decode(list(ordered.specs))
    assert again is not None and validate(again.plan, model, goal).ok
    assert again.plan.makespan <= search.score[0] <= party_replayed()[0].plan.makespan


def test_cleaning_up_waits_for_every_detection() -> None:
    """A barrier: the interpreter names the last DetectDrink only, the estimate learns them all."""
    model, goal = party()
    decoded, ids, _ = party_replayed()
    estimator = Estimator(model, goal.process, free=True)
    estimator.learn(decoded, ids, current=True)
    detects = {ids[k] for k, s in enumerate(decoded.steps) if local(s.process) == "DetectDrink"}
    cleanups = [ids[k] for k, uri in enumerate(decoded.performs) if uri.endswith("CleanupDrink_pick")]
    assert len(detects) >= 2 and cleanups
    assert all(detects <= estimator.preds(sid) for sid in cleanups)
    serves = [ids[k] for k, uri in enumerate(decoded.performs) if uri.endswith("ServeByTray_pick")]
    assert serves and all(not detects & estimator.preds(sid) for sid in serves)  # no barrier there


def test_an_added_predecessor_refuses_the_old_order() -> None:
    decoded, ids, _ = party_replayed()
    model, goal = party()
    estimator = Estimator(model, goal.process, free=True)
    estimator.learn(decoded, ids, current=True)
    specs = tuple(decoded.steps)
    assert estimator.schedule(specs, tuple(ids)) is not None
    estimator.add_preds(ids[0], {ids[-1]})  # the first step must now follow the last
    assert estimator.schedule(specs, tuple(ids)) is None


def test_shift_hands_a_robot_variable_to_another_robot() -> None:
    search = party_search()
    draft = search.draft
    before = {sid: s.robot for sid, s in zip(draft.ids, draft.specs, strict=True)}
    shifted = [new for seed in range(12) if (new := shift(draft, search.context, random.Random(seed)))]
    assert shifted
    for new in shifted:
        assert sorted(new.ids) == sorted(draft.ids)  # the same steps
        robots = {s.robot for sid, s in zip(new.ids, new.specs, strict=True) if s.robot != before[sid]}
        assert len(robots) == 1  # all given to one robot
        assert search.estimator.schedule(new.specs, new.ids) == list(new.slots)  # placed on the estimate


def test_reverse_keeps_the_other_robots_places() -> None:
    search = party_search()
    draft = search.draft
    for seed in range(10):
        new = reverse(draft, search.context, random.Random(seed))
        assert new is not None and sorted(new.ids) == sorted(draft.ids)
        changed = [k for k in range(len(draft.ids)) if new.ids[k] != draft.ids[k]]
        assert len({draft.specs[k].robot for k in changed}) <= 1
        assert all(new.specs[k].robot == draft.specs[k].robot for k in changed)


def test_unknown_move_names_the_known_ones() -> None:
    with pytest.raises(ValueError, match="relocate"):
        create_move("teleport")
