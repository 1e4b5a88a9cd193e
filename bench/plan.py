"""Print planning figures side by side: planner x encoding on generated cocktail parties.

For each party size (robots/guests) every planner runs on every encoding it
takes, in one run on one machine, so the ratios are comparable. Columns:
compile time, time to the first plan, planning time (with the anytime
planners' improvement), makespan, lower bound and gap, and aries-opt's proven
optimum (where it finishes within --opt-timeout) with the gap to it. The
planners' rows show their own plans; the last two rows are the default
pipeline (`--planner auto`: list scheduling, aries, local search) and its
first stage alone with local search (`greedy`).
Targets (issue 3): the 2-robot party planned in under 1 s by the default
planner; default makespan within 10 % of the proven optimum where one exists,
within 25 % of the lower bound elsewhere.
Usage: python bench/plan.py [--sizes 2x4,4x12,8x30] [--timeout 60] [--opt-timeout 60]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from compiler.errors import NoPlan  # noqa: E402
from compiler.generate import write_party  # noqa: E402
from compiler.pipeline import compile_files  # noqa: E402
from runtime.planning import plan_compiled  # noqa: E402

# the planners' own plans (no local search), then the default pipeline and its first stage
PAIRS = [("htn", "aries"), ("flat", "aries"), ("flat", "tamer"), ("classical", "fast-downward")]
PIPELINE = [("htn", "greedy"), ("htn", "auto")]
PROCESS = ROOT / "domains" / "cocktail_party"


def run_cell(world: Path, encoding: str, planner: str, timeout: float, optimal: bool = False,
             polish: bool = False) -> dict:
    """Plan one party with one planner; a row of figures (never raises)."""
    try:
        t0 = time.perf_counter()
        comp = compile_files([world, PROCESS], encoding=encoding)
        compiled = time.perf_counter() - t0
        result = plan_compiled(comp, planner=planner, timeout=timeout, optimal=optimal, polish=polish)
    except NoPlan as err:
        return {"status": err.reason}
    except Exception as err:  # noqa: BLE001 - a benchmark reports, it does not stop
        return {"status": f"error: {type(err).__name__}: {err}"[:80]}
    tick = result.plan.tick
    first = result.first_plan_seconds if result.first_plan_seconds is not None else result.planning_seconds
    return {"status": "proven" if result.optimal else "solved", "seconds": result.planning_seconds,
            "compile": compiled, "first": first,
            "makespan": result.plan.makespan * tick, "bound": result.bound.ticks * tick,
            "gap": result.gap if result.bound.ticks else None, "optimal": result.optimal}


def fmt(row: dict, optimum: float | None) -> str:
    if "makespan" not in row:
        return f"{'-':>9} {'-':>7} {'-':>8} {'-':>9} {'-':>8} {'-':>6} {'-':>7}  {row['status']}"
    gap = f"{row['gap'] * 100:5.0f}%" if row["gap"] is not None else "   n/a"
    to_opt = f"{(row['makespan'] / optimum - 1) * 100:6.0f}%" if optimum else "    n/a"
    return (f"{row['compile']:9.2f} {row['first']:7.2f} {row['seconds']:8.2f} {row['makespan']:9.1f} "
            f"{row['bound']:8.1f} {gap} {to_opt}  "
            f"{row['status']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="2x4,4x12,8x30", help="ROBOTSxGUESTS,...")
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--opt-timeout", type=float, default=60.0)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    print(f"{'party':<7} {'encoding':<10} {'planner':<14} {'compile s':>9} {'first s':>7} {'plan s':>8} "
          f"{'makespan':>9} {'bound':>8} "
          f"{'gap':>6} {'to opt':>7}  status")
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes.split(","):
            robots, guests = (int(x) for x in size.split("x"))
            world = write_party(Path(tmp) / size, robots, guests, args.seed)
            opt = run_cell(world, "htn", "aries-opt", args.opt_timeout, optimal=True)
            optimum = opt["makespan"] if opt.get("optimal") else None
            print(f"{size:<7} {'htn':<10} {'aries-opt':<14} {fmt(opt, optimum)}", flush=True)
            for encoding, planner in PAIRS + PIPELINE:
                row = run_cell(world, encoding, planner, args.timeout, polish=(encoding, planner) in PIPELINE)
                print(f"{size:<7} {encoding:<10} {planner:<14} {fmt(row, optimum)}", flush=True)


if __name__ == "__main__":
    main()
