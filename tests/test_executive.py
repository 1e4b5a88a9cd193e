"""The online executive (runtime.executive) on the in-memory twin and PyBullet, and `owlsplan run`/`replay`.

Seed tests E1, E2, B2.1-B2.6 and the seed experiment (FindEmptyDrinks), a
breakdown the other robot absorbs, one nobody can absorb, a run killed with
SIGKILL and resumed, and the combined-plan check that guards dispatching.
"""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from cli import main
from compiler import model as m
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime.execution import MemoryWorld, StepResult, StepStatus, create_world, parse_fault
from runtime.executive import KEEP_LATE, Executive, combined_problem, lateness, start_record
from runtime.journal import RunStatus, RunSummary, read_journal, results_of, summarize
from runtime.plan import PlanStep

ROOT = Path(__file__).resolve().parents[1]
CATALOGUE = ROOT / "domains" / "catalogue"
PARTY = ROOT / "domains" / "cocktail_party"
APART = Path(__file__).parent / "data" / "executive" / "party_apart"
TIMEOUT = 10.0


@functools.cache
def problem(*paths: Path, goal: str | None = None) -> tuple[m.ProcessModel, m.Goal]:
    model = load(list(paths))
    return model, resolve_goal(model, goal)


def execute(model: m.ProcessModel, goal: m.Goal, *faults: str,
            world: str = "memory") -> tuple[Executive, RunSummary]:
    """Run the executive to its end on a fresh world; it (records, results) and the summary."""
    the_world = create_world(world, model, faults=[parse_fault(f) for f in faults])
    executive = Executive(model, goal, the_world, timeout=TIMEOUT, records=[start_record(model, goal)])
    summary = executive.run()
    executive.close()
    assert summarize(executive.records) == summary  # what `replay` would say
    return executive, summary


def names(executive: Executive, kind: str, status: str | None = None) -> list[str]:
    """Process local names of the dispatch (or result) records, in journal order."""
    return [r["step"]["name"] for r in executive.records
            if r["type"] == kind and (status is None or r["status"] == status)]


# ------------------------------------------------------------ seed E ------
def test_e1_dispatch_order_is_the_plan_order() -> None:
    ex, summary = execute(*problem(CATALOGUE / "E1"))
    first_plan = next(r for r in ex.records if r["type"] == "plan")
    assert summary.ok and summary.replans + summary.kept >= 2  # a round per completed step, then "none left"
    assert names(ex, "dispatch") == [s["name"] for s in first_plan["steps"]] == \
        ["Arbitrary_Action_1", "Arbitrary_Action_2"]
    assert ex.records[-1]["type"] == "end" and ex.records[-2]["kind"] == "done"


def test_e2_failed_action_is_retried_then_the_sequence_goes_on() -> None:
    ex, summary = execute(*problem(CATALOGUE / "E2"), "action=Arbitrary_Action_2 fails=1")
    assert summary.ok, summary.reason
    assert names(ex, "dispatch") == ["Arbitrary_Action_1", "Arbitrary_Action_2", "Arbitrary_Action_2",
                                     "Arbitrary_Action_3"]
    assert [r["status"] for r in ex.records if r["type"] == "result"] == \
        ["succeeded", "failed", "succeeded", "succeeded"]
    assert (summary.failed, summary.makespan, summary.first_planned) == (1, 400, 300)


# ------------------------------------------------------------ seed B2 -----
SPEEDS = {"shorter": ("robot=AMIGO faster=2", "robot=PICO faster=2"),
          "longer": ("robot=AMIGO slower=1.5", "robot=PICO slower=1.5"),
          "mixed": ("robot=AMIGO slower=2", "robot=PICO faster=2")}
FACTORS = {"shorter": {"AMIGO": 0.5, "PICO": 0.5}, "longer": {"AMIGO": 1.5, "PICO": 1.5},
           "mixed": {"AMIGO": 2.0, "PICO": 0.5}}


@pytest.mark.parametrize("test_id, speed", [("B2.1", "shorter"), ("B2.2", "longer"), ("B2.3", "mixed"),
                                            ("B2.4", "shorter"), ("B2.5", "longer"), ("B2.6", "mixed")])
def test_b2_real_durations_differ_and_the_program_completes(test_id: str, speed: str) -> None:
    expected = json.loads((CATALOGUE / test_id / "expected.json").read_text())
    ex, summary = execute(*problem(CATALOGUE / test_id), *SPEEDS[speed])
    assert summary.ok, summary.reason
    done = [r for r in ex.results if r.ok]
    assert sorted(m_.step.process.rsplit("#", 1)[-1] for m_ in done) == \
        sorted(name for name, n in expected["steps"].items() for _ in range(n))
    for r in done:  # every step took the modelled 10 s times its robot's factor
        assert r.end - r.start == round(100 * FACTORS[speed][r.step.robot.rsplit("#", 1)[-1]])
    assert summary.makespan == max(r.end for r in done)
    if "executed_order" in expected.get("runtime", {}):  # one sequence: makespan = sum of real durations
        assert [r.step.process.rsplit("#", 1)[-1] for r in done] == expected["runtime"]["executed_order"]
        assert summary.makespan == sum(r.end - r.start for r in done)
    if speed != "mixed":
        assert summary.makespan == round(summary.first_planned * FACTORS[speed]["AMIGO"])


# ------------------------------------------------------ seed experiment ---
def test_seed_experiment_each_robot_detects_the_can_nearest_to_it_in_pybullet() -> None:
    model, goal = problem(PARTY / "process.ttl", APART / "world.ttl", goal="FindEmptyDrinks")
    ex, summary = execute(model, goal, world="bullet")
    assert summary.ok, summary.reason
    seen = {}
    for r in ex.results:
        assert r.ok and r.step.process.endswith("#DetectDrink"), r.message
        args = {uri.rsplit("_", 1)[-1]: str(v.value).rsplit("#", 1)[-1] for uri, v in r.step.args}
        seen[r.step.robot.rsplit("#", 1)[-1]] = (args["drink"], args["location"])
    assert seen == {"AMIGO": ("empty_1", "bar"), "PICO": ("empty_2", "side_table_2")}
    for robot in model.world.robots:  # the robots really drove in the physics
        trail = ex.world.trajectory(robot)
        assert trail[0][1:3] != trail[-1][1:3]


# ----------------------------------------------------------- breakdowns ---
def test_breakdown_the_other_robot_finishes_the_job() -> None:
    ex, summary = execute(*problem(PARTY, goal="FindEmptyDrinks"), "robot=PICO breaks at=3")
    assert summary.ok, summary.reason
    failed = [r for r in ex.results if r.status is StepStatus.FAILED]
    assert failed and all(r.step.robot.endswith("PICO") for r in failed)
    assert all(d["step"]["robot"].endswith("AMIGO") for d in ex.records
               if d["type"] == "dispatch" and d["t"] >= 30)  # nothing for the broken robot after t=3 s
    drinks = {str(v.value).rsplit("#", 1)[-1] for r in ex.results if r.ok for u, v in r.step.args
              if u.endswith("_drink")}
    assert drinks == {"empty_1", "empty_2"}


def test_breakdown_of_the_only_capable_robot_stops_with_the_reason() -> None:
    ex, summary = execute(*problem(PARTY, goal="CleanupDrink"), "robot=AMIGO breaks at=1")
    assert summary.status is RunStatus.FAILED
    assert summary.reason.startswith("no plan: no robot left with capability Arm needed by")


# ------------------------------------------------------- combined check ---
def e1_first_plan() -> tuple[m.ProcessModel, m.Goal, MemoryWorld, Executive, PlanStep, PlanStep]:
    """E1's executive after its first planning round, nothing started: its two pending steps."""
    model, goal = problem(CATALOGUE / "E1")
    world = MemoryWorld(model)
    ex = Executive(model, goal, world, timeout=TIMEOUT)
    ex._replan("start")
    a1, a2 = ex.pending
    return model, goal, world, ex, a1, a2


def test_combined_check_rejects_a_new_step_overlapping_a_running_one() -> None:
    model, goal, _, _, a1, a2 = e1_first_plan()
    assert combined_problem(model, goal, [], [a1], [a2]) == ""
    early = PlanStep(a1.start + 50, a2.duration, a2.process, a2.args, a2.robot)
    assert "Arbitrary_Action_2" in combined_problem(model, goal, [], [a1], [early])
    assert combined_problem(model, goal, [], [a1], []).startswith("the goal program is unfinished")


def test_a_plan_the_running_step_invalidates_is_delayed_or_waits() -> None:
    _, _, world, ex, a1, a2 = e1_first_plan()
    world.start(a1)  # running until t=100; a new plan made "from now" has a2 at once
    decision = ex._accept([replace(a2, start=0)], ex._committed(0))
    assert decision.kind == "plan" and [s.start for s in decision.steps] == [a1.end]
    assert decision.note.startswith(f"plan delayed to t={a1.end}")
    wrong = replace(a2, start=0, duration=a2.duration + 1)  # valid at no offset: wait for a1 to end
    assert ex._accept([wrong], ex._committed(0)).kind == "wait"


# ------------------------------------------------------ keeping a plan ---
SLOWER = ("robot=AMIGO slower=1.5", "robot=PICO slower=1.5")


@pytest.mark.parametrize("faults, keeps", [((), True), (SLOWER, False)])
def test_a_result_as_planned_keeps_the_plan_and_a_late_one_replans(faults: tuple[str, ...],
                                                                   keeps: bool) -> None:
    ex, summary = execute(*problem(CATALOGUE / "E1"), *faults)
    assert summary.ok, summary.reason
    kept = [r for r in ex.records if r["type"] == "plan" and r["kind"] == "keep"]
    assert bool(kept) is keeps and summary.kept == len(kept)
    assert summary.replans == (1 if keeps else 2)  # a round after the first step unless kept, one at the end
    assert all(not r["searched"] and r["steps"] for r in kept)


ORDER = "urn:x#order"
STEP = PlanStep(0, 100, "urn:x#Ask", ((ORDER, m.Const("urn:x#cola")),), "urn:x#PICO")


@pytest.mark.parametrize("status, end, outputs, late", [
    (StepStatus.SUCCEEDED, 100, (), 0),
    (StepStatus.SUCCEEDED, 97, ((ORDER, m.Const("urn:x#cola")),), -3),
    (StepStatus.SUCCEEDED, 100 + KEEP_LATE, (), KEEP_LATE),
    (StepStatus.SUCCEEDED, 101 + KEEP_LATE, (), None),
    (StepStatus.SUCCEEDED, 100, ((ORDER, m.Const("urn:x#water")),), None),
    (StepStatus.FAILED, 100, (), None),
])
def test_lateness_says_whether_a_result_went_as_planned(status: StepStatus, end: int, outputs: tuple,
                                                        late: int | None) -> None:
    message = "" if status is StepStatus.SUCCEEDED else "x"
    assert lateness(StepResult(STEP, status, 0, end, outputs, message)) == late


# ------------------------------------------------------ journal, resume ---
def run_cli(*args: str) -> int:
    return main(["run", *args])


def test_cli_run_exit_codes_and_replay_rebuilds_the_summary(tmp_path: Path, capsys) -> None:
    code = run_cli(str(PARTY), "--goal", "CleanupDrink", "--world", "memory", "--fault",
                   "robot=AMIGO breaks at=0", "--runs-dir", str(tmp_path), "--json")
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["status"] == "failed" and "no robot left with capability Arm" in out["reason"]
    assert main(["replay", out["run"], "--json"]) == 1
    again = json.loads(capsys.readouterr().out)
    assert again == out
    assert run_cli(str(PARTY), "--world", "memory", "--fault", "robot=NOBODY breaks at=1",
                   "--runs-dir", str(tmp_path)) == 2
    assert run_cli("--runs-dir", str(tmp_path)) == 2
    assert run_cli(str(PARTY), "--encoding", "nope", "--runs-dir", str(tmp_path / "bad")) == 2
    assert not (tmp_path / "bad").exists()  # usage errors leave no run folder behind


def _descendants(pid: int) -> set[int]:
    """Every live process below `pid` (planner children lead process groups of their own)."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _kill_tree(pid: int) -> None:
    """SIGKILL the run's process group and the groups its planner children lead."""
    groups = {pid}
    for child in _descendants(pid):
        try:
            groups.add(os.getpgid(child))
        except ProcessLookupError:
            pass
    for group in groups:
        try:
            os.killpg(group, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def _first_result_then_kill(cmd: list[str], runs: Path) -> Path:
    """Start a run in a subprocess, SIGKILL it once its journal holds a result line; the run folder."""
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            journals = list(runs.glob("*/journal.jsonl"))
            if journals and '"type":"result"' in journals[0].read_text():
                _kill_tree(proc.pid)  # kill -9, planners included (they would outlive the run)
                proc.wait(10)
                return journals[0].parent
            time.sleep(0.05)
        raise AssertionError("the run wrote no result within 60 s")
    finally:
        if proc.poll() is None:
            _kill_tree(proc.pid)


def test_killed_run_resumes_without_repeating_completed_steps(tmp_path: Path, capsys) -> None:
    cmd = [sys.executable, "-m", "cli", "run", str(CATALOGUE / "E2"), "--world", "memory",
           "--fault", "action=Arbitrary_Action_2 fails=1", "--runs-dir", str(tmp_path)]
    run_dir = _first_result_then_kill(cmd, tmp_path)
    before = results_of(read_journal(run_dir))
    assert before and summarize(read_journal(run_dir)).reason.startswith("the journal has no end record")
    with open(run_dir / "journal.jsonl", "a") as f:
        f.write('{"type":"dispatch","t":1')  # as if killed mid-line
    assert main(["run", "--resume", str(run_dir), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    records = read_journal(run_dir)
    done = [r.step.process.rsplit("#", 1)[-1] for r in results_of(records) if r.ok]
    assert done == ["Arbitrary_Action_1", "Arbitrary_Action_2", "Arbitrary_Action_3"]
    assert results_of(records)[:len(before)] == before
    assert out["status"] == "done" and out["failed"] == 1
    assert sum(r["type"] == "resume" for r in records) == 1
    assert main(["replay", str(run_dir), "--json", "--plot", str(tmp_path / "t.png")]) == 0
    assert json.loads(capsys.readouterr().out) == out and (tmp_path / "t.png").stat().st_size > 0
    assert main(["replay", str(run_dir), "--gantt", str(tmp_path / "g.png")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert sum("start     Arbitrary_Action_" in line for line in lines) >= 4
    assert lines[-4] == "mission done" and lines[-1] == f"journal: {run_dir}"
    assert (tmp_path / "g.png").stat().st_size > 0


def test_a_loop_retrying_in_vain_gives_up_with_the_reason() -> None:
    model, goal = problem(PARTY, goal="FindEmptyDrinks")
    world = create_world("memory", model, faults=[parse_fault("object=empty_1 missing")])
    summary = Executive(model, goal, world, timeout=TIMEOUT, max_same_failures=2).run()
    assert summary.status is RunStatus.FAILED and summary.failed >= 2
    assert "empty_1 not found at side_table_1 (2 times; giving up)" in summary.reason
