"""Instance families for benchmarks: `owlsplan generate <family> ...`.

A family writes ontology files (Turtle) from integer parameters and a seed and
returns the paths to compile together. The same parameters and seed always
give the same bytes: all randomness comes from `random.Random(seed)` and the
graphs hold no blank nodes. Families are registered in FAMILIES; every
family's `write` fills defaults and checks ranges before generating, and is a
picklable module-level callable (cells may run in other processes).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from rdflib import Graph

from compiler.errors import UsageError
from compiler.gen_fleet import write_fleet
from compiler.gen_nested import write_nested
from compiler.gen_party import (  # noqa: F401 - the party API, kept importable from here
    CP,
    MIN_GAP_M,
    PARTY_PROCESS,
    PartySize,
    generate_party,
    location_names,
    robot_names,
    write_party_family,
)
from compiler.gen_turtle import write_turtle


@dataclass(frozen=True)
class Family:
    """A parametrised instance family: write(out_dir, seed, **params) -> input paths."""

    name: str
    params: dict[str, int]  # parameter name -> default
    write: Callable[..., list[Path]]
    description: str = ""
    ranges: dict[str, tuple[int, int]] = field(default_factory=dict)  # name -> (min, max), inclusive


def check_params(name: str, defaults: Mapping[str, int], ranges: Mapping[str, tuple[int, int]],
                 given: Mapping[str, int]) -> dict[str, int]:
    """The full parameter set of family `name`: defaults overridden by `given`, each in range."""
    unknown = sorted(set(given) - set(defaults))
    if unknown:
        raise UsageError(f"family {name!r} has no parameter {unknown[0]!r} "
                         f"(known: {', '.join(defaults)})")
    params = {**defaults, **given}
    for key, value in params.items():
        low, high = ranges.get(key, (0, 10**6))
        if not isinstance(value, int) or not low <= value <= high:
            raise UsageError(f"family {name!r}: {key} must be an integer in {low}..{high} (got {value!r})")
    return params


def _checked_write(name: str, defaults: dict[str, int], ranges: dict[str, tuple[int, int]],
                   raw: Callable[..., list[Path]], out_dir: Path, seed: int, **given: int) -> list[Path]:
    """Check the parameters, then write the instance files into out_dir."""
    return raw(Path(out_dir), int(seed), **check_params(name, defaults, ranges, given))


def family(name: str, params: dict[str, int], ranges: dict[str, tuple[int, int]],
           raw: Callable[..., list[Path]], description: str) -> Family:
    """A Family whose write checks its parameters before calling `raw`."""
    write = partial(_checked_write, name, params, ranges, raw)
    return Family(name, params, write, description, ranges)


FAMILIES: dict[str, Family] = {
    "party": family("party", {"robots": 2, "guests": 4}, {"robots": (1, 64), "guests": (1, 200)},
                    write_party_family, "cocktail party: serve every guest, clear the empties"),
    "nested": family("nested", {"depth": 2, "branching": 2, "robots": 2},
                     {"depth": (1, 6), "branching": (1, 4), "robots": (1, 16)}, write_nested,
                     "construct tree cycling Sequence/Split-Join/Choice/Any-Order/Repeat-While/If"),
    "fleet": family("fleet", {"robots": 4, "locations": 6, "tasks": 8},
                    {"robots": (2, 32), "locations": (2, 64), "tasks": (1, 128)}, write_fleet,
                    "many robots with mixed capabilities, many sites: a Split-Join of tasks"),
}


def create_family(name: str) -> Family:
    """The family called `name`; UsageError listing the known ones."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise UsageError(
            f"unknown instance family {name!r} (known: {', '.join(sorted(FAMILIES))})") from None


def write_world(graph: Graph, out_dir: Path) -> Path:
    """Write `graph` as out_dir/world.ttl (creating the folder) and return the path."""
    return write_turtle(graph, Path(out_dir) / "world.ttl")


def write_party(out_dir: Path, robots: int, guests: int, seed: int) -> Path:
    """Generate a party world and write it to out_dir/world.ttl."""
    return write_world(generate_party(robots, guests, seed), Path(out_dir))


def parse_params(items: Iterable[str]) -> dict[str, int]:
    """Family parameters from `name=value` strings (the CLI's --param)."""
    params: dict[str, int] = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            params[key.strip()] = int(value)
        except ValueError:
            sep = ""
        if not sep or not key.strip():
            raise UsageError(f"--param {item!r}: expected name=integer, e.g. depth=3")
    return params
