"""The cocktail party end to end: residual, plan, dispatch, replan on every result.

A reduced party (tests/data/party_small: two guests, two empties, the default
lab and robots) keeps each aries call short. Guest 2 asks for water while
every order is planned as cola, so the run must also replan on an observed
output. The readings the residual picks must never be dead ends (a PickUp of
an empty read as a guest's drink, a HandOver read as "already held" that
strands the PickUp which fetched the can): the full party failed so.

Then the whole party as `owlsplan run` does it: the default world in
PyBullet (the README's main command), a generated 6-guest/3-robot world
(seed 7) in the memory world, planned a few branches at a time by a planner
that gives up on more, and the default party whose only arm robot
breaks down (memory world) through the CLI. Every check reads the executed
steps: who was served what, which cans were found and cleaned up.
"""

from __future__ import annotations

import functools
import json
import tempfile
from pathlib import Path

import pytest

from cli import main
from compiler import model as m
from compiler.errors import NoPlan
from compiler.generate import write_party
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime import executive
from runtime.execution import MemoryWorld, StepResult, create_world
from runtime.executive import Executive, start_record
from runtime.horizon import top_branches
from runtime.journal import RunStatus, RunSummary, read_journal, results_of
from runtime.plan import Plan
from runtime.planning import plan_compiled
from runtime.residual import as_executed, residual
from runtime.validate import validate

ROOT = Path(__file__).resolve().parents[1]
PARTY = ROOT / "domains" / "cocktail_party"
SMALL = [ROOT / "tests" / "data" / "party_small", PARTY]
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
    assert summary.replans + summary.kept >= len(ex.results) // 2  # a round per result, not one blind plan


def test_an_order_unlike_the_plan_replans_and_results_as_planned_keep_the_plan() -> None:
    ex, summary = run()
    asked = [i for i, r in enumerate(ex.records) if r["type"] == "result" and r["step"]["name"] == "AskOrder"
             and any(local(v) == "water" for _, v, _ in r["outputs"])]
    after = next(r for r in ex.records[asked[0]:] if r["type"] == "plan")
    assert after["kind"] != "keep" and after["searched"]  # the real order enters a new search
    assert summary.kept >= 1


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


# ----------------------------------------------------------- the party ----
WHOLE_TIMEOUT = 90.0  # aries on the whole party: seconds uncontended, past 30 s on a loaded 2-core machine
# aries finds no plan for 3 robots and 6 guests within minutes, and how many branches it plans in time
# depends on the machine's load (a run took from 46 s to over 5 min). The rolling horizon is tested with a
# planner that gives up on more than this many top-level branches at once, and plans the rest with greedy.
GIVE_UP_BEYOND = 2


def giving_up_beyond(limit: int):
    """plan_compiled as a planner that runs out of time on more than `limit` top-level branches."""
    def plan(comp, planner, timeout, **kwargs):
        n = top_branches(comp.model, comp.model.process(comp.goal.process).body)
        if n > limit:
            raise NoPlan(f"gives up on {n} branches (more than {limit})", NoPlan.TIMEOUT)
        return plan_compiled(comp, "greedy", timeout, **kwargs)
    return plan


def succeeded(results: list[StepResult], name: str) -> list[dict[str, str]]:
    """Like `executed`, for any run's results."""
    return [{local(u).split("_", 1)[1]: local(v) for u, v in as_executed(r).args}
            for r in results if r.ok and local(r.step.process) == name]


def instances(model: m.ProcessModel, cls: str) -> list[str]:
    return sorted(i.name for i in model.world.instances(CP + cls))


def check_party_done(model: m.ProcessModel, results: list[StepResult]) -> None:
    """Every guest asked once and served one drink of the kind ordered; every empty found and disposed."""
    kinds = {local(f.args[0]): local(f.args[1]) for f in model.world.facts if local(f.predicate) == "ofKind"}
    orders = {s["guest"]: s["order"] for s in succeeded(results, "AskOrder")}
    served = succeeded(results, "HandOver") + succeeded(results, "Deliver")
    guests = instances(model, "Guest")
    assert sorted(orders) == sorted(s["guest"] for s in served) == guests
    assert {s["guest"]: kinds[s["drink"]] for s in served} == orders
    empties = instances(model, "EmptyDrink")
    for step in ("DetectDrink", "PickUp", "Dispose"):
        cans = [s["drink"] for s in succeeded(results, step)]
        assert sorted(set(cans) & set(empties)) == empties, step


@functools.cache
def party_run(world: str, robots: int = 0, guests: int = 0, seed: int = 0,
              limit: int = 0) -> tuple[m.ProcessModel, Executive]:
    """One whole party run (the default world, or a generated one) on `world`, planned by aries, or with
    `limit` by a planner that gives up on more than `limit` top-level branches."""
    inputs = [PARTY]
    if robots:
        folder = Path(tempfile.mkdtemp(prefix="owlsplan-party-"))
        inputs = [write_party(folder, robots, guests, seed), PARTY / "process.ttl"]
    model = load(inputs)
    goal = resolve_goal(model, None)
    ex = Executive(model, goal, create_world(world, model, seed=seed), planner="aries", timeout=WHOLE_TIMEOUT,
                   records=[start_record(model, goal)])
    with pytest.MonkeyPatch.context() as patch:
        if limit:
            patch.setattr(executive, "plan_compiled", giving_up_beyond(limit))
        ex.run()
    ex.close()
    return model, ex


@pytest.mark.parametrize("world, robots, guests, seed, limit", [
    pytest.param("bullet", 0, 0, 0, 0, id="default world, PyBullet"),
    pytest.param("memory", 3, 6, 7, GIVE_UP_BEYOND, id="6 guests 3 robots seed 7, memory world"),
])
def test_the_whole_party_completes(world: str, robots: int, guests: int, seed: int, limit: int) -> None:
    """The default party in PyBullet (the README's main command; physics decides durations and poses),
    and a bigger generated one in the memory world (the logic: three robots share the work, planned a
    few top-level branches at a time once the whole is too big for the planner)."""
    model, ex = party_run(world, robots, guests, seed, limit)
    summary = ex.records[-1]["summary"]
    assert summary["status"] == "done", summary["reason"]
    check_party_done(model, ex.results)
    assert len({r.step.robot for r in ex.results if r.ok}) >= 2  # the work is shared
    horizons = [r["branches"] for r in ex.records if r["type"] == "horizon"]
    assert horizons == ([3, 1] if limit else [])  # 7 branches (6 guests, the empties): halved until it plans


ARM_CLEAN = "no robot left with capability Arm needed by CleanupDrink"


def test_the_arm_robot_breaking_down_ends_after_everything_else(tmp_path: Path, capsys) -> None:
    """Memory world (a breakdown is logic, not physics), through `owlsplan run`: AMIGO breaks at 5 s, PICO
    still takes every order and finds both empties, then the run ends with exit 1 and the reasons."""
    code = main(["run", str(PARTY), "--world", "memory", "--fault", "robot=AMIGO breaks at=5", "--json",
                 "--runs-dir", str(tmp_path), "--planner", "aries", "--timeout", str(WHOLE_TIMEOUT)])
    doc = json.loads(capsys.readouterr().out)
    assert code == 1 and doc["status"] == "failed"
    reasons = doc["reason"].removeprefix("no plan: ").split("; ")
    assert doc["reason"].startswith("no plan: ") and ARM_CLEAN in reasons
    assert reasons == ["no robot left with capability Arm needed by ServeDrink", ARM_CLEAN]
    records = read_journal(Path(doc["run"]))
    results = results_of(records)
    model = load([PARTY])
    assert sorted(s["guest"] for s in succeeded(results, "AskOrder")) == instances(model, "Guest")
    assert sorted(s["drink"] for s in succeeded(results, "DetectDrink")) == instances(model, "EmptyDrink")
    assert {r.step.robot.rsplit("#", 1)[-1] for r in results if r.ok} == {"PICO"}
    degraded = [r for r in records if r["type"] == "degrade"]
    assert degraded and ARM_CLEAN in degraded[0]["reasons"] and "TakeOrder" in degraded[0]["goal"]
