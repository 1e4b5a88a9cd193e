"""Keep PyBullet's C-level prints off stdout (stdout is reserved for --json)."""

from __future__ import annotations

import ctypes
import importlib
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType

_LIBC = ctypes.CDLL(None)


@contextmanager
def quiet_stdout() -> Iterator[None]:
    """Point file descriptor 1 at /dev/null; C printf buffers are flushed before it comes back."""
    sys.stdout.flush()
    saved, null = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    try:
        yield
    finally:
        _LIBC.fflush(None)  # what pybullet printed must land in /dev/null, not after the restore
        os.dup2(saved, 1)
        os.close(saved)
        os.close(null)


def pybullet() -> ModuleType:
    """Import pybullet without its build-time banner on stdout."""
    with quiet_stdout():
        return importlib.import_module("pybullet")
