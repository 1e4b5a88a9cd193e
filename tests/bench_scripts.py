"""The scripts of bench/, imported by path for their tests.

bench/ itself cannot go on sys.path: its bench/sim.py would shadow the sim
package.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCH = Path(__file__).resolve().parent.parent / "bench"


def load_bench(name: str) -> ModuleType:
    """bench/<name>.py as the module owlsplan_bench_<name>."""
    spec = importlib.util.spec_from_file_location(f"owlsplan_bench_{name}", BENCH / f"{name}.py")
    assert spec is not None and spec.loader is not None, name
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while the class is built
    spec.loader.exec_module(module)
    return module
