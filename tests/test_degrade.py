"""Degraded goals (runtime.degrade): what of a remaining program the working robots can still do.

The cocktail party with AMIGO (its only arm robot) broken, at the start and
after AMIGO found a guest; builder models for the construct rules (Choice,
Sequence, Split-Join, loops). No planner runs here: the executive tests plan
degraded goals.
"""

from __future__ import annotations

import pytest
from builders import EX, action, perform, single_model
from party_model import CP, party, performed

from compiler import model as m
from compiler.pipeline import resolve_goal
from runtime.degrade import degrade, left_wording, named, outline
from runtime.plan import PlanStep
from runtime.residual import residual

AMIGO = CP + "AMIGO"
ARM_SERVE = "no robot left with capability Arm needed by ServeDrink"
ARM_CLEAN = "no robot left with capability Arm needed by CleanupDrink"



def test_party_without_its_arm_robot_keeps_orders_and_the_search_for_empties() -> None:
    model, goal = party()
    part = degrade(residual(model, goal, []), {AMIGO})
    assert part.reasons == (ARM_SERVE, ARM_CLEAN)
    assert sorted(performed(part.residual.remaining)) == ["FindEmptyDrinks"] + ["TakeOrder"] * 4
    assert not part.residual.done
    assert part.outline.startswith("Split-Join[TakeOrder(guest_1, order_1)")


def test_a_robot_bound_by_an_executed_step_is_not_rebound_and_named() -> None:
    model, goal = party()
    find = PlanStep(0, 100, CP + "FindGuest", ((CP + "FindGuest_robot", m.Const(AMIGO)),
                                               (CP + "FindGuest_guest", m.Const(CP + "guest_1")),
                                               (CP + "FindGuest_location", m.Const(CP + "order_1"))), AMIGO)
    part = degrade(residual(model, goal, [find], 100), {AMIGO})
    assert part.reasons == ("robot AMIGO needed by AskOrder broke down", ARM_SERVE, ARM_CLEAN)
    assert performed(part.residual.remaining).count("TakeOrder") == 3  # guest_1's order is lost with AMIGO


def test_nothing_broken_keeps_the_program() -> None:
    model, goal = party()
    res = residual(model, goal, [])
    part = degrade(res, set())
    assert part.reasons == () and part.residual.remaining == res.remaining


def test_nothing_feasible_left_is_done_with_the_reason() -> None:
    model, _ = party()
    goal = resolve_goal(model, "CleanupDrink", ("CleanupDrink_drink=empty_1",))
    part = degrade(residual(model, goal, []), {AMIGO})
    assert part.residual.done and part.residual.remaining is None
    assert part.reasons == (ARM_CLEAN,)


# ------------------------------------------------------ construct rules ---
ARM, CAM = action("arm", requires=("Arm",)), action("cam", requires=("Camera",))
TRAY = action("tray", requires=("Tray",))
BUILDERS = {
    "sequence stops at the first dropped step":
        (lambda a: m.Sequence(EX + "s", (perform(a[1], "c1"), perform(a[0], "a"), perform(a[1], "c2"))),
         ["cam"]),
    "split-join keeps the feasible branches":
        (lambda a: m.SplitJoin(EX + "j", (perform(a[1], "c1"), perform(a[0], "a"), perform(a[2], "t"))),
         ["cam", "tray"]),
    "choice keeps the alternatives that can run whole":
        (lambda a: m.SplitJoin(EX + "j", (m.Choice(EX + "c", (
            m.Sequence(EX + "s", (perform(a[1], "c1"), perform(a[0], "a"))), perform(a[2], "t"))),
            perform(a[0], "a2"))), ["tray"]),
    "a loop whose body needs the arm is dropped":
        (lambda a: m.SplitJoin(EX + "j", (perform(a[2], "t"), perform(a[0], "a2"),
                                          m.RepeatWhile(EX + "w", m.TRUE, perform(a[0], "a")))), ["tray"]),
}


@pytest.mark.parametrize("case", BUILDERS)
def test_construct_rules(case: str) -> None:
    body_of, kept = BUILDERS[case]
    model, goal = single_model(body_of, [ARM, CAM, TRAY])
    part = degrade(residual(model, goal, []), {EX + "AMIGO"})
    assert performed(part.residual.remaining) == kept
    assert part.reasons == ("no robot left with capability Arm needed by arm",)


@pytest.mark.parametrize("reason, process, worded", [
    ("no robot has capability Arm needed by PickUp", "CleanupDrink",
     "no robot left with capability Arm needed by CleanupDrink"),
    ("robot AMIGO needed by AskOrder is not in the world", "TakeOrder",
     "robot AMIGO needed by TakeOrder broke down"),
    ("no robots in the world", "X", "no robots left (the others broke down)"),
])
def test_reasons_are_worded_for_the_breakdown_and_name_the_dropped_process(
        reason: str, process: str, worded: str) -> None:
    assert named(left_wording(reason), process) == worded


def test_outline_names_processes_and_individuals() -> None:
    a = action("a")
    p = perform(a, "p", robot=m.Const(EX + "PICO"))
    assert outline(m.Sequence(EX + "s", (p, p))) == "Sequence[a(PICO), a(PICO)]"
    assert outline(None) == "nothing"
