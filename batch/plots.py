"""Scaling plots of a benchmark (PNG, matplotlib Agg): one line per planner/encoding, per family.

x is the instance size (robots + locations + objects); only solved cells
give points, so a line stops where its planner stopped solving.
"""

from __future__ import annotations

import logging
from collections import defaultdict
from pathlib import Path
from typing import Any

from batch.results import SOLVED

log = logging.getLogger(__name__)

METRICS = {  # file stem -> (row field, axis label, log scale)
    "plan-time": ("plan_s", "planning time (s)", True),
    "first-plan": ("first_plan_s", "time to the first plan (s)", True),
    "gap": ("gap", "makespan gap to the lower bound", False),
}


def _series(rows: list[dict[str, Any]], field: str) -> Series:
    """Label (planner/encoding) -> sorted (size, value) points of solved cells."""
    series: dict[str, list[tuple[int, float]]] = defaultdict(list)
    for r in rows:
        if r["status"] in SOLVED and r.get(field) is not None and r.get("instance_size") is not None:
            label = r["planner"] if r["encoding"] == "-" else f"{r['planner']}/{r['encoding']}"
            series[label].append((r["instance_size"], r[field]))
    return {k: sorted(v) for k, v in sorted(series.items())}


Series = dict[str, list[tuple[int, float]]]


def _plot(series: Series, title: str, label: str, log_y: bool, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for name, points in series.items():
        ax.plot([p[0] for p in points], [p[1] for p in points], marker="o", label=name)
    if log_y and any(p[1] > 0 for pts in series.values() for p in pts):
        ax.set_yscale("log")
    ax.set(title=title, xlabel="instance size (robots + locations + objects)", ylabel=label)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_plots(rows: list[dict[str, Any]], folder: Path) -> list[Path]:
    """Write <metric>-<family>.png for every family with solved cells; the paths written."""
    written = []
    for family in sorted({r["family"] for r in rows}):
        mine = [r for r in rows if r["family"] == family]
        for stem, (field, label, log_y) in METRICS.items():
            series = _series(mine, field)
            if not series:
                continue
            path = Path(folder) / f"{stem}-{family}.png"
            _plot(series, f"{family}: {label}", label, log_y, path)
            written.append(path)
            log.info("wrote %s", path)
    return written
