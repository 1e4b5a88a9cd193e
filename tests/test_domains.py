"""Every shipped domain loads, with the counts its files were written to have."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from compiler import model as m
from compiler.load import load

DOMAINS = Path(__file__).parent.parent / "domains"
CATALOGUE = sorted(p for p in (DOMAINS / "catalogue").iterdir() if p.is_dir())
CHECK_KEYS = {"steps", "order", "overlap", "no_overlap", "same_robot", "different_robot",
              "robot_of", "robots_used", "makespan_s", "exactly_one_of", "optimal_only",
              "real_durations", "runtime"}
PAIR_KEYS = ("order", "overlap", "no_overlap", "same_robot", "different_robot")


def names(items) -> set[str]:
    return {i.name for i in items}


def expected(folder: Path) -> dict:
    return json.loads((folder / "expected.json").read_text())


@pytest.fixture(scope="module")
def party() -> m.ProcessModel:
    return load([DOMAINS / "cocktail_party"])


def test_catalogue_has_every_seed_test():
    ids = {p.name for p in CATALOGUE}
    assert {"A1.1", "A1.8", "A2.3", "B1.2.8", "B2.6", "B3", "C3", "D1.2.2", "D2", "E2"} <= ids
    assert len(ids) == 40


@pytest.mark.parametrize("folder", CATALOGUE, ids=lambda p: p.name)
def test_catalogue_test_loads_with_its_goal(folder: Path):
    exp = expected(folder)
    model = load([folder])
    assert [p.name for p in model.top_level()] == [exp["goal"]]
    mentioned = set(exp.get("steps", {})) | set(exp.get("robot_of", {}))
    mentioned |= {n for key in PAIR_KEYS for pair in exp.get(key, []) for n in pair}
    assert mentioned <= names(model.processes.values())
    assert set(exp.get("robot_of", {}).values()) <= names(model.world.robots.values())


@pytest.mark.parametrize("folder", CATALOGUE, ids=lambda p: p.name)
def test_expected_json_follows_the_schema(folder: Path):
    exp = expected(folder)
    assert exp["id"] == folder.name and exp["title"]
    assert exp["solvable"] is (exp["no_plan_reason"] is None)
    extra = set(exp) - {"id", "title", "goal", "solvable", "no_plan_reason"}
    assert extra <= CHECK_KEYS
    assert set(exp.get("optimal_only", [])) <= extra
    assert all(len(pair) == 2 for key in PAIR_KEYS for pair in exp.get(key, []))


@pytest.mark.parametrize(("test_id", "robots", "order_locations"), [
    ("C1.1", 2, 1), ("C1.2", 1, 0), ("C2.1", 1, 2), ("C2.2", 0, 1), ("C3", 2, 2), ("D1.3", 1, 0),
])
def test_catalogue_worlds_vary_as_the_seed_says(test_id: str, robots: int, order_locations: int):
    world = load([DOMAINS / "catalogue" / test_id]).world
    assert len(world.robots) == robots
    order = [loc for loc in world.locations.values()
             if any(t.endswith("#OrderLocation") for t in loc.types)]
    assert len(order) == order_locations


def test_catalogue_capabilities_and_shared_robot():
    model = load([DOMAINS / "catalogue" / "D1.1"])
    (arm_action,) = model.atomic
    assert arm_action.requires == ("http://owlsplan.org/vocab#Arm",)
    capable = [r.name for r in model.world.robots.values() if r.has_capability(arm_action.requires[0])]
    assert capable == ["AMIGO"]
    goal = load([DOMAINS / "catalogue" / "B1.2.2"]).top_level()[0]
    robot_vars = {p.arg(p.process + "_robot") for p in m.walk(goal.body) if isinstance(p, m.Perform)}
    assert robot_vars == {goal.inputs[0].var}


def test_party_counts(party: m.ProcessModel):
    assert len(party.atomic) == 9 and len(party.composite) == 9
    assert names(party.world.robots.values()) == {"AMIGO", "PICO"}
    assert len(party.world.locations) == 14
    assert [p.name for p in party.top_level()] == ["CocktailParty"]
    kinds = {"Sequence", "SplitJoin", "IfThenElse", "RepeatWhile", "Choice", "Perform"}
    used = {type(c).__name__ for p in party.composite for c in m.walk(p.body)}
    assert kinds <= used


def test_party_capabilities(party: m.ProcessModel):
    amigo, pico = (party.world.robots[u] for u in sorted(party.world.robots))
    by_name = {p.name: p for p in party.atomic}
    arm, tray, cam = (by_name[n].requires[0] for n in ("PickUp", "Deliver", "DetectDrink"))
    assert amigo.has_capability(arm) and not pico.has_capability(arm)
    assert pico.has_capability(tray) and not amigo.has_capability(tray)
    assert amigo.has_capability(cam) and pico.has_capability(cam)  # a Kinect is a Camera
    assert by_name["AskOrder"].assumed[0][1] == m.Const(
        "http://owlsplan.org/domains/cocktail_party#cola")
    assert by_name["PlaceOnTray"].agent.endswith("PlaceOnTray_robot")


def test_party_order_flows_by_value_of(party: m.ProcessModel):
    serve_guest = next(p for p in party.composite if p.name == "ServeGuest")
    take, serve = serve_guest.body.children
    order_uri = next(p.uri for p in party.process(take.process).outputs)
    kind_uri = next(p.uri for p in party.process(serve.process).inputs if p.name.endswith("kind"))
    assert serve.arg(kind_uri) == take.arg(order_uri)


def test_hospital_loads():
    model = load([DOMAINS / "hospital"])
    assert [p.name for p in model.top_level()] == ["MorningRound"]
    assert len(model.atomic) == 5 and len(model.world.robots) == 2
    record = next(p for p in model.atomic if p.name == "RecordDelivery")
    assert record.agent is None and any(p.is_data for p in record.inputs)
    used = {type(c).__name__ for p in model.composite for c in m.walk(p.body)}
    assert {"AnyOrder", "Choice", "IfThenElse", "Sequence"} <= used
