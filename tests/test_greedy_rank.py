"""The constructive planner's priority rules (runtime.greedy_rank): valid plans; each cost does its job."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import pytest
from builders import EX, action, location, perform, single_model
from party_model import CP, party

from compiler import model as m
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime.greedy import construct, know
from runtime.greedy_rank import ORDER, RULES, Look
from runtime.greedy_rank_load import loads, loads_of
from runtime.greedy_rank_tail import tails_of
from runtime.greedy_steps import options
from runtime.greedy_timeline import GrowingTimeline
from runtime.plan import Plan
from runtime.program import initial_program
from runtime.validate import validate

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 60.0  # a loaded machine is slow, not wrong
BALANCING = ["balance", "balance-open", "balance-tail", "balance-free", "balance-near"]


@functools.cache
def hospital() -> tuple[m.ProcessModel, m.Goal]:
    model = load([ROOT / "domains" / "hospital"])
    return model, resolve_goal(model, None)


@functools.cache
def party_plan(rule: str) -> Plan:
    """The default party's plan under one rule alone (unvalidated: the test validates)."""
    model, goal = party()
    plan = construct(model, goal, timeout=TIMEOUT, budget=0.0, passes=((rule, True),), check=False)
    assert plan is not None
    return plan


@pytest.mark.parametrize("rule", ["balance", "balance-open"])
def test_balancing_rules_plan_the_party_validly(rule: str) -> None:
    model, goal = party()
    assert validate(party_plan(rule), model, goal).ok


def test_balance_beats_the_old_first_rule_on_the_party() -> None:
    """The party's bound is 112 s; 'end-shared' (the first rule before) gives 209.8 s, 'balance' ~156 s."""
    assert party_plan("balance").makespan < 1700
    assert party_plan("balance").makespan < party_plan("end-shared").makespan


@pytest.mark.parametrize("rule", BALANCING)
def test_balancing_rules_plan_the_hospital_validly(rule: str) -> None:
    model, goal = hospital()
    plan = construct(model, goal, timeout=TIMEOUT, budget=0.0, passes=((rule, True),), check=False)
    assert plan is not None and validate(plan, model, goal).ok


def _split_join(*performs: m.Perform) -> m.SplitJoin:
    return m.SplitJoin(EX + "all", performs)


def _plan(model: m.ProcessModel, goal: m.Goal, rule: str) -> Plan:
    plan = construct(model, goal, timeout=TIMEOUT, budget=0.0, passes=((rule, True),))
    assert plan is not None
    return plan


def test_spare_leaves_shared_work_to_the_robot_without_scarce_work() -> None:
    """Only AMIGO picks; either robot looks (each step takes the robot's base, so one at a time).

    Sorting by end alone lets AMIGO (the first robot) look too.
    """
    pick, look = action("Pick", 10.0, ("Arm", "Base")), action("Look", 5.0, ("Kinect", "Base"))
    model, goal = single_model(
        lambda a: _split_join(perform(a[0], "pick1"), perform(a[1], "look"), perform(a[0], "pick2")),
        [pick, look])
    assert _plan(model, goal, "end-any").makespan == 250  # AMIGO looks, then picks twice
    plan = _plan(model, goal, "balance")
    assert plan.makespan == 200
    assert [s.robot for s in plan.steps if s.process == look.uri] == [EX + "PICO"]


def test_idle_keeps_the_scarce_robot_from_being_pushed_later() -> None:
    """PICO's two short steps in sequence; AMIGO's long one. Taking PICO's second step first raises the
    start floor past AMIGO's earliest start (steps are placed in nondecreasing start order)."""
    tray, arm = action("Carry", 1.0, ("Tray", "Base")), action("Lift", 5.0, ("Arm", "Base"))
    model, goal = single_model(
        lambda a: _split_join(m.Sequence(EX + "seq", (perform(a[0], "c1"), perform(a[0], "c2"))),
                              perform(a[1], "lift")),
        [tray, arm])
    assert _plan(model, goal, "end-any").makespan == 60  # AMIGO starts only at 1 s
    assert _plan(model, goal, "balance").makespan == 50


def _guest(i: int, where: str, find: m.AtomicProcess, ask: m.AtomicProcess,
           then: m.AtomicProcess) -> m.Sequence:
    """Guest i: one robot drives to `where` to find them and asks; then `then`, by any robot."""
    who = m.Var(f"{EX}who{i}", find.parameters[0].type)
    steps = (perform(find, f"find{i}", robot=who, to=m.Const(EX + where)),
             perform(ask, f"ask{i}", robot=who), perform(then, f"{then.name.lower()}{i}"))
    return m.Sequence(EX + f"guest{i}", steps)


def test_opening_finishes_a_begun_part_before_the_next() -> None:
    """AMIGO finds (driving) and asks twice, each pair on one robot; PICO serves after each ask.

    The follow-up work counts the sunk Find against the Ask, and the second guest stands
    0.5 m from the first (less than the mean drive): 'balance' finds both first, so the
    first order is out at 25.5 s, not 15 s, and the plan takes 45.5 s, not 37.5 s.
    """
    find, ask = action("Find", 10.0, ("Arm", "Base"), travel=True), action("Ask", 2.0, ("Arm", "Base"))
    serve = action("Serve", 10.0, ("Tray", "Base"))

    guests = _split_join(_guest(1, "near", find, ask, serve), _guest(2, "next", find, ask, serve))
    model, goal = single_model(lambda a: guests, [find, ask, serve])
    nearby = location("next", 3.5, 0)
    model.world.locations[nearby.uri] = nearby
    assert _plan(model, goal, "balance").makespan == 455
    assert _plan(model, goal, "balance-open").makespan == 375


def test_free_spare_lets_the_scarce_robot_ask_the_guest_it_found() -> None:
    """Either robot finds (2 s plus the drive) and asks (20 s); the finder asks; only AMIGO picks after.

    'balance' charges AMIGO's Ask as work PICO could do, though no robot but the finder may ask:
    AMIGO picks for PICO's guest first and asks its own guest only at 35 s (plan 65 s);
    'balance-free' asks at 6 s, right after finding (plan 46 s).
    """
    find, ask = action("Find", 2.0, ("Kinect", "Base"), travel=True), action("Ask", 20.0, ("Kinect", "Base"))
    pick = action("Pick", 10.0, ("Arm", "Base"))

    guests = _split_join(_guest(1, "near", find, ask, pick), _guest(2, "far", find, ask, pick))
    model, goal = single_model(lambda a: guests, [find, ask, pick])
    asks = {r: [(s.robot, s.start) for s in _plan(model, goal, r).steps if s.process == ask.uri]
            for r in ("balance", "balance-free")}
    assert _plan(model, goal, "balance").makespan == 650 and (EX + "AMIGO", 350) in asks["balance"]
    assert _plan(model, goal, "balance-free").makespan == 460 and (EX + "AMIGO", 60) in asks["balance-free"]


def test_tail_starts_the_step_with_work_behind_it_first() -> None:
    """AMIGO alone can do Early and Later; PICO's Carry must follow Later. Later first: 15 s, else 20 s."""
    early, later = action("Early", 5.0, ("Arm", "Base")), action("Later", 5.0, ("Arm", "Base"))
    carry = action("Carry", 10.0, ("Tray", "Base"))
    model, goal = single_model(
        lambda a: _split_join(m.Sequence(EX + "seq", (perform(a[1], "later"), perform(a[2], "carry"))),
                              perform(a[0], "early")),
        [early, later, carry])
    assert tails_of(model)[EX + "later"] == 100 and tails_of(model)[EX + "early"] == 0
    assert _plan(model, goal, "balance").makespan == 200  # the tie goes to Early by name
    assert _plan(model, goal, "balance-tail").makespan == 150


def test_party_tails_follow_the_program() -> None:
    """An order has the guest's serving behind it, finding the guest the order too; disposing has nothing."""
    model, _ = party()
    t = tails_of(model)
    assert t[CP + "CleanupDrink_dispose"] == 0 < t[CP + "TakeOrder_ask"] < t[CP + "TakeOrder_find"]
    assert t[CP + "CleanupDrink_pick"] > 0


def test_loads_spare_the_party_arm_robot_from_orders_not_from_picking() -> None:
    model, _ = party()
    shares = loads_of(model)
    assert shares.spared(CP + "AMIGO", CP + "FindGuest") and not shares.spared(CP + "PICO", CP + "FindGuest")
    assert not shares.spared(CP + "AMIGO", CP + "PickUp")
    assert shares.weight(CP + "AMIGO") == 1.0 > shares.weight(CP + "PICO")
    assert loads_of(model) is shares and loads(model) == shares  # computed once per model


@pytest.mark.parametrize(("pico_at", "drives"), [("far", {"AMIGO": 40, "PICO": 0}),
                                                 ("near", {"AMIGO": 40, "PICO": 50}),
                                                 ("start", {"AMIGO": 40, "PICO": 40})])
def test_excess_is_the_drive_beyond_the_nearest_robots(pico_at: str, drives: dict[str, int]) -> None:
    """One Look at `far` (4 m from `start`, 5 m from `near`), either robot: 'balance-near' charges each
    option the ticks it drives beyond the shortest drive offered for the Look."""
    look = action("Look", 5.0, ("Kinect", "Base"), travel=True)
    model, goal = single_model(lambda a: perform(a[0], "look", to=m.Const(EX + "far")), [look])
    pico = model.world.robots[EX + "PICO"]
    model.world.robots[pico.uri] = dataclasses.replace(pico, location=EX + pico_at)
    known, timeline = know(model), GrowingTimeline(model, ())
    found = options(initial_program(model, goal), (), timeline, known.grounder)
    seen = Look(model, timeline, found, known.statics, known.deadends.musts)
    assert {o.step.robot.removeprefix(EX): seen.drive(o) for o in found} == drives
    nearest = min(drives.values())
    assert {o.step.robot.removeprefix(EX): seen.excess(o) for o in found} == {
        r: d - nearest for r, d in drives.items()}


def test_near_differs_from_balance_only_by_the_drive_charge() -> None:
    """On the default party the drive charge flips no choice: 'balance-near' makes 'balance''s plan."""
    assert party_plan("balance-near").steps == party_plan("balance").steps


def test_every_balancing_rule_is_registered_and_ordered() -> None:
    assert all(RULES[name][0] == name for name in BALANCING)
    assert ORDER[0] == ("balance-near", True) and all(name in RULES for name, _ in ORDER)
    assert {name for name, _ in ORDER} >= set(BALANCING) - {"balance"}
    assert any(not strict for _, strict in ORDER)
