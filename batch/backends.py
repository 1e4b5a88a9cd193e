"""Execution backends: where the cells' containment runs (`local` thread pool or a `dask` cluster).

Either way each cell is `batch.cell.run_cell` on the cell's JSON; the heavy
work is in the cell's own subprocess, so local threads suffice and Dask
workers (daemonic processes) never fork planners themselves. Backends
yield (cell, record) as cells finish, or (cell, exception) when the backend
could not run one (those cells get no line and are retried by --resume).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Any

from batch.cell import run_cell, stop_running
from batch.matrix import Cell
from compiler.errors import UsageError

log = logging.getLogger(__name__)

Outcome = tuple[Cell, dict[str, Any] | BaseException]


def _local(cells: list[Cell], jobs: int = 1, address: str = "") -> Iterator[Outcome]:
    """Run cells on this machine, `jobs` at a time (default 1: planners use the cores)."""
    if jobs < 1:
        raise UsageError(f"--jobs {jobs}: give at least 1")
    with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="bench-cell") as pool:
        futures = {pool.submit(run_cell, c.to_json()): c for c in cells}
        try:
            for future in as_completed(futures):
                error = future.exception()
                yield futures[future], error if error is not None else future.result()
        except BaseException:  # interrupted (Ctrl-C) or abandoned: cells run in sessions of their own
            pool.shutdown(wait=False, cancel_futures=True)
            stop_running()
            raise


def _dask(cells: list[Cell], jobs: int = 1, address: str = "") -> Iterator[Outcome]:
    """Submit every cell to the Dask scheduler at `address`; collect them as they finish."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError as err:
        raise UsageError(f"--dask needs dask.distributed ({err}; pip install 'owlsplan[dask]')") from None
    if not address:
        raise UsageError("--dask needs the scheduler address, e.g. tcp://scheduler:8786")
    try:
        client = Client(address, timeout="20s")
    except OSError as err:
        raise UsageError(f"--dask {address}: cannot reach the scheduler ({err})") from None
    with client:
        futures = {client.submit(run_cell, c.to_json(), pure=False): c for c in cells}
        for future in dask_completed(list(futures)):
            error = future.exception()
            yield futures[future], error if error is not None else future.result()


BACKENDS: dict[str, Callable[..., Iterator[Outcome]]] = {"local": _local, "dask": _dask}


def create_backend(name: str) -> Callable[..., Iterator[Outcome]]:
    """The backend called `name`: a function (cells, jobs=, address=) -> iterator of outcomes."""
    if name not in BACKENDS:
        raise UsageError(f"unknown bench backend {name!r} (known: {', '.join(BACKENDS)})")
    return BACKENDS[name]
