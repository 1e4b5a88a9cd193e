"""Show plans: a JSON document (docs/formats.md), a table per robot, a Gantt chart."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from compiler import __version__
from compiler import model as m
from compiler.pipeline import local_name
from runtime.plan import PlanStep
from runtime.planning import BOUND_PROOF, PlanResult


def _value(c: m.Const) -> Any:
    return local_name(str(c.value)) if c.is_individual else c.value


def construct_owners(model: m.ProcessModel) -> dict[str, str]:
    """Construct URI -> name of the composite process whose body holds it."""
    owners: dict[str, str] = {}
    for proc in model.composite:
        if proc.body is not None:
            for c in m.walk(proc.body):
                owners.setdefault(c.uri, proc.name)
    return owners


def _composite_of(step: PlanStep, owners: dict[str, str]) -> str:
    """The innermost composite process a step came from (for grouping and colour)."""
    for uri in reversed(step.path):
        if uri in owners:
            return owners[uri]
    return "-"


def step_json(step: PlanStep, model: m.ProcessModel, tick: float, owners: dict[str, str]) -> dict[str, Any]:
    proc = model.processes.get(step.process)
    names = {p.uri: p.name for p in proc.parameters} if proc else {}
    return {
        "start": step.start, "duration": step.duration, "end": step.end,
        "start_s": round(step.start * tick, 3), "duration_s": round(step.duration * tick, 3),
        "process": step.process, "name": proc.name if proc else local_name(step.process),
        "robot": step.robot, "robot_name": local_name(step.robot) if step.robot else None,
        "args": {names.get(uri, local_name(uri)): _value(v) for uri, v in step.args},
        "composite": _composite_of(step, owners), "path": list(step.path),
    }


def plan_json(result: PlanResult) -> dict[str, Any]:
    """The plan document printed by `plan --json` (format in docs/formats.md)."""
    plan, comp, tick = result.plan, result.compilation, result.plan.tick
    owners = construct_owners(comp.model)
    return {
        "format": "owlsplan-plan/1",
        "tool": f"owlsplan {__version__}", "command": sys.argv[1:], "inputs": comp.model.sources,
        "goal": comp.goal.process,
        "goal_inputs": {local_name(u): _value(v) for u, v in comp.goal.inputs if isinstance(v, m.Const)},
        "encoding": plan.encoding, "planner": plan.planner, "optimal": result.optimal,
        "optimal_by": result.proof or None,
        "validated": True, "tick_seconds": tick,
        "makespan": {"ticks": plan.makespan, "seconds": round(plan.makespan * tick, 3)},
        "lower_bound": {"ticks": result.bound.ticks, "seconds": round(result.bound.ticks * tick, 3),
                        "chain": result.bound.chain, "work": result.bound.work},
        "gap": round(result.gap, 4) if result.bound.ticks > 0 else None,
        "robots_used": sorted(local_name(r) for r in plan.robots),
        "busy_ticks": plan.busy_time, "planning_seconds": round(result.planning_seconds, 3),
        "first_plan_seconds": _first_plan_seconds(result),
        "polished_from": None if result.polished_from is None else {
            "ticks": result.polished_from, "seconds": round(result.polished_from * tick, 3)},
        "steps": [step_json(s, comp.model, tick, owners) for s in plan.steps],
        "attempts": [{"planner": a.planner, "status": a.status.value, "seconds": round(a.seconds, 3),
                      "first_plan_seconds": _rounded(a.extra.get("first_plan_seconds")),
                      "message": a.message} for a in result.attempts],
        "notes": result.notes,
    }


def _rounded(seconds: float | None) -> float | None:
    return None if seconds is None else round(seconds, 3)


def _first_plan_seconds(result: PlanResult) -> float:
    """Wall seconds until the first valid plan (runtime.planning counts earlier failed attempts in)."""
    first = result.first_plan_seconds
    return round(first if first is not None else result.planning_seconds, 3)


def render_plan(doc: dict[str, Any], console) -> None:
    """Print one table per robot, then the figures a user asks for first."""
    from rich.table import Table

    by_robot: dict[str, list[dict]] = {}
    for s in doc["steps"]:
        by_robot.setdefault(s["robot_name"] or "(no robot)", []).append(s)
    for robot, steps in by_robot.items():
        table = Table(title=robot, title_justify="left")
        for col in ("start s", "end s", "process", "arguments", "composite"):
            table.add_column(col, justify="right" if col.endswith(" s") else "left")
        for s in steps:
            args = ", ".join(f"{k}={v}" for k, v in s["args"].items() if v != s["robot_name"])
            table.add_row(f"{s['start_s']:.1f}", f"{s['start_s'] + s['duration_s']:.1f}", s["name"],
                          args, s["composite"])
        console.print(table)
    ms, lb = doc["makespan"], doc["lower_bound"]
    proof = "not proven optimal" if not doc["optimal"] else \
        "proven optimal" + (" (it equals the lower bound)" if doc.get("optimal_by") == BOUND_PROOF else "")
    gap = "n/a" if doc["gap"] is None else f"{doc['gap'] * 100:.0f}%"
    console.print(f"makespan {ms['seconds']:.1f} s; lower bound {lb['seconds']:.1f} s (gap {gap}); {proof}")
    polished = doc.get("polished_from")
    by = f"planner {doc['planner']}" + (
        f" + local search ({polished['seconds']:.1f} -> {ms['seconds']:.1f} s)" if polished else "")
    console.print(f"{by}, encoding {doc['encoding']}, "
                  f"robots used {len(doc['robots_used'])}, planning {doc['planning_seconds']:.2f} s "
                  f"(first plan after {doc['first_plan_seconds']:.2f} s); "
                  f"validated against the OWL-S program")
    for note in doc["notes"]:
        console.print(f"note: {note}")


def write_gantt(doc: dict[str, Any], path: Path) -> Path:
    """Gantt chart PNG: one row per robot, bars coloured by composite task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots = sorted({s["robot_name"] or "(no robot)" for s in doc["steps"]})
    groups = sorted({s["composite"] for s in doc["steps"]})
    cmap = plt.get_cmap("tab20")
    colour = {g: cmap(i % 20) for i, g in enumerate(groups)}
    fig, ax = plt.subplots(figsize=(11, 1.4 + 0.6 * max(len(robots), len(groups) / 3)))
    for s in doc["steps"]:
        row = robots.index(s["robot_name"] or "(no robot)")
        ax.barh(row, max(s["duration_s"], 0.05), left=s["start_s"], color=colour[s["composite"]],
                edgecolor="black", linewidth=0.5)
        ax.text(s["start_s"] + s["duration_s"] / 2, row, s["name"], ha="center", va="center", fontsize=7)
    ax.set_yticks(range(len(robots)), robots)
    ax.set_xlabel("time (s)")
    ax.set_title(f"{local_name(doc['goal'])}: makespan {doc['makespan']['seconds']:.1f} s "
                 f"({doc['planner']}, {doc['encoding']})")
    handles = [plt.Rectangle((0, 0), 1, 1, color=colour[g]) for g in groups]
    ax.legend(handles, groups, title="composite", loc="upper left", bbox_to_anchor=(1.01, 1.0),
              fontsize=8, title_fontsize=8, frameon=False)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path

