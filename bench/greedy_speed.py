"""Print the constructive planner's time to its first plan on cocktail parties (issue 3).

For the default party (domains/cocktail_party alone) and each generated size
(ROBOTSxGUESTS, compiler.generate.write_party with --seed), the first pass of
runtime.greedy.Construction runs as `owlsplan plan` starts it (one pass,
budget 0), then the validator checks its plan. CPU seconds are measured
(time.process_time): the machine is shared, wall times are noise. With
--worlds DIR a size's world is read from DIR/pRxG (a folder holding its
world.ttl, as `owlsplan generate` writes it) when there is one.
Columns: party, CPU s of the first pass, CPU s to validate its plan, their
sum (the first valid plan), makespan (s), steps.
Usage: python bench/greedy_speed.py [--sizes 2x4,4x12,8x30] [--seed 1] [--worlds DIR] [--no-default]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from batch.script import parse_sizes  # noqa: E402
from compiler.errors import UsageError  # noqa: E402
from compiler.generate import write_party  # noqa: E402
from compiler.load import load  # noqa: E402
from compiler.pipeline import resolve_goal  # noqa: E402
from runtime.greedy import Construction  # noqa: E402

DOMAIN = ROOT / "domains" / "cocktail_party"
HEADER = f"{'party':<8} {'pass s':>7} {'valid s':>7} {'first s':>7} {'makespan':>8} {'steps':>5}"


def first_plan(paths: list[Path]) -> str:
    """One table row: the first pass's plan for the model of `paths`, timed and validated."""
    model = load(paths)
    goal = resolve_goal(model, None)
    t0 = time.process_time()
    job = Construction(model, goal, budget=0.0)
    job.run(time.monotonic() + 3600.0)
    t1 = time.process_time()
    plan = job.best(check=True)
    t2 = time.process_time()
    if plan is None:
        return f"{t1 - t0:>7.2f} {'no valid plan':>17}"
    return (f"{t1 - t0:>7.2f} {t2 - t1:>7.2f} {t2 - t0:>7.2f} {plan.makespan * plan.tick:>8.1f} "
            f"{len(plan.steps):>5}")


def world_of(size: str, seed: int, worlds: Path | None, tmp: Path) -> Path:
    """The folder of a size's world: DIR/pRxG if given and there, else generated into `tmp`."""
    if worlds is not None and (worlds / f"p{size}").is_dir():
        return worlds / f"p{size}"
    robots, guests = (int(x) for x in size.split("x"))
    return write_party(tmp / f"p{size}", robots, guests, seed).parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2x4,4x12,8x30", help="robots x guests, comma separated")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--worlds", type=Path, help="a folder with pRxG world folders to read instead")
    ap.add_argument("--no-default", action="store_true", help="skip the default party")
    args = ap.parse_args()
    sizes = [f"{r}x{g}" for r, g in parse_sizes(args.sizes)]  # a bad item stops the run before it starts
    print(HEADER, flush=True)
    if not args.no_default:
        print(f"{'default':<8} {first_plan([DOMAIN])}", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for size in sizes:
            print(f"{size:<8} {first_plan([world_of(size, args.seed, args.worlds, Path(tmp)), DOMAIN])}",
                  flush=True)


if __name__ == "__main__":
    try:
        main()
    except UsageError as err:
        sys.stderr.write(f"bench/greedy_speed.py: {err}\n")
        sys.exit(2)
