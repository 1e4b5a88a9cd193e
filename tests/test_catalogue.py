"""The seed's test catalogue (thesis appendix C) as planning tests over domains/catalogue/.

Every folder is planned with several planner/encoding pairs, the plan is
validated, and every key of its expected.json is checked (tests/catalogue_checks.py).
Keys in `optimal_only` are checked exactly when the planner proved the
makespan optimal, otherwise in their weak form (e.g. makespan >= optimum).

Which checks apply to which encoding:
- htn and flat (temporal): every key, strict or weak as above.
- classical (sequential, durations as costs, never makespan-optimal): overlap,
  different_robot, makespan_s and robots_used in their weak form only (a
  sequential plan cannot run two steps at once); every other key strictly;
  plus: no two steps overlap.
- B2.x and E* are online-run tests: their `real_durations` and `runtime` keys
  belong to the runtime tests; here they must plan and pass the other keys.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import pytest
from catalogue_checks import STRICT, check_plan

from compiler import model as m
from compiler.errors import NoPlan
from compiler.model import Const
from compiler.pipeline import Compilation, compile_files
from runtime.feasibility import no_plan_reason
from runtime.plan import Plan, PlanStep
from runtime.planning import plan_compiled
from runtime.validate import validate

CATALOGUE = Path(__file__).resolve().parents[1] / "domains" / "catalogue"
IDS = sorted(p.name for p in CATALOGUE.iterdir() if (p / "expected.json").is_file())
TIMEOUT = 30.0  # every real solve here takes < 4 s on a quiet machine; a timeout is a planner fault
PAIRS = [("htn", "aries"), ("flat", "tamer"), ("classical", "fast-downward")]
# aries on the flat encoding: one folder per construct. It finds no plan within 10 s for
# B1.2.4/6/8, C3, D1.2.x and D2 (D1.1 sometimes), and under load now and then on trivial
# ones, so tamer is the flat planner of the full matrix.
ARIES_FLAT = ("A1.1", "A1.2", "A1.4", "A1.5", "A1.6.1", "A1.6.2", "A1.7", "A1.8", "A2.3", "B1.2.3", "B3")


@functools.cache
def expected(test_id: str) -> dict[str, Any]:
    """The parsed expected.json of a catalogue folder."""
    return json.loads((CATALOGUE / test_id / "expected.json").read_text(encoding="utf-8"))


@functools.cache
def compiled(test_id: str, encoding: str) -> Compilation:
    """The folder compiled once per encoding (shared by the planners of that encoding)."""
    return compile_files([CATALOGUE / test_id], encoding=encoding)


SOLVABLE = [i for i in IDS if expected(i)["solvable"]]
PLAN_CASES = [(i, enc, planner) for i in SOLVABLE for enc, planner in PAIRS] + [
    (i, "flat", "aries") for i in ARIES_FLAT]
# the default pipeline (list scheduling, aries, local search) must meet the same expectations
AUTO_CASES = [(i, "htn", "auto") for i in SOLVABLE]
UNSOLVABLE = [i for i in IDS if not expected(i)["solvable"]]


def test_catalogue_is_complete() -> None:
    """Every seed test of appendix C has a folder (A1.1 ... E2, 40 in all)."""
    assert len(IDS) == 40
    assert {"A1.1", "A1.8", "A2.3", "B1.2.8", "B2.6", "B3", "C3", "D1.3", "D2", "E2"} <= set(IDS)
    assert len(UNSOLVABLE) == 3


@pytest.mark.parametrize("test_id", IDS)
def test_expected_keys_have_checks(test_id: str) -> None:
    """Every plan key of expected.json has a check; optimal_only names only such keys."""
    exp = expected(test_id)
    assert exp["goal"] and exp["id"] == test_id
    assert set(exp.get("optimal_only", ())) <= set(exp) & set(STRICT)


@pytest.mark.parametrize("test_id", IDS)
def test_cheap_checks(test_id: str) -> None:
    """The cheap checks give exactly the expected reason before any search, and nothing otherwise."""
    comp = compiled(test_id, "htn")
    assert no_plan_reason(comp.model, comp.goal) == (expected(test_id)["no_plan_reason"] or "")


@pytest.mark.parametrize(("encoding", "planner"), PAIRS)
@pytest.mark.parametrize("test_id", UNSOLVABLE)
def test_no_plan(test_id: str, encoding: str, planner: str) -> None:
    """An unsolvable folder answers NoPlan with the template reason, on every encoding."""
    with pytest.raises(NoPlan) as err:
        plan_compiled(compiled(test_id, encoding), planner, TIMEOUT, polish=False)
    assert err.value.reason == expected(test_id)["no_plan_reason"]
    assert str(err.value) == f"no plan: {expected(test_id)['no_plan_reason']}"


@pytest.mark.parametrize(("test_id", "encoding", "planner"), PLAN_CASES)
def test_plan(test_id: str, encoding: str, planner: str) -> None:
    """A planner's own plan is found, passes the validator and satisfies every check of expected.json."""
    _check_outcome(test_id, encoding, planner, polish=False)


@pytest.mark.parametrize(("test_id", "encoding", "planner"), AUTO_CASES)
def test_default_pipeline(test_id: str, encoding: str, planner: str) -> None:
    """The default pipeline's plan (local search included) satisfies every check of expected.json."""
    _check_outcome(test_id, encoding, planner, polish=True)


def _check_outcome(test_id: str, encoding: str, planner: str, polish: bool) -> None:
    comp = compiled(test_id, encoding)
    result = plan_compiled(comp, planner, TIMEOUT, polish=polish)
    sequential = encoding == "classical" and not polish
    verdict = validate(result.plan, comp.model, comp.goal)
    assert verdict.ok, verdict.reason
    failures = check_plan(expected(test_id), result.plan, comp.model, result.optimal,
                          sequential=sequential)
    assert not failures, f"{planner}/{encoding} (optimal={result.optimal}): " + "; ".join(failures)



def _plan_of(test_id: str, steps: list[tuple[int, str, str]]) -> Plan:
    """A hand-made plan: (start tick, atomic process, robot) per step; durations and paths from the model."""
    model = compiled(test_id, "htn").model
    ns = model.process(compiled(test_id, "htn").goal.process).uri.rsplit("#", 1)[0] + "#"
    made = []
    for start, name, robot in steps:
        proc = model.process(ns + name)
        agent = ((proc.agent, Const(ns + robot)),)
        made.append(PlanStep(start, proc.duration.ticks, proc.uri, agent, ns + robot,
                             _perform_path(model, proc.uri)))
    return Plan(made)


def _perform_path(model: m.ProcessModel, process: str) -> tuple[str, ...]:
    """The first Perform of `process` in any composite, as a one-construct path."""
    performs = (c.uri for p in model.composite if p.body for c in m.walk(p.body)
                if isinstance(c, m.Perform) and c.process == process)
    return (next(performs),)


BAD_PLANS = [
    ("A1.1", [(0, "Arbitrary_Action_2", "AMIGO"), (100, "Arbitrary_Action_1", "AMIGO")], True, {"order"}),
    ("A1.2", [(0, "Arbitrary_Action_1", "AMIGO"), (100, "Arbitrary_Action_2", "AMIGO")], True,
     {"overlap", "different_robot", "makespan_s", "robots_used"}),
    ("A1.5", [(0, "Arbitrary_Action_1", "AMIGO"), (0, "Arbitrary_Action_2", "PICO")], False,
     {"no_overlap", "makespan_s"}),
    ("A1.4", [(0, "Arbitrary_Action_1", "AMIGO"), (0, "Arbitrary_Action_2", "PICO")], False,
     {"exactly_one_of"}),
    ("D1.1", [(0, "Arbitrary_Action_1", "PICO")], False, {"robot_of"}),
    ("B3", [(0, "Arbitrary_Action_1", "AMIGO"), (100, "Arbitrary_Action_2", "AMIGO")], True,
     {"steps", "order", "makespan_s"}),
]


@pytest.mark.parametrize(("test_id", "steps", "optimal", "keys"), BAD_PLANS)
def test_checks_catch_wrong_plans(test_id: str, steps: list, optimal: bool, keys: set[str]) -> None:
    """The checks are not vacuous: a wrong plan fails exactly the keys it breaks."""
    model = compiled(test_id, "htn").model
    failures = check_plan(expected(test_id), _plan_of(test_id, steps), model, optimal)
    assert {f.split(" ", 1)[0] for f in failures} == keys


def test_weak_checks_accept_a_valid_slower_plan() -> None:
    """A valid but not optimal B3 plan (procedure 1) passes the weak checks, not the strict ones."""
    plan = _plan_of("B3", [(0, "Arbitrary_Action_1", "AMIGO"), (100, "Arbitrary_Action_2", "AMIGO")])
    model = compiled("B3", "htn").model
    assert check_plan(expected("B3"), plan, model, optimal=False) == []
    assert check_plan(expected("B3"), plan, model, optimal=False, sequential=True) == []


def test_unknown_key_is_a_failure() -> None:
    """A key without a check is reported, never skipped."""
    plan = _plan_of("A1.4", [(0, "Arbitrary_Action_1", "AMIGO")])
    failures = check_plan({"robots_idle": 1}, plan, compiled("A1.4", "htn").model, optimal=True)
    assert failures == ["robots_idle: no check for this key"]


def test_sequential_plans_run_one_step_at_a_time() -> None:
    """In a classical plan two steps at once is a failure even where the key allows it."""
    plan = _plan_of("A1.2", [(0, "Arbitrary_Action_1", "AMIGO"), (50, "Arbitrary_Action_2", "PICO")])
    failures = check_plan(expected("A1.2"), plan, compiled("A1.2", "htn").model, False, sequential=True)
    assert failures == ["Arbitrary_Action_2 starts while another step runs"]
