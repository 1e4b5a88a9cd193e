"""The `fleet` family: many robots with mixed capabilities, many sites, a Split-Join of tasks.

Each task is a Perform of one of four atomic processes at a given site; each
process drives the robot there and needs one capability (Inspect: camera,
Fetch: arm, Deliver: tray, Scan: laser). Robots carry a random subset of the
capabilities, so most robots lack some; capability matching, travel and the
one-action-at-a-time sites and robots decide the makespan. Solvable by
construction: robot r always has capability r mod 4 and, with fewer than four
robots, the capabilities no other robot covers.
"""

from __future__ import annotations

import math
import random
from decimal import Decimal
from pathlib import Path

from rdflib import Graph, Namespace

from compiler.gen_party import place_points
from compiler.gen_turtle import (
    OP,
    add_atomic,
    add_class,
    add_composite,
    add_construct,
    add_location,
    add_perform,
    add_robot,
    new_graph,
    write_turtle,
)

NS = Namespace("http://owlsplan.org/worlds/fleet#")
# task process -> (required op class, hardware label and class on a robot, seconds at the site)
TASKS = {
    "Inspect": ("Camera", ("kinect", "Kinect"), 3),
    "Fetch": ("Arm", ("arm", "Arm"), 6),
    "Deliver": ("Tray", ("tray", "Tray"), 4),
    "Scan": ("Laser", ("laser", "Laser"), 5),
}
EXTRA_CAPABILITY = 0.35  # chance that a robot carries a capability it is not guaranteed
SPEEDS = ("0.5", "0.8", "1.0", "1.2")


def capabilities(rng: random.Random, robot: int, robots: int) -> list[str]:
    """Task kinds robot `robot` can do: its guaranteed ones plus random extras, in TASKS order."""
    kinds = list(TASKS)
    # kind k is always covered by robot k mod robots; every robot does at least one kind
    guaranteed = {kinds[robot % len(kinds)]} | {kinds[k] for k in range(len(kinds)) if k % robots == robot}
    return [k for k in kinds if k in guaranteed or rng.random() < EXTRA_CAPABILITY]


def fleet_process() -> Graph:
    """process.ttl: the site classes and the four task processes (the same for every instance)."""
    g = new_graph(NS, "http://owlsplan.org/worlds/fleet/process",
                  "Fleet tasks: drive to a site and use one capability there.")
    add_class(g, NS, "Site", OP.Location, "Where a task is done.")
    add_class(g, NS, "Depot", OP.Location, "Where robots start.")
    for name, (cls, _, seconds) in TASKS.items():
        add_atomic(g, NS, name, [("robot", OP.Robot), ("site", NS.Site)], Decimal(seconds),
                   [OP[cls]], travel_to="site")
    return g


def add_fleet_robots(g: Graph, rng: random.Random, robots: int, depots: list[str]) -> None:
    """Robots with a base and their capabilities' hardware, spread over the depots."""
    for r in range(robots):
        kit = [("base", "Base")] + [TASKS[k][1] for k in capabilities(rng, r, robots)]
        add_robot(g, NS, f"robot_{r + 1}", depots[r % len(depots)], Decimal(rng.choice(SPEEDS)), kit)


def fleet_world(robots: int, locations: int, tasks: int, seed: int) -> Graph:
    """world.ttl: depots, sites, robots and the goal `Fleet` = Split-Join of the tasks."""
    rng = random.Random(seed)
    g = new_graph(NS, f"http://owlsplan.org/worlds/fleet-{robots}-{locations}-{tasks}-{seed}/world",
                  f"Generated fleet: {robots} robots, {locations} sites, {tasks} tasks, seed {seed}.")
    depots = [f"depot_{i}" for i in range(1, max(1, robots // 8) + 1)]
    side = round(6.0 * math.sqrt(max(1.0, (locations + len(depots)) / 4)), 1)
    points = place_points(rng, len(depots) + locations, (side, side))
    for name, (x, y) in zip(depots, points, strict=False):
        add_location(g, NS, name, NS.Depot, x, y)
    for i, (x, y) in enumerate(points[len(depots):], 1):
        add_location(g, NS, f"site_{i}", NS.Site, x, y)
    add_fleet_robots(g, rng, robots, depots)
    performs = [add_perform(g, NS, f"task_{j}", rng.choice(list(TASKS)),
                            [("site", f"site_{rng.randint(1, locations)}")])
                for j in range(1, tasks + 1)]
    add_composite(g, NS, "Fleet", "Do every task; any robot with the capability may take it.",
                  add_construct(g, NS, "Fleet_all", "Split-Join", performs))
    return g


def write_fleet(out_dir: Path, seed: int, robots: int, locations: int, tasks: int) -> list[Path]:
    """Write process.ttl and world.ttl of one fleet instance; return both paths."""
    return [write_turtle(fleet_process(), out_dir / "process.ttl"),
            write_turtle(fleet_world(robots, locations, tasks, seed), out_dir / "world.ttl")]
