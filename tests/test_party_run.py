"""The cocktail party end to end in the memory world: residual, plan, dispatch, replan on every result.

A reduced party (tests/data/party_small: two guests, two empties, the default
lab and robots) keeps each aries call short. Guest 2 asks for water while
every order is planned as cola, so the run must also replan on an observed
output. The readings the residual picks must never be dead ends (a PickUp of
an empty read as a guest's drink, a HandOver read as "already held" that
strands the PickUp which fetched the can): the full party failed so.
"""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from compiler import model as m
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime.execution import MemoryWorld
from runtime.executive import Executive
from runtime.journal import RunStatus, RunSummary
from runtime.plan import Plan
from runtime.residual import as_executed, residual
from runtime.validate import validate

ROOT = Path(__file__).resolve().parents[1]
SMALL = [ROOT / "tests" / "data" / "party_small", ROOT / "domains" / "cocktail_party"]
CP = "http://owlsplan.org/domains/cocktail_party#"
ORDERS = {"guest_1": "cola", "guest_2": "water"}

pytestmark = pytest.mark.slow


@functools.cache
def party() -> tuple[m.ProcessModel, m.Goal]:
    model = load(SMALL)
    return model, resolve_goal(model, None)


@functools.cache
def run() -> tuple[Executive, RunSummary]:
    """One run of the reduced party (shared by the tests: each replan is an aries call)."""
    model, goal = party()
    outcomes = {CP + g: {CP + "AskOrder_order": m.Const(CP + kind)} for g, kind in ORDERS.items()}
    ex = Executive(model, goal, MemoryWorld(model, outcomes=outcomes), planner="aries", timeout=30.0)
    return ex, ex.run()


def local(x: object) -> str:
    return str(getattr(x, "value", x)).rsplit("#", 1)[-1]


def executed(name: str) -> list[dict[str, str]]:
    """The succeeded steps of process `name`, arguments by parameter suffix (drink, guest, ...)."""
    ex, _ = run()
    return [{local(u).split("_", 1)[1]: local(v) for u, v in as_executed(r).args}
            for r in ex.results if r.ok and local(r.step.process) == name]


def test_the_reduced_party_completes() -> None:
    ex, summary = run()
    assert summary.status is RunStatus.DONE, summary.reason
    assert summary.failed == summary.refused == 0
    assert summary.replans >= len(ex.results) // 2  # replanned as it went, not one plan run blind


def test_every_guest_gets_a_drink_of_the_kind_asked_for() -> None:
    model, _ = party()
    kinds = {c: local(f.args[1]) for f in model.world.facts if local(f.predicate) == "ofKind"
             for c in [local(f.args[0])]}
    served = {s["guest"]: kinds[s["drink"]] for s in executed("HandOver") + executed("Deliver")}
    assert served == ORDERS
    assert {s["guest"]: s["order"] for s in executed("AskOrder")} == ORDERS


def test_both_empties_are_found_and_disposed() -> None:
    assert sorted(s["drink"] for s in executed("DetectDrink")) == ["empty_1", "empty_2"]
    assert sorted(s["drink"] for s in executed("Dispose")) == ["empty_1", "empty_2"]


def test_the_executed_history_is_a_legal_complete_execution() -> None:
    ex, _ = run()
    model, goal = party()
    steps = [as_executed(r) for r in ex.results if r.ok]  # observed orders in place of the planned
    assert validate(Plan(steps, tick=model.world.tick), model, goal).ok
    assert residual(model, goal, ex.results, max(s.end for s in steps)).done
