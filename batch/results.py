"""The results log: OUT/results.jsonl, one JSON line per finished cell, plus the matrix it belongs to.

Every line is flushed and fsynced before the next cell is counted, so a
killed batch loses at most the line being written. Readers stop at the last
line that ends in a newline; `open_log` cuts an incomplete tail before
appending. OUT/matrix.json keeps the cells of the batch so `--resume OUT`
can run the rest without the original command line.
"""

from __future__ import annotations

import json
import logging
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

from batch.matrix import Cell
from compiler.errors import InputError

log = logging.getLogger(__name__)

FORMAT = "owlsplan-bench/1"
RESULTS = "results.jsonl"
MATRIX = "matrix.json"
SOLVED = ("solved", "optimal")  # the statuses of a line with a plan


def provenance() -> dict[str, Any]:
    """Where and by what a line was written (the cell's planner version is added by the cell)."""
    from compiler import __version__

    return {"tool": f"owlsplan {__version__}", "command": sys.argv[1:], "machine": platform.node(),
            "platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
            "time": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def result_line(cell: Cell, record: dict[str, Any]) -> dict[str, Any]:
    """One results line: the cell, its figures, and provenance."""
    return {"format": FORMAT, "key": cell.key, "instance": cell.instance.id, "family": cell.instance.family,
            "params": dict(cell.instance.params), "seed": cell.instance.seed, "planner": cell.planner,
            "encoding": cell.encoding, "timeout": cell.timeout, "improve": cell.improve,
            "memory_mb": cell.memory_mb,
            "inputs": list(cell.inputs), **record, "provenance": provenance()}


def read_results(folder: Path) -> list[dict[str, Any]]:
    """Every complete line of folder/results.jsonl (none if there is no log yet)."""
    path = Path(folder) / RESULTS
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    complete = text[: text.rfind("\n") + 1]
    lines = []
    for number, line in enumerate(complete.splitlines(), 1):
        try:
            lines.append(json.loads(line))
        except json.JSONDecodeError:
            raise InputError(str(path), "not a JSON line", number,
                             "remove the line or run a fresh --out") from None
    return lines


def finished(folder: Path) -> dict[str, dict[str, Any]]:
    """The line of each cell that already has one, by key."""
    return {line["key"]: line for line in read_results(folder)}


class ResultLog:
    """Append-only writer of results lines; durable line by line."""

    def __init__(self, folder: Path):
        self.path = Path(folder) / RESULTS
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._cut_tail()
        self._file = open(self.path, "a", encoding="utf-8")  # kept open: one line per finished cell

    def _cut_tail(self) -> None:
        """Drop an incomplete last line (the batch was killed while writing it)."""
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end != len(data):
            log.warning("%s: dropping an incomplete last line", self.path)
            with open(self.path, "r+b") as f:
                f.truncate(end)

    def append(self, line: dict[str, Any]) -> None:
        self._file.write(json.dumps(line) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


def save_matrix(folder: Path, cells: list[Cell]) -> None:
    """Write folder/matrix.json: the batch's cells, for --resume."""
    folder.mkdir(parents=True, exist_ok=True)
    doc = {"format": "owlsplan-bench-matrix/1", **provenance(), "cells": [c.to_json() for c in cells]}
    tmp = folder / (MATRIX + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n", encoding="utf-8")
    tmp.replace(folder / MATRIX)


def load_matrix(folder: Path) -> list[Cell]:
    """The cells saved by an earlier batch in folder."""
    path = Path(folder) / MATRIX
    if not path.exists():
        raise InputError(str(path), "no benchmark matrix here",
                         hint="give the --out folder of an earlier bench")
    return [Cell.from_json(c) for c in json.loads(path.read_text(encoding="utf-8"))["cells"]]
