"""The run journal: one JSON object per line under runs/<id>/journal.jsonl, and what it says about a run.

Each line is flushed and fsynced as it is written, so a run killed with
SIGKILL leaves at most its last line incomplete; readers stop at the last
complete line (one ending in a newline). Record types, in the order a run
writes them: "start" (provenance), then "plan" (kind "keep": results as
planned, no search), "dispatch", "result", "observe", "replan", "degrade"
(parts dropped for want of broken robots: reasons, what is kept),
"horizon" (the planner ran out of time: fewer branches at a time) and
"resume" after a restart, last "end" (the summary). Format in
docs/formats.md "Journal"; `summarize` rebuilds the run summary from the
records alone, which is what `owlsplan replay` prints.
"""

from __future__ import annotations

import json
import logging
import os
import statistics
from collections import Counter
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from enum import Enum
from pathlib import Path
from typing import Any

from compiler import model as m
from compiler.errors import InputError
from runtime.execution import StepResult, StepStatus
from runtime.plan import PlanStep

log = logging.getLogger(__name__)

FORMAT = "owlsplan-journal/1"
FILE_NAME = "journal.jsonl"
Record = dict[str, Any]


# ------------------------------------------------------- serialisation ----
def const_json(c: m.Const) -> list:
    """[value, datatype or null]: JSON keeps the value's type (str, int, float, bool)."""
    return [c.value, c.datatype]


def const_from(data: list) -> m.Const:
    return m.Const(data[0], data[1])


def step_json(step: PlanStep) -> Record:
    """A plan step, losslessly (times in ticks, URIs in full)."""
    return {"start": step.start, "duration": step.duration, "process": step.process,
            "name": step.process.rsplit("#", 1)[-1].rsplit("/", 1)[-1], "robot": step.robot,
            "args": [[uri, *const_json(v)] for uri, v in step.args], "path": list(step.path)}


def step_from(data: Record) -> PlanStep:
    args = tuple((a[0], const_from(a[1:])) for a in data["args"])
    return PlanStep(data["start"], data["duration"], data["process"], args, data["robot"],
                    tuple(data.get("path", ())))


def result_json(result: StepResult) -> Record:
    """A "result" record (without its sim time `t`)."""
    return {"type": "result", "status": result.status.value, "start": result.start, "end": result.end,
            "outputs": [[uri, *const_json(v)] for uri, v in result.outputs],
            "message": result.message, "step": step_json(result.step)}


def result_from(data: Record) -> StepResult:
    outputs = tuple((o[0], const_from(o[1:])) for o in data["outputs"])
    return StepResult(step_from(data["step"]), StepStatus(data["status"]), data["start"], data["end"],
                      outputs, data["message"])


def results_of(records: Iterable[Record]) -> list[StepResult]:
    """Every step result a journal holds, in journal order."""
    return [result_from(r) for r in records if r["type"] == "result"]


# ------------------------------------------------------------- writing ----
class Journal:
    """Append-only JSONL writer; every line reaches the disk before `write` returns."""

    def __init__(self, path: Path):
        self.path = path
        self._file = open(path, "a", encoding="utf-8")  # closed by close()

    @classmethod
    def create(cls, runs_dir: Path, name: str) -> Journal:
        """A new journal in a fresh folder runs_dir/<UTC time>-<name>[-n]."""
        stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S")
        base = runs_dir / f"{stamp}-{name}"
        folder, n = base, 1
        while folder.exists():
            n += 1
            folder = base.with_name(f"{base.name}-{n}")
        folder.mkdir(parents=True)
        return cls(folder / FILE_NAME)

    @classmethod
    def reopen(cls, run_dir: Path) -> tuple[Journal, list[Record]]:
        """The records of an existing journal, and a writer that appends after the last complete line."""
        path = journal_path(run_dir)
        records, complete = _read(path)
        with open(path, "r+b") as f:  # drop a line cut off by a crash, so appends start clean
            f.truncate(complete)
        return cls(path), records

    @property
    def folder(self) -> Path:
        return self.path.parent

    def write(self, record: Record) -> None:
        self._file.write(json.dumps(record, separators=(",", ":")) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


# ------------------------------------------------------------- reading ----
def journal_path(run_dir: Path) -> Path:
    """The journal file of a run folder (or the file itself)."""
    path = run_dir / FILE_NAME if run_dir.is_dir() else run_dir
    if not path.is_file():
        raise InputError(str(run_dir), f"no {FILE_NAME} here", hint="give a folder written by `owlsplan run`")
    return path


def _read(path: Path) -> tuple[list[Record], int]:
    """The complete lines' records and the byte length they cover."""
    data = path.read_bytes()
    complete = data.rfind(b"\n") + 1
    if complete < len(data):
        log.warning("%s: last line is incomplete (run killed mid-write); read up to line %d",
                    path, data[:complete].count(b"\n"))
    records = []
    for number, line in enumerate(data[:complete].decode("utf-8").splitlines(), 1):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as err:
            raise InputError(str(path), f"not a JSON object ({err.msg})", number,
                             "the journal is damaged before its last line") from err
    if not records or records[0].get("type") != "start":
        raise InputError(str(path), "does not begin with a start record", 1, "not an owlsplan journal")
    return records, complete


def read_journal(run_dir: Path) -> list[Record]:
    """The records of a run's journal up to its last complete line."""
    return _read(journal_path(run_dir))[0]


# ------------------------------------------------------------- summary ----
class RunStatus(Enum):
    DONE = "done"  # the mission completed
    FAILED = "failed"  # it cannot be completed (or the run was cut off); `reason` says why


@dataclass(frozen=True)
class RunSummary:
    """How a run went; times in ticks, latencies in wall seconds."""

    status: RunStatus
    reason: str
    makespan: int  # sim time when the run ended
    first_planned: int | None  # makespan of the first plan
    replans: int
    latency_median: float
    latency_max: float
    succeeded: int
    failed: int
    refused: int
    tick: float = 0.1
    kept: int = 0  # rounds that kept the plan (results as planned) instead of replanning

    def __post_init__(self) -> None:
        if self.status is RunStatus.FAILED and not self.reason:
            raise ValueError("a FAILED run summary needs a reason")

    @property
    def ok(self) -> bool:
        return self.status is RunStatus.DONE

    def to_json(self) -> Record:
        out = asdict(self) | {"status": self.status.value}
        out["makespan_s"] = round(self.makespan * self.tick, 3)
        fp = self.first_planned
        out["first_planned_s"] = None if fp is None else round(fp * self.tick, 3)
        return out

    @classmethod
    def from_json(cls, data: Record) -> RunSummary:
        fields = {k: v for k, v in data.items() if k in cls.__dataclass_fields__}
        return cls(**fields | {"status": RunStatus(data["status"])})


INTERRUPTED = "the journal has no end record: the run was interrupted (continue it with --resume)"


def summarize(records: list[Record], status: RunStatus | None = None, reason: str = "",
              now: int | None = None) -> RunSummary:
    """The run summary from journal records; status, reason and end time from the end record if not given."""
    end = next((r for r in reversed(records) if r["type"] == "end"), None)
    if status is None:
        status = RunStatus(end["summary"]["status"]) if end else RunStatus.FAILED
        reason = end["summary"]["reason"] if end else INTERRUPTED
        now = end["t"] if end else None
    results = [r for r in records if r["type"] == "result"]
    if now is None:
        now = max((r["end"] for r in results), default=0)
    plans = [r for r in records if r["type"] == "plan" and r["kind"] != "keep"]
    kept = sum(1 for r in records if r["type"] == "plan" and r["kind"] == "keep")
    latencies = [p["latency_s"] for p in plans if p.get("searched")] or [0.0]
    first = next((p["makespan"] for p in plans if p["steps"]), None)
    counts = Counter(r["status"] for r in results)
    return RunSummary(status, reason, now, first, max(0, len(plans) - 1),
                      round(statistics.median(latencies), 4), round(max(latencies), 4),
                      counts["succeeded"], counts["failed"], counts["refused"],
                      records[0].get("tick_seconds", 0.1), kept)


# ------------------------------------------------------------ for people --
def _short(uri: str | None) -> str:
    return str(uri).rsplit("#", 1)[-1].rsplit("/", 1)[-1] if uri else "-"


def _call(step: Record) -> str:
    """DetectDrink(empty_1, side_table_1): the step's individual arguments other than its robot."""
    args = [_short(v) for _, v, dt in step["args"] if dt is None and v != step["robot"]]
    args += [repr(v) for _, v, dt in step["args"] if dt is not None]
    return f"{step['name']}({', '.join(args)})"


def record_line(record: Record, tick: float) -> str | None:
    """One line of live run output for a record (None: not shown)."""
    t, kind = f"{record.get('t', 0) * tick:8.1f} s", record["type"]
    if kind == "dispatch":
        return f"{t}  {_short(record['step']['robot']):8} start     {_call(record['step'])}"
    if kind == "result":
        why = f": {record['message']}" if record["message"] else ""
        span = f"{record['start'] * tick:.1f}-{record['end'] * tick:.1f} s"
        return f"{t}  {_short(record['step']['robot']):8} {record['status']:9} {_call(record['step'])} " \
               f"[{span}]{why}"
    if kind == "replan":
        return f"{t}  replan: {record['why']}"
    if kind == "degrade":
        return f"{t}  degraded goal: {record['goal']} (dropped: {'; '.join(record['reasons'])})"
    if kind == "horizon":
        return f"{t}  horizon: {record['branches']} top-level branches at a time ({record['why']})"
    if kind == "resume":
        return f"{t}  resumed after {record['results']} journaled results"
    if kind == "plan" and record["kind"] == "plan":
        note = f"; {record['note']}" if record["note"] else ""
        return f"{t}  plan: {len(record['steps'])} steps to t={record['makespan'] * tick:.1f} s " \
               f"({record['planner']}, {record['latency_s']:.2f} s){note}"
    if kind == "plan":
        return f"{t}  {record['kind']}: {record['note']}"
    return None


def summary_lines(summary: RunSummary) -> list[str]:
    """The closing lines of a run's output."""
    tick = summary.tick
    head = "mission done" if summary.ok else f"mission cannot be completed: {summary.reason}"
    planned = "n/a" if summary.first_planned is None else f"{summary.first_planned * tick:.1f} s"
    return [head,
            f"executed makespan {summary.makespan * tick:.1f} s (first plan: {planned}); steps: "
            f"{summary.succeeded} succeeded, {summary.failed} failed, {summary.refused} refused",
            f"replans {summary.replans} (plan kept {summary.kept}x: results as planned); replanning latency "
            f"median {summary.latency_median:.2f} s, "
            f"max {summary.latency_max:.2f} s (wall time; sim time paused while planning)"]
