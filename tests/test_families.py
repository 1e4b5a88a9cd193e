"""Instance families: reproducible files, every encoding compiles, small instances plan, clear errors."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest
from rdflib import RDF, Graph, Namespace

from cli import main
from compiler import gen_fleet, gen_nested, gen_party
from compiler.encodings import ENCODINGS
from compiler.errors import UsageError
from compiler.generate import FAMILIES, create_family, parse_params
from compiler.load import load
from compiler.pipeline import compile_files
from runtime.planning import plan_compiled

PROCESS = Namespace("http://www.daml.org/services/owl-s/1.2/Process.owl#")
# the smallest instances worth planning; the defaults elsewhere
SMALL = {
    "party": {"robots": 2, "guests": 1},
    "nested": {"depth": 2, "branching": 2, "robots": 1},
    "fleet": {"robots": 2, "locations": 2, "tasks": 3},
}
PLANNER_TIMEOUT = 30.0  # aries on a loaded 2-core machine; these take about a second when quiet


def written(tmp_path: Path, family: str, seed: int, name: str, **params: int) -> dict[str, bytes]:
    """The files a family writes into tmp_path/name, by file name."""
    paths = create_family(family).write(tmp_path / name, seed, **params)
    assert all(p.is_file() for p in paths)
    return {p.name: p.read_bytes() for p in paths if p.is_relative_to(tmp_path)}


def test_registry_covers_the_families() -> None:
    assert set(SMALL) == set(FAMILIES)
    for name, fam in FAMILIES.items():
        assert create_family(name) is fam and fam.name == name and fam.description
        assert set(fam.ranges) == set(fam.params)
        assert all(lo <= fam.params[k] <= hi for k, (lo, hi) in fam.ranges.items())
    with pytest.raises(UsageError, match="fleet, nested, party"):
        create_family("forest")


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_same_seed_same_bytes_other_seed_other_bytes(tmp_path: Path, family: str) -> None:
    a = written(tmp_path, family, 5, "a")
    assert a == written(tmp_path, family, 5, "b")
    assert a != written(tmp_path, family, 6, "c")
    assert not any(b"_:" in text for text in a.values())  # no blank nodes, whose ids would vary


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_defaults_fill_missing_parameters(tmp_path: Path, family: str) -> None:
    fam = create_family(family)
    assert written(tmp_path, family, 1, "a") == written(tmp_path, family, 1, "b", **fam.params)


@functools.cache
def small_inputs(family: str, root: Path) -> list[Path]:
    return create_family(family).write(root / family, 2, **SMALL[family])


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_compiles_for_every_encoding(tmp_path_factory, family: str, encoding: str) -> None:
    root = tmp_path_factory.getbasetemp() / "small"
    comp = compile_files(small_inputs(family, root), encoding=encoding)
    assert comp.model.world.robots and comp.compiled.problem is not None


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_small_instances_are_solvable_by_aries(tmp_path_factory, family: str) -> None:
    root = tmp_path_factory.getbasetemp() / "small"
    comp = compile_files(small_inputs(family, root), encoding="htn")
    result = plan_compiled(comp, planner="aries", timeout=PLANNER_TIMEOUT, polish=False)
    assert result.plan.steps  # plan_compiled returns validated plans only


def kind(g: Graph, node) -> str:
    return str(g.value(node, RDF.type)).rsplit("#", 1)[-1]


@pytest.mark.parametrize("seed", range(6))
def test_nested_levels_cycle_over_every_construct(seed: int) -> None:
    """Depth 6 uses all six construct kinds; the seed picks the root's kind."""
    g = gen_nested.nested_process(6, 1, seed)
    root = g.value(gen_nested.NS.Nested, PROCESS.composedOf)
    assert kind(g, root) == gen_nested.KINDS[seed % 6]
    assert set(gen_nested.KINDS) <= {str(o).rsplit("#", 1)[-1] for o in g.objects(None, RDF.type)}


def test_nested_tree_sizes() -> None:
    """Seed 0 starts with Sequence then Split-Join: branching^2 leaves at depth 2."""
    g = gen_nested.nested_process(2, 3, 0)
    performs = set(g.subjects(RDF.type, PROCESS.Perform))
    assert len([p for p in performs if str(p).rsplit("#", 1)[-1].startswith("p")]) == 9


@pytest.mark.parametrize("robots", [2, 3, 4, 5, 9, 32])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fleet_covers_every_capability_and_mixes_them(robots: int, seed: int) -> None:
    import random

    rng = random.Random(seed)
    kits = [gen_fleet.capabilities(rng, r, robots) for r in range(robots)]
    assert set().union(*kits) == set(gen_fleet.TASKS)
    assert all(kits)
    if robots >= 9:
        assert any(len(k) < len(gen_fleet.TASKS) for k in kits)  # some robots lack some


def test_fleet_world_loads_with_its_counts(tmp_path: Path) -> None:
    model = load(create_family("fleet").write(tmp_path, 4, robots=10, locations=12, tasks=20))
    assert len(model.world.robots) == 10
    assert sum(str(gen_fleet.NS.Site) in loc.types for loc in model.world.locations.values()) == 12
    fleet = next(p for p in model.composite if p.name == "Fleet")
    assert len(fleet.body.children) == 20


def test_party_family_returns_the_process_file(tmp_path: Path) -> None:
    paths = create_family("party").write(tmp_path, 1, guests=2)
    assert paths[0] == tmp_path / "world.ttl" and paths[1].name == "process.ttl"
    g = Graph().parse(paths[0])
    assert len(set(g.subjects(RDF.type, gen_party.CP.Guest))) == 2
    assert len(set(g.subjects(RDF.type, gen_party.OP.Robot))) == 2  # the default


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_cli_generate_every_family(capsys, tmp_path: Path, family: str) -> None:
    params = [a for k, v in SMALL[family].items() for a in ("--param", f"{k}={v}")]
    assert main(["generate", family, "--out", str(tmp_path), "--seed", "3", *params]) == 0
    out = capsys.readouterr().out
    assert str(tmp_path / "world.ttl") in out


def test_cli_robots_and_guests_options(capsys, tmp_path: Path) -> None:
    assert main(["generate", "fleet", "--out", str(tmp_path / "a"), "--robots", "3"]) == 0
    assert main(["generate", "fleet", "--out", str(tmp_path / "b"), "--param", "robots=3"]) == 0
    assert (tmp_path / "a" / "world.ttl").read_bytes() == (tmp_path / "b" / "world.ttl").read_bytes()


@pytest.mark.parametrize(("argv", "message"), [
    (["nested", "--param", "depth=7"], "depth must be an integer in 1..6"),
    (["nested", "--param", "width=2"], "has no parameter 'width'"),
    (["nested", "--param", "depth"], "expected name=integer"),
    (["nested", "--param", "depth=two"], "expected name=integer"),
    (["nested", "--guests", "3"], "has no parameter 'guests'"),
    (["fleet", "--robots", "1"], "robots must be an integer in 2..32"),
    (["party", "--guests", "0"], "guests must be an integer in 1..200"),
    (["forest"], "unknown instance family 'forest'"),
])
def test_cli_parameter_errors_exit_2(capsys, tmp_path: Path, argv: list[str], message: str) -> None:
    assert main(["generate", argv[0], "--out", str(tmp_path), *argv[1:]]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not any(tmp_path.iterdir())  # nothing written on bad usage


def test_parse_params() -> None:
    assert parse_params(["depth=3", " robots = 2"]) == {"depth": 3, "robots": 2}
    with pytest.raises(UsageError):
        parse_params(["=3"])


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_families_pickle(tmp_path: Path, family: str) -> None:
    """Cells may run in other processes (Dask): a family travels by pickle and still writes."""
    import pickle

    copy = pickle.loads(pickle.dumps(create_family(family)))
    assert copy.write(tmp_path / "a", 1) == create_family(family).write(tmp_path / "a", 1)
