"""World generation: reproducible bytes, the right counts, and worlds the loader accepts."""

from __future__ import annotations

from pathlib import Path

import pytest
from rdflib import RDF, Namespace

from compiler import generate
from compiler.errors import UsageError
from compiler.load import load

CP = Namespace("http://owlsplan.org/domains/cocktail_party#")
OP = Namespace("http://owlsplan.org/vocab#")
PROCESS_TTL = Path(__file__).parent.parent / "domains" / "cocktail_party" / "process.ttl"


def turtle(robots: int, guests: int, seed: int) -> bytes:
    return generate.generate_party(robots, guests, seed).serialize(format="turtle", encoding="utf-8")


def count(graph, cls) -> int:
    return len(set(graph.subjects(RDF.type, cls)))


def test_same_seed_same_bytes():
    assert turtle(3, 5, 42) == turtle(3, 5, 42)


@pytest.mark.parametrize(("a", "b"), [((3, 5, 1), (3, 5, 2)), ((2, 4, 1), (3, 4, 1)),
                                      ((2, 4, 1), (2, 5, 1))])
def test_different_arguments_different_worlds(a, b):
    assert turtle(*a) != turtle(*b)


def test_written_file_is_the_serialised_graph(tmp_path: Path):
    path = generate.write_party(tmp_path / "party", 2, 4, 7)
    assert path == tmp_path / "party" / "world.ttl"
    assert path.read_bytes() == turtle(2, 4, 7)


@pytest.mark.parametrize(("robots", "guests"), [(1, 1), (2, 4), (5, 9), (8, 20)])
def test_counts(robots: int, guests: int):
    g = generate.generate_party(robots, guests, seed=3)
    size = generate.PartySize(guests)
    assert count(g, OP.Robot) == robots
    assert count(g, CP.Guest) == guests
    assert count(g, CP.FullDrink) == size.full_drinks >= guests
    assert count(g, CP.EmptyDrink) == size.empties >= 1
    assert count(g, CP.OrderLocation) == count(g, CP.ServeLocation) == guests
    assert count(g, CP.StorageLocation) == size.full_storages + size.empty_storages


def test_robot_mix_alternates_arm_and_tray():
    g = generate.generate_party(5, 4, seed=1)
    names = generate.robot_names(5)
    assert names[:3] == ["AMIGO", "PICO", "robot_3"]
    for i, name in enumerate(names):
        kinds = {o for h in g.objects(CP[name], OP.hasActuator) for o in g.objects(h, RDF.type)}
        assert (OP.Arm in kinds) is (i % 2 == 0)
        assert (OP.Tray in kinds) is (i % 2 == 1)


def test_locations_kept_apart():
    g = generate.generate_party(4, 12, seed=5)
    points = [(float(g.value(s, OP.x)), float(g.value(s, OP.y)))
              for s in set(g.subjects(OP.x, None))]
    assert len(points) == len(generate.location_names(generate.PartySize(12)))
    gaps = [((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) ** 0.5
            for i, a in enumerate(points) for b in points[i + 1:]]
    assert min(gaps) >= generate.MIN_GAP_M


def test_generated_world_loads_with_the_party_processes(tmp_path: Path):
    world = generate.write_party(tmp_path / "w", 3, 6, 11)
    model = load([world, PROCESS_TTL])
    assert len(model.world.robots) == 3
    assert [p.name for p in model.top_level()] == ["CocktailParty"]
    party = next(p for p in model.composite if p.name == "CocktailParty")
    assert len(party.body.children) == 6 + 1  # one ServeGuest per guest, plus clearing up


def test_family_registry():
    assert generate.create_family("party").name == "party"
    with pytest.raises(UsageError, match="party"):
        generate.create_family("no_such_family")


def test_party_family_writes_world_and_names_the_process(tmp_path: Path):
    paths = generate.create_family("party").write(tmp_path, 4, robots=3, guests=2)
    assert paths == [tmp_path / "world.ttl", PROCESS_TTL.resolve()]
    assert paths[0].read_bytes() == turtle(3, 2, 4)


@pytest.mark.parametrize(("robots", "guests"), [(-1, 2), (2, 0)])
def test_bad_sizes_are_usage_errors(robots: int, guests: int):
    with pytest.raises(UsageError):
        generate.generate_party(robots, guests, 1)
