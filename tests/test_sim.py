"""The PyBullet world: scene from the cocktail party, skills in the physics, faults, determinism."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from compiler.load import load
from compiler.model import Const
from runtime.execution import StepResult, StepStatus, parse_fault
from runtime.plan import PlanStep
from sim.path import plan_path
from sim.scene import TABLE_OFFSET
from sim.skills import ARRIVE_TOLERANCE, SKILLS, create_skill, visible
from sim.world import BulletWorld

ROOT = Path(__file__).resolve().parent.parent
PARTY = ROOT / "domains" / "cocktail_party"
CP = "http://owlsplan.org/domains/cocktail_party#"


@pytest.fixture(scope="module")
def party():
    return load(sorted(PARTY.glob("*.ttl")))


def step(process: str, start: int = 0, robot: str = "AMIGO", **args: str) -> PlanStep:
    values = {f"{CP}{process}_{k}": Const(CP + v) for k, v in {"robot": robot, **args}.items()}
    return PlanStep(start, 0, CP + process, tuple(values.items()), CP + robot)


def run(world: BulletWorld, *steps: PlanStep) -> list[StepResult]:
    """Start the steps now, advance until all ended; results in end order."""
    for s in steps:
        world.start(s)
    out: list[StepResult] = []
    while world.running():
        out += world.advance(world.now() + 2000)
    return out


def test_scene_has_robots_tables_and_cans_at_their_locations(party) -> None:
    world = BulletWorld(party)
    scene, w = world.scene, party.world
    assert set(scene.robots) == set(w.robots) and set(scene.tables) == set(w.locations)
    cans = {t.uri: t.location for t in w.things.values() if t.location}
    assert set(scene.objects) == set(cans) and len(cans) == 8
    for can, loc in cans.items():
        x, y = w.locations[loc].coords[:2]
        assert math.dist(scene.xy(scene.objects[can]), (x, y + TABLE_OFFSET)) < 0.2
    for robot in w.robots:
        assert world.robot_location(robot) == CP + "dock"
    world.close()


@pytest.mark.parametrize("robot, target, slack", [
    ("AMIGO", "bar", 1.05), ("PICO", "side_table_2", 1.05),
    ("AMIGO", "order_2", 1.2),  # detours round the dock's and serve_2's tables
])
def test_navigate_reaches_target_in_about_modelled_time(party, robot: str, target: str, slack: float) -> None:
    world = BulletWorld(party)
    [r] = run(world, step("DriveTo", robot=robot, location=target))
    modelled = 10 + party.world.travel_ticks(CP + robot, CP + "dock", CP + target)
    assert r.ok and world.robot_location(CP + robot) == CP + target
    x, y, _ = world.robot_pose(CP + robot)
    assert math.dist((x, y), party.world.locations[CP + target].coords[:2]) <= ARRIVE_TOLERANCE
    assert modelled <= r.end <= modelled * slack + 3  # straight line: within 5 % + 3 ticks
    world.close()


def test_navigate_detours_around_a_table(party) -> None:
    # serve_1's table stands on the straight line from serve_1 to order_1
    world = BulletWorld(party)
    run(world, step("DriveTo", robot="PICO", location="serve_1"))
    [r] = run(world, step("DriveTo", start=world.now(), robot="PICO", location="order_1"))
    assert r.ok and world.robot_location(CP + "PICO") == CP + "order_1"
    world.close()


def test_perceive_sees_a_can_that_is_there_not_a_missing_one(party) -> None:
    world = BulletWorld(party, faults=[parse_fault("object=empty_2 missing")])
    seen, unseen = run(world, step("DetectDrink", robot="PICO", drink="empty_1", location="side_table_1"),
                       step("DetectDrink", drink="empty_2", location="side_table_2"))
    assert seen.ok and seen.step.robot == CP + "PICO"
    assert unseen.status is StepStatus.FAILED and "empty_2 not seen" in unseen.message
    scene, pico = world.scene, world.scene.robots[CP + "PICO"]
    assert visible(scene, pico, CP + "empty_1", CP + "side_table_1")
    assert not visible(scene, pico, CP + "cola_1", CP + "side_table_1")  # it stands at the bar
    world.close()


def test_moved_can_is_found_at_its_new_place(party) -> None:
    world = BulletWorld(party, faults=[parse_fault("object=empty_1 moved to=side_table_2")])
    old, new = run(world, step("DetectDrink", robot="PICO", drink="empty_1", location="side_table_1"),
                   step("DetectDrink", drink="empty_1", location="side_table_2"))
    assert not old.ok and new.ok
    world.close()


def test_pick_by_amigo_attaches_the_can_and_it_rides_along(party) -> None:
    world = BulletWorld(party)
    [r] = run(world, step("PickUp", drink="cola_1", location="bar"))
    assert r.ok and world.scene.held[CP + "cola_1"][0] == CP + "AMIGO"
    run(world, step("DriveTo", start=world.now(), location="dock"))
    can = world.scene.xy(world.scene.objects[CP + "cola_1"])
    assert math.dist(can, world.robot_pose(CP + "AMIGO")[:2]) < 0.05
    [d] = run(world, step("Dispose", start=world.now(), drink="cola_1", location="bin"))
    assert d.ok and CP + "cola_1" not in world.scene.held
    world.close()


def test_pick_refused_for_pico_without_arm(party) -> None:
    world = BulletWorld(party)
    world.start(step("PickUp", robot="PICO", drink="cola_1", location="bar"))
    [r] = world.advance(100)
    assert r.status is StepStatus.REFUSED and "Arm" in r.message and world.now() == 0
    world.close()


def test_pick_of_missing_can_fails(party) -> None:
    world = BulletWorld(party, faults=[parse_fault("object=cola_1 missing")])
    [r] = run(world, step("PickUp", drink="cola_1", location="bar"))
    assert r.status is StepStatus.FAILED and "cola_1 not found" in r.message
    world.close()


def test_blocked_location_fails_short_of_it(party) -> None:
    world = BulletWorld(party, faults=[parse_fault("location=bar blocked")])
    [r] = run(world, step("DriveTo", location="bar"))
    assert r.status is StepStatus.FAILED and "blocked" in r.message
    assert world.robot_location(CP + "AMIGO") is None
    world.close()


def test_breakdown_stops_the_robot(party) -> None:
    world = BulletWorld(party, faults=[parse_fault("robot=AMIGO breaks at=3")])
    [r] = run(world, step("DriveTo", location="bar"))
    assert r.status is StepStatus.FAILED and r.end == 30
    pose = world.robot_pose(CP + "AMIGO")
    world.advance(world.now() + 20)
    assert math.dist(pose[:2], world.robot_pose(CP + "AMIGO")[:2]) < 0.02
    world.close()


def test_slower_robot_takes_longer(party) -> None:
    world = BulletWorld(party, faults=[parse_fault("robot=PICO slower=2")])
    [r] = run(world, step("DriveTo", robot="PICO", location="bar"))
    modelled = 10 + party.world.travel_ticks(CP + "PICO", CP + "dock", CP + "bar")
    assert r.ok and 2 * modelled <= r.end <= 2 * modelled * 1.05 + 3
    world.close()


def test_take_order_records_the_order(party) -> None:
    table = {CP + "guest_1": {CP + "AskOrder_order": Const(CP + "juice")}}
    world = BulletWorld(party, outcomes=table)
    [r] = run(world, step("AskOrder", guest="guest_1"))
    assert r.ok and dict(r.outputs) == {CP + "AskOrder_order": Const(CP + "juice")}
    world.close()


def _trajectories(party, seed: int) -> list:
    world = BulletWorld(party, seed=seed)
    run(world, step("DriveTo", location="serve_1"), step("DriveTo", robot="PICO", location="order_3"))
    out = [world.trajectory(r) for r in sorted(party.world.robots)]
    world.close()
    return out


def test_same_seed_same_trajectories(party) -> None:
    assert _trajectories(party, 3) == _trajectories(party, 3)
    assert _trajectories(party, 3) != _trajectories(party, 4)


def test_nothing_on_stdout() -> None:
    code = (
        "from pathlib import Path; from compiler.load import load; from compiler.model import Const;"
        "from runtime.plan import PlanStep; from runtime.execution import create_world;"
        f"m = load(sorted(Path({str(PARTY)!r}).glob('*.ttl'))); w = create_world('bullet', m);"
        f"w.start(PlanStep(0, 0, {CP!r} + 'AskOrder', (({CP!r} + 'AskOrder_robot', Const({CP!r} + 'PICO')),),"
        f" {CP!r} + 'PICO')); w.advance(500)"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""


def test_path_detours_around_obstacle() -> None:
    path = plan_path((0.0, 0.0), (4.0, 0.0), [(2.0, 0.0)], 0.5)
    assert path[-1] == (4.0, 0.0) and len(path) >= 2
    legs = list(zip([(0.0, 0.0)] + path[:-1], path, strict=True))
    for a, b in legs:  # no leg passes the obstacle closer than the clearance
        for t in (i / 50 for i in range(51)):
            assert math.dist((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])), (2.0, 0.0)) >= 0.5 - 1e-9


@pytest.mark.parametrize("name", sorted(SKILLS))
def test_skill_registry(name: str) -> None:
    assert create_skill(name) is SKILLS[name]


@pytest.mark.parametrize("name", [None, "juggle"])
def test_unknown_skill_dwells(name: str | None) -> None:
    assert create_skill(name) is SKILLS["dwell"]
