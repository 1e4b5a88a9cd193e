"""One benchmark batch: generate instances, skip finished cells, run the rest, log every line.

`run_bench` is what the CLI calls; it reports progress through a listener
and returns a summary; it never prints.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from batch.backends import create_backend
from batch.matrix import Cell, with_inputs
from batch.results import ResultLog, finished, load_matrix, result_line, save_matrix
from compiler.errors import UsageError

log = logging.getLogger(__name__)

Listener = Callable[[Cell, dict[str, Any] | None], None]  # None: the backend could not run the cell


@dataclass
class BenchSummary:
    """What one batch did: lines written now, cells skipped as finished, cells that could not run."""

    out: Path
    total: int
    written: list[dict[str, Any]] = field(default_factory=list)
    skipped: int = 0
    failed: list[tuple[str, str]] = field(default_factory=list)  # (cell key, why)

    @property
    def complete(self) -> bool:
        return not self.failed


LIMITS = ("timeout", "improve", "memory_mb")  # a finished line counts for a cell only under the same limits


def pending(cells: list[Cell], out: Path) -> tuple[list[Cell], int]:
    """The cells without a results line in out, and how many were skipped.

    A line written under other limits (e.g. an earlier --timeout) would mix
    two settings in one table, so it is an error, not a finished cell.
    """
    done = finished(out)
    for cell in cells:
        line = done.get(cell.key)
        changed = [k for k in LIMITS if line is not None and k in line and line[k] != getattr(cell, k)]
        if changed:
            k = changed[0]
            raise UsageError(f"{out}: cell {cell.key} finished with {k} {line[k]}, this run asks "
                             f"{getattr(cell, k)}: give a fresh --out folder, or the same limits to resume")
    todo = [c for c in cells if c.key not in done]
    return todo, len(cells) - len(todo)


def _quiet(cell: Cell, record: dict[str, Any] | None) -> None:
    """The default listener: nothing to show."""


def run_bench(cells: list[Cell], out: Path, backend: str = "local", jobs: int = 1, address: str = "",
              listener: Listener = _quiet, started: Callable[[int], None] | None = None) -> BenchSummary:
    """Run every cell of the matrix that has no line in out yet; append one line per finished cell."""
    out = Path(out).resolve()
    cells = with_inputs(cells, out)
    todo, skipped = pending(cells, out)  # before the matrix is saved: a refused batch changes nothing
    save_matrix(out, cells)
    summary = BenchSummary(out, len(cells), skipped=skipped)
    log.info("bench: %d cells, %d finished before, %d to run", len(cells), skipped, len(todo))
    if started is not None:
        started(len(todo))
    results = ResultLog(out)
    try:
        for cell, outcome in create_backend(backend)(todo, jobs=jobs, address=address):
            if isinstance(outcome, BaseException):
                summary.failed.append((cell.key, f"{type(outcome).__name__}: {outcome}"))
                listener(cell, None)
                continue
            line = result_line(cell, outcome)
            results.append(line)
            summary.written.append(line)
            listener(cell, line)
    finally:
        results.close()
    return summary


def resume_bench(out: Path, **options: Any) -> BenchSummary:
    """Continue the batch saved in out with the cells it has not finished."""
    return run_bench(load_matrix(out), out, **options)
