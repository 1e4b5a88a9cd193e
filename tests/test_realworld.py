"""Real-world OWL-S files (tests/data/realworld, see SOURCES.md): world reading and full loading."""

from __future__ import annotations

import logging
import urllib.request
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
from rdflib import Graph

from compiler import model as m
from compiler.errors import UnsupportedError
from compiler.world import build_world

DATA = Path(__file__).parent / "data" / "realworld"
FILES = sorted(p.name for p in DATA.iterdir() if p.suffix in (".owl", ".owls"))
CHOICE = "http://on.cs.unibas.ch/owl-s/1.1/Choice.owl#"
OWLS_PARTS = ("Input", "Output", "Perform", "Profile", "Service", "Sequence", "Produce",
              "AtomicProcess", "CompositeProcess", "Loc", "InputBinding", "OutputBinding")


@pytest.fixture(autouse=True)
def no_network(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every file imports ontologies that are not here: fetching any of them is a failure."""
    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError(f"network access attempted: {args}")

    monkeypatch.setattr(urllib.request, "urlopen", refuse)


def rdf_graph(name: str) -> Graph:
    """The vocabulary plus one real-world file, parsed by rdflib directly (not the loader)."""
    g = Graph()
    g.parse(str(resources.files("compiler") / "data" / "owlsplan.ttl"))
    logging.getLogger("rdflib.term").setLevel(logging.CRITICAL)  # XML literals without xmlns
    g.parse(DATA / name, format="xml")
    return g


def test_catalogue_is_documented() -> None:
    sources = (DATA / "SOURCES.md").read_text(encoding="utf-8")
    assert len(FILES) >= 4
    assert all(f"`{name}`" in sources for name in FILES)
    assert all((DATA / name).stat().st_size < 60_000 for name in FILES)


# ------------------------------------------------------- world reading ---
@pytest.mark.parametrize("name", FILES)
def test_world_of_web_services_has_no_robots_and_no_program_parts(name: str) -> None:
    world = build_world(rdf_graph(name))
    assert world.robots == {} and world.locations == {}
    for thing in world.things.values():
        assert not any(t.rsplit("#", 1)[-1] in OWLS_PARTS for t in thing.types), thing
    assert all(a.args and isinstance(a.args[0], m.Const) for a in world.facts)


def test_choice_individuals_and_inferred_classes() -> None:
    world = build_world(rdf_graph("owlsapi_1.1_Choice.owl"))
    assert set(world.things) == {CHOICE + n for n in
                                 ("Einstein", "AlbertEinstein", "Curie", "MarieCurie")}
    einstein = world.things[CHOICE + "Einstein"]
    assert einstein.types == {CHOICE + c for c in ("Professor", "FacultyMember", "Person", "Man")}
    assert m.Atom(CHOICE + "Person", (m.Const(CHOICE + "Curie"),)) in world.facts
    assert world.is_subclass(CHOICE + "Woman", CHOICE + "Person")
    assert not world.is_subclass(CHOICE + "Book", CHOICE + "Person")


def test_equivalent_restriction_does_not_break_reasoning() -> None:
    world = build_world(rdf_graph("owlsapi_1.2_RepeatUntil.owl"))
    person = "http://on.cs.unibas.ch/owl-s/1.2/RepeatUntil.owl#Person"
    assert person in world.superclasses


# ------------------------------------------------------ full loading -----
@pytest.fixture(scope="module")
def load() -> Any:
    """The loader's entry point."""
    from compiler.load import load as load_fn

    return load_fn


def by_local(model: m.ProcessModel, local: str) -> m.AtomicProcess | m.CompositeProcess:
    """The process whose URI ends in #local."""
    found = [p for p in model.processes.values() if p.uri.endswith("#" + local)]
    assert len(found) == 1, f"{local}: {sorted(model.processes)}"
    return found[0]


def param(process: m.Process, local: str) -> m.Parameter:
    return next(p for p in process.parameters if p.uri.endswith("#" + local))


@pytest.mark.parametrize("name, version, atomic, composite", [
    ("owlsapi_1.1_AnyOrder.owl", "1.1", 1, 1),
    ("owlsapi_1.1_Choice.owl", "1.1", 0, 4),
    ("owlsapi_1.1_IfThenElse-1.owl", "1.1", 0, 1),
    ("humidity_by_city.owls", "1.2", 1, 0),
    ("owlstc3_author_booktaxedprice_service.owls", "1.1", 1, 0),
])
def test_process_counts(load: Any, name: str, version: str, atomic: int, composite: int) -> None:
    model = load([DATA / name])
    assert (len(model.atomic), len(model.composite)) == (atomic, composite)
    assert model.owls_version == version
    assert all(p.agent is None for p in model.atomic)  # web services: no robot acts


def test_any_order_of_three_performs(load: Any) -> None:
    model = load([DATA / "owlsapi_1.1_AnyOrder.owl"])
    body = by_local(model, "AnyOrderProcess").body
    assert isinstance(body, m.AnyOrder) and len(body.children) == 3
    log = by_local(model, "LogProcess")
    assert all(isinstance(c, m.Perform) and c.process == log.uri for c in body.children)
    assert param(log, "text").is_data and param(log, "text").type == m.XSD + "string"


def test_choice_is_the_only_goal(load: Any) -> None:
    model = load([DATA / "owlsapi_1.1_Choice.owl"])
    top = model.top_level()
    assert [p.uri for p in top] == [CHOICE + "ChoiceProcess"]
    body = top[0].body
    assert isinstance(body, m.Choice) and len(body.children) == 3
    assert all(isinstance(c, m.Sequence) for c in body.children)


def test_if_then_else_on_float_inputs(load: Any) -> None:
    model = load([DATA / "owlsapi_1.1_IfThenElse-1.owl"])
    proc = by_local(model, "IfThenElseProcess")
    assert all(p.is_data and p.type == m.XSD + "float" for p in proc.inputs)
    body = proc.body
    assert isinstance(body, m.IfThenElse)
    # swrlb:lessThan(inputNumber1, inputNumber2), relative URIs resolved against the file
    assert body.condition == m.Compare("<", param(proc, "inputNumber1").var,
                                       param(proc, "inputNumber2").var)


@pytest.mark.parametrize("name, local", [
    ("humidity_by_city.owls", "_CITY"),
    ("owlstc3_author_booktaxedprice_service.owls", "_AUTHOR"),
])
def test_undefined_concepts_become_plain_types(load: Any, name: str, local: str) -> None:
    model = load([DATA / name])
    (proc,) = model.atomic
    p = param(proc, local)
    assert not p.is_data and p.role is m.Role.INPUT
    assert model.world.superclasses.get(p.type, frozenset()) == frozenset()


@pytest.mark.parametrize("name, construct, atomic", [
    ("owlsapi_1.2_RepeatWhile.owl", m.RepeatWhile, "IncrementProcess"),
    ("owlsapi_1.2_RepeatUntil.owl", m.RepeatUntil, "MakeDietProcess"),
])
def test_loops_load_or_reject_set_clearly(load: Any, name: str, construct: type,
                                          atomic: str) -> None:
    # OWL-S 1.2 `Set` (assignment to a Loc) is outside DESIGN.md's construct list:
    # either it is read as data flow and the loop is there, or the error names it.
    try:
        model = load([DATA / name])
    except UnsupportedError as err:
        assert "Set" in str(err) and "\n" not in str(err)
        return
    loops = [c for p in model.composite if p.body for c in m.walk(p.body)
             if isinstance(c, construct)]
    assert len(loops) == 1
    assert by_local(model, atomic).agent is None
