"""The execution interface on the in-memory twin: timing, faults, refusals, fault grammar."""

from __future__ import annotations

from pathlib import Path

import pytest

from compiler.errors import UsageError
from compiler.load import load
from compiler.model import Const
from runtime.execution import (
    WORLDS,
    ExecutionError,
    Fault,
    FaultKind,
    MemoryWorld,
    StepResult,
    StepStatus,
    create_world,
    parse_fault,
)
from runtime.plan import PlanStep

PARTY = Path(__file__).resolve().parent.parent / "domains" / "cocktail_party"
CP = "http://owlsplan.org/domains/cocktail_party#"


@pytest.fixture(scope="module")
def party():
    return load(sorted(PARTY.glob("*.ttl")))


def step(process: str, start: int = 0, robot: str = "AMIGO", duration: int = 0, **args: str) -> PlanStep:
    """A step of a party process; keyword args are parameter suffixes -> individual local names."""
    values = {f"{CP}{process}_{k}": Const(CP + v) for k, v in {"robot": robot, **args}.items()}
    return PlanStep(start, duration, CP + process, tuple(values.items()), CP + robot)


def run(world: MemoryWorld, *steps: PlanStep, until: int = 10_000) -> list[StepResult]:
    """Start the steps, advance until everything ended; all results in end order."""
    for s in steps:
        world.start(s)
    out: list[StepResult] = []
    while world.running() and world.now() < until:
        out += world.advance(until)
    return out


# ---------------------------------------------------------------- timing --
def test_step_ends_at_modelled_time_with_travel(party) -> None:
    world = MemoryWorld(party)
    # AMIGO 0.5 m/s, dock (5,4) -> bar (1,1) = 5 m = 100 ticks, + 100 ticks of picking
    [r] = run(world, step("PickUp", drink="cola_1", location="bar"))
    assert (r.status, r.start, r.end) == (StepStatus.SUCCEEDED, 0, 200)
    assert world.robot_location(CP + "AMIGO") == CP + "bar"
    assert world.robot_pose(CP + "AMIGO") == (1.0, 1.0, 0.0)


def test_advance_stops_at_until_or_first_end(party) -> None:
    world = MemoryWorld(party)
    world.start(step("AskOrder", guest="guest_1"))  # 100 ticks, no travel
    assert world.advance(40) == [] and world.now() == 40
    [r] = world.advance(500)
    assert world.now() == 100 and r.end == 100 and world.running() == []


def test_future_step_waits_for_its_start(party) -> None:
    world = MemoryWorld(party)
    [r] = run(world, step("AskOrder", start=30, guest="guest_1"))
    assert (r.start, r.end) == (30, 130)


@pytest.mark.parametrize("fault, end", [("robot=AMIGO slower=1.5", 150), ("robot=AMIGO faster=2", 50),
                                        ("robot=PICO slower=3", 100)])
def test_speed_factor_scales_duration(party, fault: str, end: int) -> None:
    world = MemoryWorld(party, faults=[parse_fault(fault)])
    [r] = run(world, step("AskOrder", guest="guest_1"))
    assert r.end == end and r.ok


# ---------------------------------------------------------------- faults --
def test_breakdown_fails_running_step_and_refuses_new_ones(party) -> None:
    world = MemoryWorld(party, faults=[parse_fault("robot=AMIGO breaks at=4.5")])
    [r] = run(world, step("AskOrder", guest="guest_1"))
    assert (r.status, r.end) == (StepStatus.FAILED, 45) and "broke" in r.message
    assert world.broken() == {CP + "AMIGO"}
    world.start(step("AskOrder", start=world.now(), guest="guest_2"))
    [refused] = world.advance(world.now() + 10)
    assert refused.status is StepStatus.REFUSED and "broken" in refused.message


def test_breakdown_stops_advance_although_nothing_ends(party) -> None:
    world = MemoryWorld(party, faults=[parse_fault("robot=PICO breaks at=2")])
    world.start(step("AskOrder", guest="guest_1"))  # AMIGO goes on
    assert world.advance(60) == [] and world.now() == 60 and world.broken() == {CP + "PICO"}


def test_fails_n_then_succeeds(party) -> None:
    world = MemoryWorld(party, faults=[parse_fault("action=AskOrder fails=2")])
    statuses = []
    for i in range(3):
        [r] = run(world, step("AskOrder", start=world.now(), guest=f"guest_{i + 1}"))
        statuses.append(r.status)
        assert r.end == r.start + 100  # failures happen at the modelled end
    assert statuses == [StepStatus.FAILED, StepStatus.FAILED, StepStatus.SUCCEEDED]


@pytest.mark.parametrize("fault, ok", [
    ("object=empty_1 missing", False), ("object=empty_1 moved to=bar", False),
    ("object=empty_2 missing", True), ("object=cola_1 moved to=side_table_1", True),
])
def test_perceive_with_missing_or_moved_object(party, fault: str, ok: bool) -> None:
    world = MemoryWorld(party, faults=[parse_fault(fault)])
    drink = "cola_1" if "cola_1" in fault else "empty_1"
    [r] = run(world, step("DetectDrink", drink=drink, location="side_table_1"))
    assert r.ok is ok and (ok or "not found" in r.message)


def test_blocked_location_fails_navigation_and_robot_stays(party) -> None:
    world = MemoryWorld(party, faults=[parse_fault("location=bar blocked")])
    [r] = run(world, step("DriveTo", robot="PICO", location="bar"))
    assert r.status is StepStatus.FAILED and "blocked" in r.message
    assert world.robot_location(CP + "PICO") == CP + "dock"


# --------------------------------------------------------------- outputs --
def test_outputs_assumed_unless_overridden(party) -> None:
    table = {CP + "guest_2": {CP + "AskOrder_order": Const(CP + "water")}}
    world = MemoryWorld(party, outcomes=table)
    r1, r2 = run(world, step("AskOrder", guest="guest_1"), step("AskOrder", robot="PICO", guest="guest_2"))
    assert dict(r1.outputs) == {CP + "AskOrder_order": Const(CP + "cola")}
    assert dict(r2.outputs) == {CP + "AskOrder_order": Const(CP + "water")}


# -------------------------------------------------------------- refusals --
def test_driving_robot_refuses_other_steps_other_robot_runs(party) -> None:
    world = MemoryWorld(party)
    world.start(step("PickUp", drink="cola_1", location="bar"))
    world.start(step("PickUp", drink="cola_2", location="bar"))  # two arms, but one robot to drive
    world.start(step("DriveTo", robot="PICO", location="fridge"))
    [refused] = world.advance(10)
    assert refused.status is StepStatus.REFUSED and "robot AMIGO is busy" in refused.message
    assert len(world.running()) == 2


def test_whole_robot_step_refused_while_robot_works(party) -> None:
    world = MemoryWorld(party)
    world.start(step("PickUp", drink="cola_1", location="bar"))
    world.start(step("AskOrder", guest="guest_1"))  # no hardware named: the whole robot
    [refused] = world.advance(1)
    assert refused.status is StepStatus.REFUSED and "robot AMIGO is busy" in refused.message


def test_pick_refused_for_robot_without_arm(party) -> None:
    world = MemoryWorld(party)
    world.start(step("PickUp", robot="PICO", drink="cola_1", location="bar"))
    [refused] = world.advance(1)
    assert refused.status is StepStatus.REFUSED and "Arm" in refused.message
    assert world.now() == 0


@pytest.mark.parametrize("bad", [
    lambda w: w.start(step("AskOrder", robot="R2D2", guest="guest_1")),
    lambda w: w.start(step("ServeGuest", guest="guest_1")),
    lambda w: w.start(step("AskOrder", start=5, guest="guest_1")),
    lambda w: w.advance(5),
])
def test_caller_bugs_raise(party, bad) -> None:
    world = MemoryWorld(party)
    world.advance(10)
    with pytest.raises(ExecutionError):
        bad(world)


def test_result_invariants() -> None:
    s = PlanStep(0, 10, CP + "AskOrder", ())
    with pytest.raises(ValueError):
        StepResult(s, StepStatus.SUCCEEDED, 5, 4)
    with pytest.raises(ValueError):
        StepResult(s, StepStatus.FAILED, 0, 4)


# --------------------------------------------------------------- grammar --
@pytest.mark.parametrize("text, fault", [
    ("robot=PICO breaks at=20", Fault(FaultKind.BREAKS, "PICO", at=20.0)),
    ("robot=AMIGO slower=1.5", Fault(FaultKind.SPEED, "AMIGO", factor=1.5)),
    ("robot=AMIGO faster=2", Fault(FaultKind.SPEED, "AMIGO", factor=0.5)),
    ("action=Arbitrary_Action_2 fails=1", Fault(FaultKind.FAILS, "Arbitrary_Action_2", count=1)),
    ("object=cola_1 missing", Fault(FaultKind.MISSING, "cola_1")),
    ("object=cola_1  moved to=side_table_2", Fault(FaultKind.MOVED, "cola_1", to="side_table_2")),
    ("location=bar blocked", Fault(FaultKind.BLOCKED, "bar")),
])
def test_parse_fault_good(text: str, fault: Fault) -> None:
    assert parse_fault(text) == fault


@pytest.mark.parametrize("text", [
    "", "robot=PICO", "robot=PICO explodes", "PICO breaks at=20", "robot=PICO breaks at=soon",
    "robot=AMIGO slower=0", "robot=AMIGO slower=-2", "action=X fails=1.5", "object=cola_1 moved",
    "location=bar missing", "robot= breaks", "robot=PICO breaks slower=2",
])
def test_parse_fault_bad(text: str) -> None:
    with pytest.raises(UsageError) as err:
        parse_fault(text)
    assert "\n" not in str(err.value) and "--fault" in str(err.value)


@pytest.mark.parametrize("text", ["robot=R2D2 breaks at=1", "object=nothing missing",
                                  "object=cola_1 moved to=moon", "action=Fly fails=1"])
def test_fault_naming_unknown_individual(party, text: str) -> None:
    with pytest.raises(UsageError, match="no .* of that name"):
        MemoryWorld(party, faults=[parse_fault(text)])


# -------------------------------------------------------------- registry --
@pytest.mark.parametrize("name", sorted(WORLDS))
def test_world_registry(party, name: str) -> None:
    world = create_world(name, party, seed=1)
    world.start(step("AskOrder", robot="PICO", guest="guest_1"))
    [r] = run(world)
    assert r.ok and 100 <= r.end <= 102
    assert world.robot_location(CP + "PICO") == CP + "dock"


def test_unknown_world(party) -> None:
    with pytest.raises(UsageError, match="unknown world"):
        create_world("gazebo", party)
