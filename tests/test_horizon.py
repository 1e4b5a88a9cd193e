"""Rolling horizon (runtime.horizon): the first branches of the party's remaining program, started ones first.

No planner runs here; the party tests run a generated party the planner
cannot plan whole.
"""

from __future__ import annotations

from party_model import CP, party, performed

from compiler import model as m
from runtime.horizon import branches, first_branches, top_processes
from runtime.plan import PlanStep
from runtime.residual import residual


def test_the_party_is_cut_to_its_first_branches() -> None:
    model, goal = party()
    res = residual(model, goal, [])
    assert branches(res) == 5  # four guests and the clean-up
    cut = first_branches(res, 2, top_processes(model, goal))
    assert performed(cut.remaining) == ["ServeGuest", "ServeGuest"] and not cut.done
    assert first_branches(res, 5, top_processes(model, goal)) is res


def test_a_branch_under_way_comes_first() -> None:
    model, goal = party()
    args = (("robot", "PICO"), ("guest", "guest_3"), ("location", "order_3"))
    bound = tuple((CP + f"FindGuest_{k}", m.Const(CP + v)) for k, v in args)
    find = PlanStep(0, 100, CP + "FindGuest", bound, CP + "PICO")
    cut = first_branches(residual(model, goal, [find], 100), 1, top_processes(model, goal))
    assert performed(cut.remaining)[0] == "AskOrder"
    assert "guest_3" in str(cut.remaining)
