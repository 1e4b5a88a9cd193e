"""The run journal (runtime.journal): lossless records, crash-safe reading, the summary, run pictures."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from compiler import model as m
from compiler.errors import InputError
from runtime.execution import StepResult, StepStatus
from runtime.journal import (
    FILE_NAME,
    INTERRUPTED,
    Journal,
    RunStatus,
    RunSummary,
    read_journal,
    record_line,
    result_from,
    result_json,
    step_from,
    step_json,
    summarize,
)
from runtime.plan import PlanStep
from runtime.plots import executed_gantt_doc, trails, write_trajectories

EX = "http://example.org/j#"
XSD = m.XSD


def a_step(start: int = 0, **values: m.Const) -> PlanStep:
    args = tuple((EX + k, v) for k, v in {"robot": m.Const(EX + "AMIGO"), **values}.items())
    return PlanStep(start, 100, EX + "Pick", args, EX + "AMIGO", (EX + "seq", EX + "perform"))


START = {"type": "start", "format": "owlsplan-journal/1", "goal": EX + "Goal", "tick_seconds": 0.1,
         "planner": "auto", "encoding": "htn",
         "layout": {"robots": {EX + "AMIGO": "AMIGO"}, "locations": {"bar": [1.0, 1.0], "dock": [5.0, 4.0]},
                    "objects": {"cola_1": "bar"}}}


def plan(t: int, latency: float, searched: bool = True, steps: int = 1, makespan: int | None = 300) -> dict:
    return {"type": "plan", "t": t, "kind": "plan" if steps else "done", "note": "", "planner": "aries",
            "encoding": "htn", "searched": searched, "latency_s": latency, "makespan": makespan,
            "steps": [step_json(a_step(t))] * steps}


def result(status: str, start: int, end: int) -> dict:
    message = "" if status == "succeeded" else "simulated"
    return {"t": end, **result_json(StepResult(a_step(start), StepStatus(status), start, end, (), message))}


# ------------------------------------------------------------ records -----
@pytest.mark.parametrize("value", [m.Const(EX + "cola_1"), m.Const(3, XSD + "integer"),
                                   m.Const(2.5, XSD + "decimal"), m.Const(True, XSD + "boolean"),
                                   m.Const("cola", XSD + "string")])
def test_steps_and_results_survive_json_unchanged(value: m.Const) -> None:
    step = a_step(7, item=value)
    assert step_from(json.loads(json.dumps(step_json(step)))) == step
    res = StepResult(step, StepStatus.FAILED, 7, 90, ((EX + "out", value),), "dropped it")
    assert result_from(json.loads(json.dumps(result_json(res)))) == res


def test_each_line_is_one_complete_record(tmp_path: Path) -> None:
    journal = Journal.create(tmp_path, "Goal")
    other = Journal.create(tmp_path, "Goal")  # same second: a fresh folder anyway
    assert journal.folder != other.folder and journal.path.name == FILE_NAME
    journal.write(START)
    journal.write(plan(0, 0.5))
    lines = journal.path.read_text().splitlines(keepends=True)
    assert len(lines) == 2 and all(line.endswith("\n") for line in lines)
    assert read_journal(journal.folder) == [START, plan(0, 0.5)]


def test_a_line_cut_by_a_crash_is_dropped_and_appends_start_clean(tmp_path: Path) -> None:
    journal = Journal.create(tmp_path, "Goal")
    journal.write(START)
    journal.write(result("succeeded", 0, 100))
    journal.close()
    with open(journal.path, "a") as f:
        f.write('{"type":"dispatch","t":10')
    assert len(read_journal(journal.path)) == 2
    again, records = Journal.reopen(journal.folder)
    assert records == read_journal(journal.folder)
    again.write({"type": "resume", "t": 100, "results": 1})
    again.close()
    assert [r["type"] for r in read_journal(journal.folder)] == ["start", "result", "resume"]


@pytest.mark.parametrize("text, what", [('{"type":"start"}\nnot json\n{"type":"end"}\n', ":2: not a JSON"),
                                        ('{"type":"plan"}\n', "does not begin with a start record")])
def test_damaged_journals_are_reported_with_the_line(tmp_path: Path, text: str, what: str) -> None:
    (tmp_path / FILE_NAME).write_text(text)
    with pytest.raises(InputError, match=what):
        read_journal(tmp_path)


def test_a_folder_without_a_journal_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no journal.jsonl here"):
        read_journal(tmp_path)


# ------------------------------------------------------------ summary -----
def test_summary_from_records() -> None:
    records = [START, plan(0, 0.4), result("failed", 0, 100), {"type": "replan", "t": 100, "why": "x"},
               plan(100, 0.2), result("succeeded", 100, 250), plan(250, 0.001, searched=False, steps=0)]
    s = summarize(records)
    assert (s.status, s.reason) == (RunStatus.FAILED, INTERRUPTED)  # no end record yet
    assert (s.makespan, s.first_planned, s.replans, s.succeeded, s.failed) == (250, 300, 2, 1, 1)
    assert (s.latency_median, s.latency_max) == (0.3, 0.4)  # rounds without search do not count
    done = summarize(records, RunStatus.DONE, "", 260)
    ended = records + [{"type": "end", "t": 260, "summary": done.to_json()}]
    assert summarize(ended) == done == RunSummary.from_json(json.loads(json.dumps(done.to_json())))
    assert done.to_json()["makespan_s"] == 26.0


def test_a_failed_summary_needs_a_reason() -> None:
    with pytest.raises(ValueError, match="needs a reason"):
        RunSummary(RunStatus.FAILED, "", 0, None, 0, 0.0, 0.0, 0, 0, 0)


@pytest.mark.parametrize("record, text", [
    ({"t": 0, **plan(0, 0.5)}, "plan: 1 steps to t=30.0 s (aries, 0.50 s)"),
    (result("failed", 0, 100), "AMIGO    failed    Pick() [0.0-10.0 s]: simulated"),
    ({"type": "dispatch", "t": 5, "step": step_json(a_step(5, item=m.Const(EX + "cola_1")))},
     "0.5 s  AMIGO    start     Pick(cola_1)"),
    ({"type": "replan", "t": 100, "why": "AMIGO broke down"}, "replan: AMIGO broke down"),
])
def test_live_lines(record: dict, text: str) -> None:
    assert text in record_line(record, 0.1)


def test_records_without_a_line_give_none() -> None:
    assert record_line(START, 0.1) is None  # the start record has no sim time
    assert record_line({"type": "observe", "t": 3, "trail": {}}, 0.1) is None


# ----------------------------------------------------------- pictures -----
def test_trails_merge_observations_in_time_order_and_plot(tmp_path: Path) -> None:
    robot = EX + "AMIGO"
    records = [START, {"type": "observe", "t": 0, "trail": {robot: [[0, 5.0, 4.0, 0.0]]}},
               {"type": "observe", "t": 50, "trail": {robot: [[25, 3.0, 2.5, 0.1], [50, 1.0, 1.0, 0.2]]}},
               result("succeeded", 0, 50)]
    assert trails(records) == {robot: [(5.0, 4.0), (3.0, 2.5), (1.0, 1.0)]}
    path = write_trajectories(records, tmp_path / "run.png")
    assert path.read_bytes()[:4] == b"\x89PNG"
    doc = executed_gantt_doc(records)
    assert doc["steps"] == [{"robot_name": "AMIGO", "start_s": 0.0, "duration_s": 5.0, "name": "Pick",
                             "composite": "succeeded"}]
