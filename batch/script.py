"""What the bench scripts that run cells share (bench/plan.py, bench/optimum.py, bench/greedy_speed.py).

Party sizes read from --sizes, a progress line on stderr per finished cell, the one-clause account of a
cell without a plan, and running in the --out folder (or a temporary one)
with a usage or input error as one line and exit code 2.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from batch.bench import run_bench
from batch.matrix import Cell
from batch.results import SOLVED, read_results
from compiler.errors import OwlsError, UsageError


def parse_sizes(text: str) -> list[tuple[int, int]]:
    """(robots, guests) per `RxG` item of a comma-separated list; UsageError naming a bad item."""
    sizes = []
    for item in filter(None, (part.strip() for part in text.split(","))):
        robots, sep, guests = item.partition("x")
        if not (sep and robots.isdigit() and guests.isdigit()):
            raise UsageError(f"--sizes {item!r}: expected ROBOTSxGUESTS, e.g. 4x12")
        sizes.append((int(robots), int(guests)))
    if not sizes:
        raise UsageError("--sizes: give at least one ROBOTSxGUESTS, e.g. 2x4")
    return sizes


def failure(line: dict[str, Any] | None, width: int = 90) -> str:
    """What a cell without a plan says: its status and why, the message cut to `width` characters."""
    if line is None:
        return "could not run (the backend failed; rerun with the same --out)"
    message = " ".join(str(line.get("message") or "").split())
    return f"{line['status']}: {message[:width]}" if message else line["status"]


class Progress:
    """One stderr line per finished cell: count, elapsed time, the cell (as `label` names it), the outcome."""

    def __init__(self, script: str, label: Callable[[Cell], str], stream=None) -> None:
        self.script, self.label, self.stream = script, label, stream or sys.stderr
        self.total, self.done, self.t0 = 0, 0, time.monotonic()

    def started(self, total: int) -> None:
        self.total = total
        self.stream.write(f"{self.script}: {total} cell{'' if total == 1 else 's'} to run, one at a time\n")

    def finished(self, cell: Cell, line: dict[str, Any] | None) -> None:
        self.done += 1
        what = failure(line) if line is None or line["status"] not in SOLVED else \
            f"{line['status']}, makespan {line['makespan_s']:.1f} s in {line['plan_s']:.2f} s"
        self.stream.write(f"[{self.done}/{self.total} {time.monotonic() - self.t0:6.0f} s] "
                          f"{self.label(cell)} {cell.planner}/{cell.encoding}: {what}\n")
        self.stream.flush()


def run_cells(script: str, cells: list[Cell], out: Path, label: Callable[[Cell], str]) -> tuple[bool, dict]:
    """Run the cells without a line in `out`, a progress line each; whether every cell ran, and every
    line of `out` by cell key."""
    progress = Progress(script, label)
    ran = run_bench(cells, out, listener=progress.finished, started=progress.started)
    return ran.complete, {line["key"]: line for line in read_results(out)}


def run_in(script: str, out: Path | None, run: Callable[[Path], int]) -> int:
    """`run(folder)` in `out` (resolved), else in a temporary folder; an OwlsError is one line, exit 2."""
    try:
        if out is not None:
            return run(out.resolve())
        with tempfile.TemporaryDirectory(prefix=f"owlsplan-{Path(script).stem}-") as tmp:
            return run(Path(tmp))
    except OwlsError as err:
        sys.stderr.write(f"{script}: {err}\n")
        return 2
