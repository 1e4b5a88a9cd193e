"""The seed's method as a baseline peer: plans the validator accepts, the catalogue's answers, limits."""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import pytest
from catalogue_checks import check_plan

from compiler import model as m
from compiler.generate import create_family
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime.baseline import BaselineResult, execution_size, objective, plan_model, step_limit
from runtime.baseline_prune import Pruner, live_configs
from runtime.plan import PlanStep
from runtime.program import initial_program, progress
from runtime.validate import validate

ROOT = Path(__file__).resolve().parent.parent
CATALOGUE = ROOT / "domains" / "catalogue"
CARRIER = Path(__file__).parent / "data" / "baseline" / "carrier"
NS = "http://owlsplan.org/tests/baseline/carrier#"
CP = "http://owlsplan.org/domains/cocktail_party#"
OP_AT = "http://owlsplan.org/vocab#at"
TIMEOUT = 60.0  # a loaded machine is slow, not wrong; these searches take well under a second


@functools.cache
def folder(test_id: str) -> tuple[m.ProcessModel, m.Goal, dict[str, Any]]:
    """Model, default goal and expected.json of a catalogue folder."""
    model = load([CATALOGUE / test_id])
    expected = json.loads((CATALOGUE / test_id / "expected.json").read_text(encoding="utf-8"))
    return model, resolve_goal(model, None, ()), expected


# constructs, shared variables, identical branches, hardware conflicts, travel, capabilities, loops
SOLVED = ["A1.1", "A1.3", "A1.4", "A1.5", "A1.6.2", "A1.7", "A1.8", "B1.2.2", "B1.2.3", "B1.2.6",
          "B3", "C1.1", "C3", "D1.1", "D1.2.1", "D2", "E2"]


@pytest.mark.parametrize("test_id", SOLVED)
def test_catalogue_plan_is_valid_and_as_expected(test_id: str) -> None:
    """A valid plan; every expected.json key holds strictly (the baseline reaches these optima)."""
    model, goal, expected = folder(test_id)
    result = plan_model(model, goal, timeout=TIMEOUT)
    assert result.status == "solved" and result.plan is not None
    assert result.plan.planner == "baseline"
    assert validate(result.plan, model, goal).ok
    assert check_plan(expected, result.plan, model, optimal=True) == []
    assert 1 <= result.plans_found <= 100


@pytest.mark.parametrize("test_id", ["C1.2", "C2.2", "D1.3"])
def test_unsolvable_catalogue_folders_are_no_plan(test_id: str) -> None:
    model, goal, expected = folder(test_id)
    assert not expected["solvable"]
    result = plan_model(model, goal, timeout=TIMEOUT)
    assert (result.status, result.plan, result.plans_found, result.timed_out) == ("no-plan", None, 0, False)


WITH_STEPS = ["A1.1", "A1.2", "A1.6.1", "A1.7", "A1.8", "A2.3", "B1.1", "B1.2.4", "B3", "C3", "D2", "E2"]


@pytest.mark.parametrize("test_id", WITH_STEPS)
def test_execution_size_counts_the_expected_steps(test_id: str) -> None:
    """The depth bound's base: one pass of the goal program has as many steps as expected.json says."""
    model, goal, expected = folder(test_id)
    size = execution_size(model, m.Perform(goal.process, process=goal.process))
    assert size == sum(expected["steps"].values())
    assert step_limit(model, goal) == 2 * size + 10


@pytest.mark.parametrize("limit", [1, 3, 7])
def test_respects_max_plans(limit: int) -> None:
    """B1.2.1 has dozens of executions; the search stops after `limit` complete ones."""
    model, goal, _ = folder("B1.2.1")
    result = plan_model(model, goal, timeout=TIMEOUT, max_plans=limit)
    assert result.plans_found == limit
    assert result.status == "solved" and not result.timed_out


def test_more_plans_never_cost_more() -> None:
    """The kept plan is the cheapest seen: enumerating further can only improve it."""
    model, goal, _ = folder("B1.2.1")
    few, many = (plan_model(model, goal, timeout=TIMEOUT, max_plans=n) for n in (1, 100))
    assert objective(many.plan) <= objective(few.plan)
    assert many.plans_found > few.plans_found


def test_timeout_without_a_plan() -> None:
    model, goal, _ = folder("B2.4")
    result = plan_model(model, goal, timeout=0.0)
    assert (result.status, result.plan, result.timed_out) == ("timeout", None, True)


def test_result_invariants() -> None:
    with pytest.raises(ValueError, match="status"):
        BaselineResult("optimal", None, 0, 0.0)
    with pytest.raises(ValueError, match="solved"):
        BaselineResult("solved", None, 0, 0.0)


def test_prune_drops_a_robot_committed_to_a_step_it_cannot_do() -> None:
    """Look by AMIGO binds the shared robot; Carry then needs AMIGO's tray, which it lacks."""
    model = load([CARRIER])
    goal = resolve_goal(model, None, ())
    start = initial_program(model, goal)

    def look_by(robot: str):
        step = PlanStep(0, 20, NS + "Look", ((NS + "Look_robot", m.Const(NS + robot)),), NS + robot)
        return live_configs(progress(start, [step]))

    assert look_by("AMIGO").configs == ()
    assert look_by("PICO").configs
    result = plan_model(model, goal, timeout=TIMEOUT)
    assert {s.robot for s in result.plan.steps} == {NS + "PICO"}


def test_prune_drops_a_perform_whose_static_facts_fail(tmp_path: Path) -> None:
    """Deliver needs ofKind(drink, kind), which no step changes: a juice can is no cola."""
    model = load(create_family("party").write(tmp_path, 0, robots=2, guests=1))
    pruner = Pruner(model)
    assert CP + "ofKind" in pruner.statics and m.FINISHED not in pruner.statics
    assert not {CP + "holding", CP + "onTray", OP_AT} & pruner.statics

    def deliver(drink: str) -> m.Perform:
        args = ((CP + "Deliver_drink", m.Const(CP + drink)), (CP + "Deliver_kind", m.Const(CP + "cola")))
        return m.Perform(CP + "test_deliver", process=CP + "Deliver", args=args)

    assert pruner.dead(deliver("drink_2"), {})  # the second can is juice
    assert not pruner.dead(deliver("drink_1"), {})


@pytest.mark.parametrize(("family", "params"), [
    ("nested", {"depth": 3, "branching": 2, "robots": 2}),
    ("fleet", {"robots": 3, "locations": 3, "tasks": 4}),
    ("party", {"robots": 2, "guests": 1}),
])
def test_generated_instances(tmp_path: Path, family: str, params: dict[str, int]) -> None:
    """Generated instances: a valid plan (a few plans suffice to keep the test fast)."""
    model = load(create_family(family).write(tmp_path, 3, **params))
    goal = resolve_goal(model, None, ())
    result = plan_model(model, goal, timeout=TIMEOUT, max_plans=3)
    assert result.status == "solved"
    assert validate(result.plan, model, goal).ok
