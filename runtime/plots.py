"""Pictures of a run from its journal records alone: robot trajectories (top-down) and an executed Gantt."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from runtime.journal import Record, summarize


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # headless: files only
    import matplotlib.pyplot as plt

    return plt


def trails(records: list[Record]) -> dict[str, list[tuple[float, float]]]:
    """Robot URI -> (x, y) samples in time order, from the journal's observe records."""
    out: dict[str, dict[int, tuple[float, float]]] = {}
    for r in records:
        for robot, samples in r.get("trail", {}).items() if r["type"] == "observe" else ():
            for tick, x, y, _ in samples:
                out.setdefault(robot, {})[tick] = (x, y)
    return {robot: [xy for _, xy in sorted(by_tick.items())] for robot, by_tick in out.items()}


def _draw_layout(ax, layout: dict[str, Any]) -> None:
    """Locations (labelled squares) and the objects placed at them (dots beside)."""
    for name, (x, y) in layout["locations"].items():
        ax.plot(x, y, "s", color="0.6", markersize=9)
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(6, 6), fontsize=7)
    placed: dict[str, int] = {}
    for obj, loc in sorted(layout["objects"].items()):
        if loc not in layout["locations"]:
            continue
        x, y = layout["locations"][loc]
        n = placed[loc] = placed.get(loc, 0) + 1
        ax.plot(x + 0.12 * n, y - 0.15, "o", color="tab:orange", markersize=4)
        ax.annotate(obj, (x + 0.12 * n, y - 0.15), textcoords="offset points", xytext=(0, -8 * n),
                    fontsize=5, color="tab:orange")


def write_trajectories(records: list[Record], path: Path) -> Path:
    """Top-down PNG of robot trajectories with locations and objects."""
    plt = _pyplot()
    layout = records[0]["layout"]
    fig, ax = plt.subplots(figsize=(8, 6.5))
    _draw_layout(ax, layout)
    cmap = plt.get_cmap("tab10")
    for i, (robot, xy) in enumerate(sorted(trails(records).items())):
        xs, ys = zip(*xy, strict=True)
        name = layout["robots"].get(robot, robot.rsplit("#", 1)[-1])
        ax.plot(xs, ys, "-", color=cmap(i % 10), linewidth=1.5, label=name)
        ax.plot(xs[0], ys[0], "^", color=cmap(i % 10), markersize=8)
        ax.plot(xs[-1], ys[-1], "*", color=cmap(i % 10), markersize=10)
    summary = summarize(records)
    ax.set_title(f"{records[0]['goal'].rsplit('#', 1)[-1]}: {summary.status.value}, "
                 f"{summary.makespan * summary.tick:.1f} s (start ^, end *)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def executed_gantt_doc(records: list[Record]) -> dict[str, Any]:
    """The executed steps as a document for runtime.report.write_gantt, grouped by outcome."""
    start, tick = records[0], records[0].get("tick_seconds", 0.1)
    steps = [{"robot_name": (r["step"]["robot"] or "").rsplit("#", 1)[-1] or None,
              "start_s": r["start"] * tick, "duration_s": (r["end"] - r["start"]) * tick,
              "name": r["step"]["name"], "composite": r["status"]}
             for r in records if r["type"] == "result"]
    summary = summarize(records)
    return {"goal": start["goal"], "steps": steps, "planner": start["planner"] + " (executed)",
            "encoding": start["encoding"], "makespan": {"seconds": summary.makespan * tick}}
