"""Human and JSON summaries of a compilation (what went in, what came out, how long it took)."""

from __future__ import annotations

import sys
from typing import Any

from compiler import __version__
from compiler.pipeline import Compilation, construct_counts, local_name


def compile_summary(result: Compilation) -> dict[str, Any]:
    """A JSON-ready summary of one compilation, with provenance."""
    model, compiled = result.model, result.compiled
    world = model.world
    return {
        "tool": f"owlsplan {__version__}",
        "command": sys.argv[1:],
        "inputs": model.sources,
        "owls_version": model.owls_version,
        "goal": result.goal.process,
        "encoding": compiled.encoding,
        "processes": {"atomic": len(model.atomic), "composite": len(model.composite)},
        "constructs": dict(sorted(construct_counts(model).items())),
        "world": {
            "robots": sorted(r.name for r in world.robots.values()),
            "locations": len(world.locations),
            "objects": len(world.things),
        },
        "generated": dict(compiled.stats),
        "seconds": {k: round(v, 4) for k, v in result.timings.items()},
        "written": [str(p) for p in result.written],
    }


def render_compile_summary(summary: dict[str, Any], console) -> None:
    """Print the summary as a short table."""
    from rich.table import Table

    table = Table(show_header=False, box=None, pad_edge=False)
    table.add_column(style="bold")
    table.add_column()
    procs = summary["processes"]
    constructs = ", ".join(f"{k} {v}" for k, v in summary["constructs"].items()) or "none"
    world = summary["world"]
    gen = ", ".join(f"{v} {k}" for k, v in summary["generated"].items())
    secs = summary["seconds"]
    rows = [
        ("goal", local_name(summary["goal"])),
        ("processes", f"{procs['atomic']} atomic, {procs['composite']} composite "
                      f"(OWL-S {summary['owls_version']})"),
        ("constructs", constructs),
        ("world", f"{len(world['robots'])} robots ({', '.join(world['robots']) or '-'}), "
                  f"{world['locations']} locations, {world['objects']} objects"),
        (summary["encoding"], gen),
        ("time", f"{sum(secs.values()):.2f} s (" + ", ".join(f"{k} {v:.2f}" for k, v in secs.items()) + ")"),
    ]
    if summary["written"]:
        rows.append(("wrote", ", ".join(summary["written"])))
    for key, value in rows:
        table.add_row(key, value)
    console.print(table)
