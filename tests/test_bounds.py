"""Makespan lower bound and cheap no-plan checks, on models built in Python and the catalogue."""

import json
from pathlib import Path

import pytest
from builders import EX, action, default_world, perform, sequence_of_two, single_model

from compiler import model as m
from runtime.bounds import lower_bound
from runtime.feasibility import no_plan_reason


def test_sequence_bound_is_the_sum_of_fixed_durations() -> None:
    model, goal = sequence_of_two()
    bound = lower_bound(model, goal)
    assert (bound.ticks, bound.chain, bound.work) == (200, 200, 100)


def test_work_bound_shares_work_among_robots() -> None:
    acts = [action("A1"), action("A2", 5)]
    body = lambda a: m.SplitJoin(EX + "sj", (perform(a[0], "p1"), perform(a[1], "p2"), perform(a[0], "p3")))  # noqa: E731
    model, goal = single_model(body, acts, robots=1)
    assert lower_bound(model, goal).ticks == 250  # one robot does all 25 s
    model, goal = single_model(body, acts, robots=2)
    assert lower_bound(model, goal).ticks == 125  # ceil(250 / 2) beats the 100-tick chain


def test_travel_from_start_bounds_a_driving_step() -> None:
    go = action("Go", 2, requires=("Base",), travel=True)
    model, goal = single_model(lambda a: perform(a[0], "p1", to=m.Const(EX + "far")), [go])
    assert lower_bound(model, goal).ticks == 40 + 20  # 4 m at 1 m/s, then 2 s


def test_choice_takes_the_cheaper_branch_and_split_successors_do_not_wait() -> None:
    acts = [action("Long", 30), action("Short", 5), action("After", 1)]
    choice = lambda a: m.Choice(EX + "c", (perform(a[0], "p1"), perform(a[1], "p2")))  # noqa: E731
    model, goal = single_model(choice, acts)
    assert lower_bound(model, goal).chain == 50
    split_then = lambda a: m.Sequence(EX + "s", (m.Split(EX + "sp", (perform(a[0], "p1"),)), perform(a[2], "p3")))  # noqa: E731,E501
    model, goal = single_model(split_then, acts)
    assert lower_bound(model, goal).chain == 300  # the Split child, not 300 + 10


@pytest.mark.parametrize(
    "robots, requires, reason",
    [
        (0, (), "no robots in the world"),
        (1, ("Tray",), "no robot has capability Tray needed by Pick"),
        (2, ("Tray",), ""),
        (2, ("Arm", "Tray"), "no robot has capabilities Arm and Tray needed by Pick"),
    ],
)
def test_no_plan_reasons(robots: int, requires: tuple, reason: str) -> None:
    model, goal = single_model(lambda a: perform(a[0], "p1"), [action("Pick", requires=requires)], robots)
    assert no_plan_reason(model, goal) == reason


def test_a_bound_robot_missing_from_the_world_is_named() -> None:
    proc = action("AskOrder")
    model, goal = single_model(lambda a: perform(a[0], "p1", robot=m.Const(EX + "PICO")), [proc], robots=1)
    assert no_plan_reason(model, goal) == "robot PICO needed by AskOrder is not in the world"


def test_choice_with_one_feasible_branch_needs_search() -> None:
    acts = [action("Pick", requires=("Tray",)), action("Wave")]
    body = lambda a: m.Choice(EX + "c", (perform(a[0], "p1"), perform(a[1], "p2")))  # noqa: E731
    model, goal = single_model(body, acts, 1)
    assert no_plan_reason(model, goal) == ""


def test_missing_object_class_is_named() -> None:
    proc = action("TakeOrder")
    where = m.Parameter(EX + "TakeOrder_at", "at", EX + "OrderLocation", m.Role.INPUT)
    proc = m.AtomicProcess(proc.uri, proc.name, proc.parameters + (where,), agent=proc.agent)
    model, goal = single_model(lambda a: perform(a[0], "p1"), [proc])
    assert no_plan_reason(model, goal) == "no object of class OrderLocation needed by TakeOrder"
    model.world = default_world()
    bar = m.Location(EX + "bar", "bar", frozenset({EX + "OrderLocation"}), (1, 1))
    model.world.locations[bar.uri] = bar
    assert no_plan_reason(model, goal) == ""


CATALOGUE = Path(__file__).resolve().parent.parent / "domains" / "catalogue"
KNOWN_OPTIMA = {p.name: json.loads((p / "expected.json").read_text()) for p in sorted(CATALOGUE.iterdir())
                if (p / "expected.json").exists()
                and json.loads((p / "expected.json").read_text()).get("makespan_s") is not None}


@pytest.mark.parametrize("folder", sorted(KNOWN_OPTIMA))
def test_bound_never_exceeds_the_seed_optimum(folder: str) -> None:
    from compiler.load import load
    from compiler.pipeline import resolve_goal

    expected = KNOWN_OPTIMA[folder]
    model = load([CATALOGUE / folder])
    bound = lower_bound(model, resolve_goal(model, expected["goal"]))
    assert bound.ticks * model.world.tick <= expected["makespan_s"] + 1e-9
