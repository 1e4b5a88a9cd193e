"""Print the real-time factor of the headless PyBullet world (sim seconds per wall second).

Each robot of a generated party drives a tour of the party's locations (one
DriveTo after the other) until --seconds of sim time have passed; the figure
includes skills, path planning and the 60 Hz physics, not scene building.
Target (issue 4): at least 20x real time with 2 robots.
Usage: python bench/sim.py [--robots 2,4] [--seconds 120] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from compiler.generate import write_party  # noqa: E402
from compiler.load import load  # noqa: E402
from compiler.model import Const, ProcessModel  # noqa: E402
from runtime.plan import PlanStep  # noqa: E402
from sim.world import BulletWorld  # noqa: E402

PARTY = ROOT / "domains" / "cocktail_party"
CP = "http://owlsplan.org/domains/cocktail_party#"


def drive(robot: str, location: str, start: int) -> PlanStep:
    args = ((CP + "DriveTo_robot", Const(robot)), (CP + "DriveTo_location", Const(location)))
    return PlanStep(start, 0, CP + "DriveTo", args, robot)


def tour(model: ProcessModel, seconds: float, seed: int) -> tuple[float, float, int]:
    """Sim seconds, wall seconds and steps done while every robot tours the locations."""
    world = BulletWorld(model, seed=seed)
    stops = sorted(model.world.locations)
    robots = sorted(model.world.robots)
    horizon, done = round(seconds / model.world.tick), 0
    t0 = time.perf_counter()
    for i, r in enumerate(robots):
        world.start(drive(r, stops[(3 * i + 1) % len(stops)], 0))
    while world.now() < horizon:
        for res in world.advance(horizon):
            done += 1
            nxt = stops[(stops.index(str(res.step.arg(CP + "DriveTo_location").value)) + 5) % len(stops)]
            world.start(drive(res.step.robot, nxt, world.now()))
    wall = time.perf_counter() - t0
    world.close()
    return world.now() * model.world.tick, wall, done


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", default="2,4")
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"{'robots':>6} {'sim s':>8} {'wall s':>8} {'RTF':>7} {'drives':>7}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(x) for x in args.robots.split(",")):
            world = write_party(Path(tmp) / f"r{n}", n, 2 * n, args.seed)
            model = load([world, PARTY / "process.ttl"])
            sim_s, wall, done = tour(model, args.seconds, args.seed)
            print(f"{n:>6} {sim_s:>8.1f} {wall:>8.2f} {sim_s / wall:>6.1f}x {done:>7}")


if __name__ == "__main__":
    main()
