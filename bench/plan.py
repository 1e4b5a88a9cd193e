"""Print planning figures side by side: planner x encoding on generated cocktail parties (issue 3).

For each party size (ROBOTSxGUESTS, seed 1 as in the `party-scale` bench
suite) every planner of ROWS runs on its encoding in one run on one machine,
so the figures compare. Each row is a bench cell (batch.matrix) run in a
contained process of its own (batch.cell): compile, plan, validate with our
interpreter, lower bound. A planner that hangs is killed at the cell's hard
limit (its timeout plus batch.matrix.COMPILE_ALLOWANCE_S), one that outgrows
--memory-mb is a memout, one that finds nothing a timeout: each is a row
saying so, and no row can stop the run.
Columns: compile time, time to the first valid plan, planning time (the
anytime engines' improvement and owlsplan's local search included),
makespan, lower bound and the gap to it, and the gap to aries-opt's proven
optimum where aries-opt proves one within --opt-timeout. The engines' rows
are their own plans (no local search); `greedy` is list scheduling with local
search (`plan --planner greedy`), `auto` the default pipeline of `owlsplan plan`.
Targets (issue 3): the 2-robot party planned in under 1 s by the default
planner; default makespan within 10 % of the proven optimum where one exists,
within 25 % of the lower bound elsewhere.
Progress: one line per finished cell on stderr. --json prints one
`owlsplan-bench-plan/1` document (docs/formats.md) on stdout instead of the
table. --out DIR keeps the cells' results (DIR/results.jsonl, as `owlsplan
bench`); a rerun with the same DIR runs only the cells without a result.
Usage: python bench/plan.py [--sizes 2x4,4x12,8x30] [--timeout 60] [--opt-timeout 60] [--seed 1]
       [--planners aries-opt,aries,tamer,fast-downward,greedy,auto] [--memory-mb 8192] [--out DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from batch.matrix import NO_ENCODING, Cell, grid_instances, place_cell  # noqa: E402
from batch.pseudo import AUTO, GREEDY  # noqa: E402
from batch.results import SOLVED  # noqa: E402
from batch.script import failure, parse_sizes, run_cells, run_in  # noqa: E402
from compiler.errors import UsageError  # noqa: E402

FORMAT = "owlsplan-bench-plan/1"
OPTIMUM = "aries-opt"  # its row gives the proven optimum the others are compared with
# (planner, encoding) rows per party: the prover, the engines' own plans, then owlsplan's planners
ROWS = ((OPTIMUM, "htn"), ("aries", "htn"), ("aries", "flat"), ("tamer", "flat"),
        ("fast-downward", "classical"), (GREEDY, NO_ENCODING), (AUTO, "htn"))
PLANNERS = tuple(dict.fromkeys(p for p, _ in ROWS))  # the rows' planners, each once, in order
HEADER = (f"{'party':<6} {'encoding':<9} {'planner':<13} {'compile s':>9} {'first s':>7} {'plan s':>7} "
          f"{'makespan':>8} {'bound':>7} {'gap':>5} {'to opt':>6}  status")


def party_cells(sizes: list[tuple[int, int]], planners: list[str], seed: int, timeout: float,
                opt_timeout: float, memory_mb: int) -> list[Cell]:
    """One cell per party size and row of ROWS whose planner was asked for, in table order."""
    unknown = sorted(set(planners) - set(PLANNERS))
    if unknown:
        raise UsageError(f"--planners {unknown[0]!r}: not a row of bench/plan.py "
                         f"(rows: {', '.join(PLANNERS)})")
    cells = []
    for robots, guests in sizes:
        (party,) = grid_instances("party", {"robots": [robots], "guests": [guests]}, [seed])
        cells += [place_cell(party, p, enc, opt_timeout if p == OPTIMUM else timeout, memory_mb=memory_mb)
                  for p, enc in ROWS if p in planners]
    return cells


def size_of(cell: Cell) -> str:
    """The party's `RxG` label."""
    params = dict(cell.instance.params)
    return f"{params['robots']}x{params['guests']}"


def _optima(cells: list[Cell], lines: dict[str, dict[str, Any]]) -> dict[str, float]:
    """Party label -> aries-opt's proven optimal makespan (s), where it proved one."""
    proven = {}
    for cell in cells:
        line = lines.get(cell.key, {})
        if cell.planner == OPTIMUM and line.get("status") == "optimal":
            proven[size_of(cell)] = line["makespan_s"]
    return proven


def _row(cell: Cell, line: dict[str, Any] | None, optimum: float | None) -> dict[str, Any]:
    """One cell's row: its figures where it has a plan (None elsewhere), the optimum and the gap to it."""
    ran = line or {}
    solved = ran.get("status") in SOLVED
    plan = ran if solved else {}
    span = plan.get("makespan_s")
    return {"party": size_of(cell), **dict(cell.instance.params), "planner": cell.planner,
            "encoding": cell.encoding, "key": cell.key, "status": ran.get("status", "not-run"),
            "message": ran.get("message") or "", "compile_s": ran.get("compile_s"),
            "first_plan_s": plan.get("first_plan_s"), "plan_s": plan.get("plan_s"),
            "wall_s": ran.get("wall_s"), "makespan_s": span, "bound_s": ran.get("bound_s"),
            "gap": plan.get("gap"), "found_by": plan.get("found_by"), "optimum_s": optimum,
            "to_optimum": round(span / optimum - 1, 4) if span is not None and optimum else None,
            "shown": None if solved else failure(line)}


def table_rows(cells: list[Cell], lines: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per cell, in cell order, each compared with its party's proven optimum where known."""
    optima = _optima(cells, lines)
    return [_row(cell, lines.get(cell.key), optima.get(size_of(cell))) for cell in cells]


def _num(value: float | None, width: int, digits: int = 2) -> str:
    return f"{'-':>{width}}" if value is None else f"{value:{width}.{digits}f}"


def _pct(value: float | None, width: int) -> str:
    return f"{'-':>{width}}" if value is None else f"{value * 100:{width - 1}.0f}%"


def format_row(row: dict[str, Any]) -> str:
    """One table line: figures for a plan, dashes and the reason for a row without one."""
    figures = (f"{_num(row['compile_s'], 9)} {_num(row['first_plan_s'], 7)} {_num(row['plan_s'], 7)} "
               f"{_num(row['makespan_s'], 8, 1)} {_num(row['bound_s'], 7, 1)} {_pct(row['gap'], 5)} "
               f"{_pct(row['to_optimum'], 6)}")
    status = row["shown"] or (row["status"] + (f" (by {row['found_by']})" if row["planner"] == AUTO else ""))
    return f"{row['party']:<6} {row['encoding']:<9} {row['planner']:<13} {figures}  {status}"


def table(rows: list[dict[str, Any]]) -> str:
    """The whole table, a blank line between parties."""
    out, last = [HEADER], None
    for row in rows:
        if last is not None and row["party"] != last:
            out.append("")
        out.append(format_row(row))
        last = row["party"]
    return "\n".join(out) + "\n"


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="2x4,4x12,8x30", help="ROBOTSxGUESTS,... (default: issue 3's)")
    parser.add_argument("--timeout", type=float, default=60.0, help="planner timeout per cell (s)")
    parser.add_argument("--opt-timeout", type=float, default=60.0, help="aries-opt's timeout (s)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--planners", default=",".join(PLANNERS),
                        help="which rows to run (default: all)")
    parser.add_argument("--memory-mb", type=int, default=8192, help="address-space limit per cell")
    parser.add_argument("--out", type=Path, help="keep the results here (a rerun resumes)")
    parser.add_argument("--json", action="store_true", help=f"print one {FORMAT} document instead")
    return parser.parse_args(argv)


def _document(args: argparse.Namespace, out: Path, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The --json document: the run's settings and the rows (without the table's `shown` text)."""
    return {"format": FORMAT, "seed": args.seed, "timeout": args.timeout, "opt_timeout": args.opt_timeout,
            "memory_mb": args.memory_mb, "out": str(out) if args.out else None,
            "rows": [{k: v for k, v in row.items() if k != "shown"} for row in rows]}


def run(args: argparse.Namespace, out: Path) -> int:
    """Run the unfinished cells into `out`, then print the table (or the JSON document); 1 if some failed."""
    cells = party_cells(parse_sizes(args.sizes), [p for p in args.planners.split(",") if p], args.seed,
                        args.timeout, args.opt_timeout, args.memory_mb)
    complete, lines = run_cells("bench/plan.py", cells, out, size_of)
    rows = table_rows(cells, lines)
    sys.stdout.write(json.dumps(_document(args, out, rows), indent=1) + "\n" if args.json else table(rows))
    return 0 if complete else 1


def main(argv: list[str] | None = None) -> int:
    """Entry point: exit 0 with every row, 1 when the backend could not run a cell, 2 on bad usage."""
    args = _arguments(argv)
    return run_in("bench/plan.py", args.out, lambda out: run(args, out))


if __name__ == "__main__":
    sys.exit(main())
