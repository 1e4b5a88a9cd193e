"""Regrouping: runs swap parts where that cuts travel; the same robots do the same work; it replays."""

from __future__ import annotations

from party_model import party, party_plan

from runtime.improve_regroup import Regrouper, _travel, parts_of
from runtime.improve_replay import Replayer, specs_of
from runtime.program import local
from runtime.validate import validate

SERVE = "ServeGuest_serve"


def _replayed():
    model, goal = party()
    return model, goal, Replayer(model, goal, party_plan()).decode(specs_of(party_plan()))


def _served(steps) -> dict[str, str]:
    """Drink -> guest of each Deliver."""
    delivers = (s for s in steps if local(s.process) == "Deliver")
    args = [{local(u): local(str(v.value)) for u, v in s.args} for s in delivers]
    return {a["Deliver_drink"]: a["Deliver_guest"] for a in args}


def test_guests_1_and_4_swap_their_drinks_on_the_party_plan() -> None:
    """aries's party plan has PICO take cola_3 to guest 1 first and cola_4 to guest 4 later; guest 4
    sits nearer the fridge, so the swap sends cola_3 to guest 4 and cola_4 to guest 1 (travel 1524 ->
    1481 ticks). Only the two serve parts move runs; no step changes robot, place, start or process."""
    model, goal, replay = _replayed()
    new = Regrouper(model, replay).regrouped()
    assert new is not None
    before = {"cola_1": "guest_2", "cola_2": "guest_3", "cola_3": "guest_1", "cola_4": "guest_4"}
    assert _served(replay.steps) == before
    assert _served(new) == {**before, "cola_3": "guest_4", "cola_4": "guest_1"}
    assert _travel(model, replay.steps) == 1524 and _travel(model, new) == 1481
    moved = [(a, b) for a, b in zip(replay.steps, new, strict=True) if a != b]
    assert {local(a.path[0]) for a, _ in moved} == {"CocktailParty_guest_1", "CocktailParty_guest_4"}
    assert all(a.path[1:] == b.path[1:] and local(a.path[1]) == SERVE for a, b in moved)
    for a, b in zip(replay.steps, new, strict=True):
        assert (a.process, a.robot, a.start, a.duration) == (b.process, b.robot, b.start, b.duration)
    after = Replayer(model, goal, party_plan()).decode(new)
    assert after is not None and validate(after.plan, model, goal).ok
    assert after.plan.makespan < replay.plan.makespan  # 2885 -> 2742 ticks


def test_a_regrouped_plan_has_no_swap_left() -> None:
    model, goal, replay = _replayed()
    after = Replayer(model, goal, party_plan()).decode(Regrouper(model, replay).regrouped())
    assert Regrouper(model, after).regrouped() is None


def test_parts_are_the_performs_below_each_run() -> None:
    """Each guest's run has two parts (take the order, serve it); finding empties is one run's parts."""
    _, _, replay = _replayed()
    parts = parts_of(replay.steps)
    guests = {run for run, part in parts if local(part) == SERVE}
    assert {local(r) for r in guests} == {f"CocktailParty_guest_{n}" for n in range(1, 5)}
    assert {local(part) for run, part in parts if run in guests} == {"ServeGuest_take", SERVE}


def test_no_part_moves_into_a_run_before_its_order_is_taken() -> None:
    """A serve part swaps only into a run whose order is in before the part's first step starts."""
    model, _, replay = _replayed()
    g = Regrouper(model, replay)
    serves = [ks for kind, ks in g.parts if local(kind) == SERVE]
    steps, seen = list(replay.steps), set()
    for a in serves:
        for b in serves:
            run_b = steps[b[0]].path[0]
            if a is b:
                continue
            taken = max(s.end for s in steps if s.path[0] == run_b and local(s.path[1]) != SERVE)
            seen.add(g._in_time(steps, a, run_b, b))
            assert g._in_time(steps, a, run_b, b) == (taken <= min(steps[k].start for k in a))
    assert seen == {True, False}  # the plan has pairs of both kinds
