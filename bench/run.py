"""Print run figures of the whole cocktail party, executed online, on generated party worlds.

For each size (robots x guests, worlds from compiler.generate, seeded) the
executive runs the party to its end in the chosen world(s): executed makespan
(sim time), replans (planner searches after the first plan) and rounds that
kept the plan, replanning latency (wall time per search, median/max),
real-time factor (executed sim seconds per wall second, planning included;
"sim RTF" leaves planning out: sim time is paused while planning), wall time.
A run longer than --max-wall is cut off and reported with what it did so far.
Usage: python bench/run.py [--sizes 2x4,3x8,6x20] [--world bullet,memory] [--seed 0]
                           [--timeout 20] [--max-wall 900]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from compiler.generate import write_party  # noqa: E402
from runtime.executive import new_run  # noqa: E402
from runtime.journal import Record  # noqa: E402

PROCESS = ROOT / "domains" / "cocktail_party" / "process.ttl"
COLUMNS = ("size", "world", "status", "makespan s", "replans", "kept", "lat med s", "lat max s",
           "RTF", "sim RTF", "wall s")


class _CutOff(Exception):
    """The run passed --max-wall."""


@dataclass
class Figures:
    size: str
    world: str
    status: str
    makespan: float
    replans: int
    kept: int
    latencies: list[float]
    wall: float
    reason: str = ""

    def row(self) -> tuple[str, ...]:
        lat = self.latencies or [0.0]
        planning = sum(self.latencies)
        sim_rtf = self.makespan / max(self.wall - planning, 1e-9)
        return (self.size, self.world, self.status, f"{self.makespan:.1f}", str(self.replans),
                str(self.kept), f"{statistics.median(lat):.2f}", f"{max(lat):.2f}",
                f"{self.makespan / self.wall:.1f}x", f"{sim_rtf:.1f}x", f"{self.wall:.0f}")


def figures(size: str, world: str, records: list[Record], status: str, wall: float, tick: float) -> Figures:
    """The figures of one run from its journal records (a cut-off run: what it did so far)."""
    plans = [r for r in records if r["type"] == "plan"]
    searched = [p["latency_s"] for p in plans if p.get("searched")]
    ends = [r["end"] for r in records if r["type"] == "result"]
    end = next((r["summary"]["reason"] for r in records if r["type"] == "end"), "")
    return Figures(size, world, status, max(ends, default=0) * tick, max(0, len(searched) - 1),
                   sum(1 for p in plans if p["kind"] == "keep"), searched, wall, end)


def run_party(robots: int, guests: int, world: str, seed: int, timeout: float, max_wall: float,
              tmp: Path) -> Figures:
    """Run one generated party to its end (or --max-wall) and measure it."""
    world_file = write_party(tmp / f"party-{robots}-{guests}", robots, guests, seed)
    t0 = time.perf_counter()

    def watch(record: Record) -> None:
        if time.perf_counter() - t0 > max_wall:
            raise _CutOff

    executive = new_run([world_file, PROCESS], world=world, seed=seed, timeout=timeout,
                        runs_dir=tmp / "runs", listener=watch)
    try:
        summary = executive.run()
        status = "done" if summary.ok else "failed"
    except _CutOff:
        status = f"cut off at {max_wall:g} s"
    finally:
        executive.close()
    wall = time.perf_counter() - t0
    return figures(f"{robots}x{guests}", world, executive.records, status, wall, executive.model.world.tick)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="2x4,3x8,6x20", help="robots x guests, comma separated")
    ap.add_argument("--world", default="bullet,memory", help="bullet, memory or both (comma separated)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds per planning call")
    ap.add_argument("--max-wall", type=float, default=900.0, help="cut a run off after this many seconds")
    args = ap.parse_args()
    print(" | ".join(COLUMNS), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for size in args.sizes.split(","):
            robots, guests = (int(x) for x in size.lower().split("x"))
            for world in args.world.split(","):
                f = run_party(robots, guests, world, args.seed, args.timeout, args.max_wall, Path(tmp))
                print(" | ".join(f.row()), flush=True)
                if f.reason:
                    print(f"    {f.size} {f.world}: {f.reason}", flush=True)


if __name__ == "__main__":
    main()
