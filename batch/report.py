"""`owlsplan bench report DIR`: the results as one row per cell, baseline ratios, a markdown table.

Baseline ratios compare each planner cell with the `baseline` cell of the
same instance (both solved): `time_ratio` = baseline planning time /
planner planning time (how many times faster the planner was),
`makespan_ratio` = baseline makespan / planner makespan (how many times
shorter the planner's plan is). Rows of every planner, owlsplan's own
(batch.pseudo: greedy, auto) included, show the time to the first plan and
the makespan before local search where the cell recorded them.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from batch.pseudo import BASELINE
from batch.results import SOLVED, read_results
from compiler.errors import InputError

log = logging.getLogger(__name__)

REPORT = "report.md"
COLUMNS = ("instance", "size", "planner", "encoding", "status", "compile s", "first plan s", "plan s",
           "polished from s", "makespan s", "gap", "valid", "peak MB", "baseline time x",
           "baseline makespan x")
TERMINAL_COLUMNS = ("instance", "planner", "encoding", "status", "first plan s", "plan s", "makespan s",
                    "gap", "baseline time x", "baseline makespan x")
ONE_DIGIT = ("polished from s", "makespan s", "peak MB")


@dataclass
class Report:
    """What `bench report` produced: the table rows, the markdown text and the files written."""

    rows: list[dict[str, Any]]
    markdown: str
    files: list[Path]


def _ratio(top: float | None, bottom: float | None) -> float | None:
    return round(top / bottom, 2) if top is not None and bottom else None


def instance_sizes(lines: list[dict[str, Any]]) -> dict[str, int]:
    """Instance id -> its size (robots + locations + objects), from any cell that compiled it."""
    return {ln["instance"]: ln["instance_size"] for ln in lines if ln.get("instance_size") is not None}


def with_ratios(lines: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The lines (latest per cell), each with its instance size and baseline ratios."""
    latest = {ln["key"]: ln for ln in lines}
    sizes = instance_sizes(list(latest.values()))
    base = {ln["instance"]: ln for ln in latest.values()
            if ln["planner"] == BASELINE and ln["status"] in SOLVED}
    rows = []
    for ln in latest.values():
        row = {**ln, "instance_size": sizes.get(ln["instance"]), "time_ratio": None, "makespan_ratio": None}
        ref = base.get(ln["instance"])
        if ref is not None and ln["planner"] != BASELINE and ln["status"] in SOLVED:
            row["time_ratio"] = _ratio(ref.get("plan_s"), ln.get("plan_s"))
            row["makespan_ratio"] = _ratio(ref.get("makespan"), ln.get("makespan"))
        rows.append(row)
    return sorted(rows, key=lambda r: (r["family"], r["instance_size"] or 0, r["instance"], r["planner"],
                                       r["encoding"]))


def _cell(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def table_cells(row: dict[str, Any], columns: tuple[str, ...] = COLUMNS) -> list[str]:
    """One row's cells for the given columns (shared by the markdown and the terminal table)."""
    gap = f"{row['gap'] * 100:.0f}%" if row.get("gap") is not None else "-"
    values = [row["instance"], row.get("instance_size"), row["planner"], row["encoding"], row["status"],
              row.get("compile_s"), row.get("first_plan_s"), row.get("plan_s"), row.get("polished_from_s"),
              row.get("makespan_s"), gap, row.get("valid"), row.get("peak_mb"), row.get("time_ratio"),
              row.get("makespan_ratio")]
    digits = [1 if name in ONE_DIGIT else 2 for name in COLUMNS]
    shown = dict(zip(COLUMNS, (_cell(v, d) for v, d in zip(values, digits, strict=True)), strict=True))
    return [shown[c] for c in columns]


def markdown(rows: list[dict[str, Any]]) -> str:
    """A markdown table, one row per cell."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    lines += ["| " + " | ".join(table_cells(r)) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_report(folder: Path) -> Report:
    """Write folder/report.md and the PNG plots from folder/results.jsonl."""
    from batch.plots import write_plots

    folder = Path(folder)
    lines = read_results(folder)
    if not lines:
        raise InputError(str(folder / "results.jsonl"), "no benchmark results",
                         "run `owlsplan bench ... --out DIR` first")
    rows = with_ratios(lines)
    text = (f"# Benchmark results ({len(rows)} cells)\n\n" + markdown(rows)
            + "\nbaseline time x = baseline planning time / planner planning time; "
              "baseline makespan x = baseline makespan / planner makespan (same instance); "
              "polished from s = the makespan before local search.\n")
    path = folder / REPORT
    path.write_text(text, encoding="utf-8")
    return Report(rows, text, [path, *write_plots(rows, folder)])
