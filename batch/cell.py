"""Run ONE cell in its own contained process: `python -m batch.cell CELL.json RESULT.json`.

The child leads a fresh session (so a process group of its own), sets its
address-space limit first thing, and writes its figures to RESULT.json. The
parent samples the memory of the child's process tree, enforces a hard
wall-clock limit and, whatever happens, kills every process group the tree
used (planners fork solver children that lead groups of their own and start
servers). A child that dies or hangs becomes a `crash`/`memout`/`timeout`
record; nothing it does can take the batch down.
"""

from __future__ import annotations

import json
import logging
import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from batch.matrix import Cell
from batch.measure import failure, is_memout
from batch.pseudo import not_taken

log = logging.getLogger(__name__)

POLL_S = 0.2  # memory sampling and liveness interval
# numeric libraries imported by unified-planning start a thread per core, each reserving address
# space; under the cell's RLIMIT_AS OpenBLAS then aborts the import (with SIGINT) instead of failing cleanly
SINGLE_THREADED = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _psutil():
    """psutil, or None (then only the child's own group is killed and memory comes from rusage)."""
    try:
        import psutil
    except ImportError as err:
        log.warning("bench: psutil missing (%s): planner groups are not tracked, memory not sampled", err)
        return None
    return psutil


class _Tree:
    """The child's process tree as last seen: pids, their process groups, peak memory."""

    def __init__(self, pid: int):
        self.psutil = _psutil()
        self.root = self.psutil.Process(pid) if self.psutil else None
        self.groups: set[int] = {pid}
        self.peak_tree_mb = 0.0  # child and descendants
        self.peak_planner_mb = 0.0  # descendants only: the planner processes

    def sample(self) -> None:
        """Record the tree's groups and resident memory now."""
        psutil = self.psutil
        if psutil is None:
            return
        try:
            procs = [self.root, *self.root.children(recursive=True)]
        except psutil.Error:
            return
        rss = {}
        for p in procs:
            try:
                rss[p.pid] = p.memory_info().rss / 2**20
                self.groups.add(os.getpgid(p.pid))
            except (psutil.Error, ProcessLookupError):
                continue
        self.peak_tree_mb = max(self.peak_tree_mb, sum(rss.values()))
        self.peak_planner_mb = max(self.peak_planner_mb, sum(v for k, v in rss.items() if k != self.root.pid))

    def kill(self) -> None:
        """Kill every process group the tree was seen to use (never our own)."""
        own = os.getpgid(0)
        for group in self.groups - {own}:
            try:
                os.killpg(group, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


_LIVE: set[_Tree] = set()  # cells running in this process, for stop_running
_LIVE_LOCK = threading.Lock()


def stop_running() -> None:
    """Kill every cell this process is running (the batch is being interrupted)."""
    with _LIVE_LOCK:
        trees = list(_LIVE)
    for tree in trees:
        tree.kill()


def _wait(proc: subprocess.Popen, tree: _Tree, limit: float) -> bool:
    """Sample until the child exits or the limit passes; whether it exited in time."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        tree.sample()
        try:
            proc.wait(timeout=POLL_S)
            return True
        except subprocess.TimeoutExpired:
            continue
    return False


def _spawn(cell: Cell, work: Path) -> subprocess.Popen:
    """Start the child in a new session; its stderr goes to a file for crash reports."""
    (work / "cell.json").write_text(json.dumps(cell.to_json()), encoding="utf-8")
    # its temporary files (the planner child's work folder) go under `work`, removed even after a hard kill
    env = {**SINGLE_THREADED, **os.environ, "TMPDIR": str(work)}
    with open(work / "stderr.txt", "wb") as err:
        return subprocess.Popen(
            [sys.executable, "-m", "batch.cell", str(work / "cell.json"), str(work / "result.json")],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True, env=env)


def _died(cell: Cell, exitcode: int, stderr: str) -> dict[str, Any]:
    """The record of a child that ended without writing its figures."""
    tail = stderr.strip().splitlines()[-1:] or [""]
    status = "memout" if is_memout(stderr) else "crash"
    return {"status": status, "message": f"cell process exited with code {exitcode}: {tail[0][:300]}"}


def _collect(cell: Cell, work: Path, proc: subprocess.Popen, in_time: bool) -> dict[str, Any]:
    """The child's record, or one saying why there is none."""
    result = work / "result.json"
    if not in_time:
        return {"status": "timeout", "message": f"cell killed after its hard limit of {cell.wall_limit:g} s"}
    if proc.returncode == 0 and result.exists():
        return json.loads(result.read_text(encoding="utf-8"))
    return _died(cell, proc.returncode, (work / "stderr.txt").read_text(encoding="utf-8", errors="replace"))


def run_cell(doc: dict[str, Any]) -> dict[str, Any]:
    """Run one cell (given as JSON, so any backend can ship it) and return its result record."""
    cell = Cell.from_json(doc)
    if not cell.applicable:
        why = cell.refusal or not_taken(cell.planner, cell.encoding)  # matrices saved before refusals
        return {"status": "n/a", "message": why}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="owlsplan-cell-") as tmp:
        proc = _spawn(cell, Path(tmp))
        tree = _Tree(proc.pid)
        with _LIVE_LOCK:
            _LIVE.add(tree)
        try:
            in_time = _wait(proc, tree, cell.wall_limit)
        finally:
            tree.kill()
            proc.wait()
            with _LIVE_LOCK:
                _LIVE.discard(tree)
        record = _collect(cell, Path(tmp), proc, in_time)
    record["wall_s"] = round(time.perf_counter() - t0, 3)
    record["peak_mb"] = max(record.get("peak_mb") or 0.0, round(tree.peak_planner_mb, 1))
    record["peak_cell_mb"] = round(tree.peak_tree_mb, 1)
    return record


def _limit_memory(megabytes: int) -> None:
    """Cap this process's address space (inherited by the planner processes it starts)."""
    size = megabytes * 2**20
    resource.setrlimit(resource.RLIMIT_AS, (size, size))


def _orphan_watch(parent: int) -> None:
    """Kill this cell's whole tree once its parent is gone (a batch killed with SIGKILL)."""
    while os.getppid() == parent:
        time.sleep(1.0)
    tree = _Tree(os.getpid())
    tree.sample()
    tree.kill()  # the planner's groups (never its own: that one goes last, with this process)
    os.killpg(0, signal.SIGKILL)


def main(argv: list[str]) -> int:
    """Child entry: read the cell, measure it, write the record; exit code 0 when written."""
    cell = Cell.from_json(json.loads(Path(argv[0]).read_text(encoding="utf-8")))
    _limit_memory(cell.memory_mb)
    threading.Thread(target=_orphan_watch, args=(os.getppid(),), daemon=True).start()
    logging.basicConfig(level=logging.WARNING, stream=sys.stderr)
    from batch.measure import measure

    try:
        record = measure(cell)
    except Exception as err:  # noqa: BLE001 - whatever measure's own handling missed: a cell reports
        record = failure(err)
    Path(argv[1]).write_text(json.dumps(record), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
