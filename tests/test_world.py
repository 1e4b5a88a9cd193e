"""World loading: class closure, robots/hardware/locations/things, facts, names, errors."""

from __future__ import annotations

import urllib.request
from importlib import resources
from pathlib import Path

import pytest
from rdflib import Graph

from compiler import classes
from compiler import model as m
from compiler.errors import InputError, ModelError, OwlsError
from compiler.world import NameTable, build_world, literal_value, pddl_safe

DATA = Path(__file__).parent / "data" / "world"
OP = "http://owlsplan.org/vocab#"
EX = "http://example.org/w#"
PARTY = "http://example.org/party#"


def graph_of(*names: str) -> Graph:
    """The extension vocabulary plus the given test files."""
    g = Graph()
    g.parse(str(resources.files("compiler") / "data" / "owlsplan.ttl"))
    for name in names:
        g.parse(DATA / name)
    return g


@pytest.fixture(autouse=True)
def no_network(monkeypatch: pytest.MonkeyPatch) -> None:
    """Any fetch in any test of this file is a failure."""
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError(f"network access attempted: {args}")

    monkeypatch.setattr(urllib.request, "urlopen", refuse)


@pytest.fixture(scope="module")
def party() -> m.World:
    return build_world(graph_of("party.ttl"))


# ------------------------------------------------------------ subsumption --
@pytest.mark.parametrize("robot, capability, expected", [
    ("AMIGO", "Camera", True),   # Kinect < DepthCamera < Camera
    ("AMIGO", "Arm", True),      # ex:Gripper < op:Arm, plus a plain op:Arm
    ("AMIGO", "Sensor", True),
    ("AMIGO", "Tray", False),
    ("PICO", "Camera", True),
    ("PICO", "Arm", False),
    ("PICO", "Actuator", True),  # Tray < Actuator
])
def test_capabilities_follow_subsumption(party: m.World, robot: str, capability: str,
                                         expected: bool) -> None:
    assert party.robots[PARTY + robot].has_capability(OP + capability) is expected


def test_user_subclass_of_arm_counts_as_arm(party: m.World) -> None:
    left = party.individual(PARTY + "amigo_left")
    assert isinstance(left, m.Hardware)
    assert {PARTY + "Gripper", OP + "Arm", OP + "Actuator", OP + "Hardware"} <= left.types
    assert party.is_subclass(PARTY + "Gripper", OP + "Hardware")
    assert not party.is_subclass(OP + "Arm", PARTY + "Gripper")


def test_closure_follows_equivalence_and_conjunctions() -> None:
    g = graph_of()
    g.parse(data="""
        @prefix op: <http://owlsplan.org/vocab#> . @prefix owl: <http://www.w3.org/2002/07/owl#> .
        @prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> . @prefix ex: <http://example.org/w#> .
        ex:Cam owl:equivalentClass op:Kinect .
        ex:Grip owl:equivalentClass [ owl:intersectionOf ( op:Arm
            [ a owl:Restriction ; owl:onProperty op:at ; owl:someValuesFrom op:Location ] ) ] .
        ex:thing a ex:NeverDefined .
        ex:TwoArms owl:equivalentClass [ owl:intersectionOf ( op:Robot [ a owl:Restriction ;
            owl:onProperty op:hasActuator ; owl:minCardinality 2 ] ) ] .
        ex:Amigo rdfs:subClassOf ex:TwoArms .
        """, format="turtle")
    closure = classes.superclass_closure(g)
    assert {OP + "Kinect", OP + "Camera", OP + "Hardware"} <= closure[EX + "Cam"]
    assert EX + "Cam" in closure[OP + "Kinect"]  # equivalence runs both ways
    assert closure[EX + "Grip"] == {OP + "Arm", OP + "Actuator", OP + "Hardware"}
    assert closure[EX + "NeverDefined"] == frozenset()
    assert closure[EX + "Amigo"] == {EX + "TwoArms", OP + "Robot"}  # literal-bearing restriction
    assert not any(c.startswith("http://www.w3.org/") for c in closure)


def test_each_call_uses_a_fresh_owlready_world() -> None:
    g1 = graph_of()
    g1.parse(data="<http://example.org/w#A> <http://www.w3.org/2000/01/rdf-schema#subClassOf> "
                  "<http://owlsplan.org/vocab#Arm> .", format="nt")
    assert OP + "Arm" in classes.superclass_closure(g1)[EX + "A"]
    g2 = graph_of()
    g2.parse(data="<http://example.org/w#A> <http://www.w3.org/2000/01/rdf-schema#subClassOf> "
                  "<http://owlsplan.org/vocab#Tray> .", format="nt")
    assert classes.superclass_closure(g2)[EX + "A"] == {OP + "Tray", OP + "Actuator",
                                                         OP + "Hardware"}


# ---------------------------------------------------------------- network --
def test_imports_are_never_fetched(party: m.World) -> None:
    # party.ttl imports a URL that does not exist; the autouse fixture fails on any fetch.
    assert len(party.robots) == 2


def test_guard_blocks_urlopen_inside_reasoning() -> None:
    with classes._no_network(), pytest.raises(ModelError, match="network"):
        urllib.request.urlopen("http://example.org/onto.owl")


# ------------------------------------------------------- world structure --
def test_robots_locations_things(party: m.World) -> None:
    amigo, pico = party.robots[PARTY + "AMIGO"], party.robots[PARTY + "PICO"]
    assert (amigo.location, amigo.speed, len(amigo.hardware)) == (PARTY + "start", 0.5, 3)
    assert (pico.speed, len(pico.hardware)) == (1.0, 2)  # default speed
    assert set(party.locations) == {PARTY + "start", PARTY + "table"}
    assert party.locations[PARTY + "table"].coords == (3.5, -1.25)
    assert party.things[PARTY + "can1"].location == PARTY + "table"
    assert party.things[PARTY + "guest1"].types == {PARTY + "Guest"}  # class defined nowhere
    assert party.tick == 0.1


def test_3d_coordinates_tick_and_anonymous_hardware() -> None:
    world = build_world(graph_of("world3d.ttl"))
    assert world.locations[EX + "pad"].coords == (1.0, 2.0, 3.5)
    assert world.locations[EX + "shelf-top"].name == "shelf_top"
    assert world.tick == 0.25
    drone = world.robots[EX + "drone"]
    assert drone.speed == 1.0
    assert drone.has_capability(OP + "Camera")
    rotor = next(h for h in drone.hardware if h.uri == EX + "rotor")
    assert OP + "Actuator" in rotor.types  # untyped: typed by the range of op:hasActuator
    camera = next(h for h in drone.hardware if h.uri != EX + "rotor")
    assert camera.name == "camera"


def test_owls_parts_are_not_individuals() -> None:
    world = build_world(graph_of("owls_parts.ttl"))
    assert world.things == {}
    assert len(world.locations) == 5


def test_names_are_unique_case_insensitively() -> None:
    world = build_world(graph_of("owls_parts.ttl"))
    names = {loc.uri.rsplit("#", 1)[-1].rsplit(":", 1)[-1]: loc.name
             for loc in world.locations.values()}
    assert len({n.lower() for n in names.values()}) == 5
    assert names["Kitchen"] == "Kitchen"
    assert (names["kitchen"], names["kitchen_2"]) == ("kitchen_3", "kitchen_2")
    assert names["room%201"] == "room_201"
    assert names["2nd"] == "x2nd"


# ------------------------------------------------------------------ facts --
def test_facts(party: m.World) -> None:
    def has(pred: str, *args: object) -> bool:
        consts = tuple(a if isinstance(a, m.Const) else m.Const(str(a)) for a in args)
        return m.Atom(pred, consts) in party.facts

    assert has(PARTY + "Drink", PARTY + "can1")  # inferred membership
    assert has(OP + "Robot", PARTY + "AMIGO")
    assert has(OP + "at", PARTY + "can1", PARTY + "table")
    assert has(OP + "hasHardware", PARTY + "AMIGO", PARTY + "amigo_left")  # super-property
    assert has(PARTY + "holds", PARTY + "guest1", PARTY + "can1")
    xsd = m.XSD
    assert has(PARTY + "volume", PARTY + "can1", m.Const(330, xsd + "integer"))
    assert has(PARTY + "flavour", PARTY + "can1", m.Const("cherry", xsd + "string"))
    preds = {f.predicate for f in party.facts}
    assert not preds & {OP + "x", OP + "y", OP + "speed", OP + "tickSeconds"}
    assert not any(p.startswith("http://www.w3.org/") for p in preds)  # rdf:type, rdfs:label
    assert all(a.datatype is not None or a.value in {i.uri for i in party.individuals()}
               for f in party.facts for a in f.args)


@pytest.mark.parametrize("lexical, datatype, value", [
    ("42", "integer", 42), ("3.5", "decimal", 3.5), ("1e3", "double", 1000.0),
    ("true", "boolean", True), ("hi", "string", "hi"),
])
def test_literal_values(lexical: str, datatype: str, value: object) -> None:
    from rdflib import Literal, URIRef
    const = literal_value(Literal(lexical, datatype=URIRef(m.XSD + datatype)), EX + "s")
    assert const == m.Const(value, m.XSD + datatype)
    assert type(const.value) is type(value)


def test_ill_typed_number_names_subject() -> None:
    from rdflib import Literal, URIRef
    with pytest.raises(ModelError, match="example.org/w#s.*not a valid integer"):
        literal_value(Literal("abc", datatype=URIRef(m.XSD + "integer")), EX + "s")


# ------------------------------------------------------------------ names --
@pytest.mark.parametrize("local, safe", [
    ("AMIGO", "AMIGO"), ("left-arm", "left_arm"), ("3rd", "x3rd"), ("_x", "x"),
    ("", "x"), ("a b.c", "a_b_c"), ("caf\u00e9", "caf"),
])
def test_pddl_safe(local: str, safe: str) -> None:
    assert pddl_safe(local) == safe


def test_name_table_suffixes_collisions() -> None:
    table = NameTable()
    assert [table.unique(n) for n in ("a", "A", "a", "a-2")] == ["a", "A_2", "a_3", "a_2_2"]


# ----------------------------------------------------------------- errors --
@pytest.mark.parametrize("name, uri, fragment", [
    ("err_at_unknown.ttl", "r", "not a known location"),
    ("err_at_not_location.ttl", "r", "not a known location"),
    ("err_speed_negative.ttl", "r", "speed -0.5 must be a positive"),
    ("err_speed_zero.ttl", "r", "speed 0.0 must be a positive"),
    ("err_speed_nan.ttl", "r", "speed nan must be a positive"),
    ("err_coord_nan.ttl", "l", "not finite"),
    ("err_coord_inf.ttl", "l", "not finite"),
    ("err_no_coords.ttl", "l", "no coordinates"),
    ("err_shared_hardware.ttl", "arm", "mounted on both"),
])
def test_errors_name_the_individual(name: str, uri: str, fragment: str) -> None:
    with pytest.raises(ModelError) as err:
        build_world(graph_of(name))
    assert err.value.uri == EX + uri
    assert fragment in str(err.value)
    assert "(" in str(err.value) or "give" in str(err.value)  # says what to do
    assert isinstance(err.value, OwlsError) and "\n" not in str(err.value)


def test_conflicting_ticks_are_an_error() -> None:
    g = graph_of("world3d.ttl")
    g.parse(data='<http://example.org/w#other> <http://owlsplan.org/vocab#tickSeconds> "0.5" .',
            format="nt")
    with pytest.raises(ModelError, match="conflicting op:tickSeconds"):
        build_world(g)


def test_unreadable_triples_are_an_input_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(classes, "_ntriples_without_imports", lambda g, c: b"<broken")
    with pytest.raises(InputError, match="owlready2 could not read"):
        classes.superclass_closure(graph_of())
