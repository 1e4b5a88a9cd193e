"""The benchmark matrix: instances (family + parameters + seed) crossed with planners and encodings.

Cells whose planner does not take the encoding are kept as `n/a` so the
table shows the whole grid; the planner's registry entry decides, not a list
of exceptions: runtime.planners for the engines, batch.pseudo for owlsplan's
own searches (baseline, greedy, auto; `auto` also needs an installed engine
for the encoding). The cell keeps the reason as its `refusal`. A
pseudo-planner that plans on the model (baseline, greedy) needs no encoding:
one cell per instance, encoding `-`.
"""

from __future__ import annotations

import itertools
import json
import logging
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from batch.pseudo import PSEUDO_PLANNERS, not_taken, pseudo_planner
from compiler.errors import UsageError

log = logging.getLogger(__name__)

NO_ENCODING = "-"
ENCODINGS = ("htn", "flat", "classical")
DEFAULT_MEMORY_MB = 4096
COMPILE_ALLOWANCE_S = 120.0  # added to the planner timeout for the cell's hard wall-clock limit


@dataclass(frozen=True)
class Instance:
    """One generated problem: a family, its parameters and a seed."""

    family: str
    params: tuple[tuple[str, int], ...]
    seed: int = 0

    @property
    def id(self) -> str:
        return "-".join([self.family, *(f"{k}{v}" for k, v in self.params), f"s{self.seed}"])

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "family": self.family, "params": dict(self.params), "seed": self.seed}

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> Instance:
        return cls(doc["family"], tuple(doc["params"].items()), doc["seed"])


@dataclass(frozen=True)
class Cell:
    """One run: an instance with one planner on one encoding, under limits."""

    instance: Instance
    planner: str
    encoding: str
    timeout: float
    memory_mb: int = DEFAULT_MEMORY_MB
    limit_s: float = 0.0  # hard wall-clock limit of the whole cell; 0: timeout + COMPILE_ALLOWANCE_S
    applicable: bool = True  # False: the planner does not take the encoding (status n/a, never run)
    inputs: tuple[str, ...] = ()  # the instance's files, once generated
    spec: dict[str, Any] = field(default_factory=dict, compare=False)  # the planner's registry entry
    improve: float = 3.0  # anytime planners improve for this many times their first plan's time
    refusal: str = ""  # why the cell is n/a (not applicable), in one line

    def __post_init__(self) -> None:
        if self.timeout <= 0 or self.memory_mb <= 0 or self.improve < 0:
            raise UsageError(f"cell {self.key}: timeout and memory limit must be positive, improve >= 0")

    @property
    def key(self) -> str:
        return f"{self.instance.id}/{self.planner}/{self.encoding}"

    @property
    def wall_limit(self) -> float:
        return self.limit_s or self.timeout + COMPILE_ALLOWANCE_S

    def to_json(self) -> dict[str, Any]:
        doc = asdict(self)
        doc["instance"] = self.instance.to_json()
        doc["key"] = self.key
        return doc

    @classmethod
    def from_json(cls, doc: dict[str, Any]) -> Cell:
        fields = {k: v for k, v in doc.items() if k not in ("key", "instance", "inputs")}
        return cls(Instance.from_json(doc["instance"]), inputs=tuple(doc.get("inputs", ())), **fields)


def planner_entry(name: str) -> dict[str, Any]:
    """The registry entry of an engine as JSON (so a cell's child can register it too)."""
    from runtime.planners import PLANNERS, create_planner

    if name not in PLANNERS:
        known = ", ".join([*PLANNERS, *PSEUDO_PLANNERS])
        raise UsageError(f"unknown planner {name!r} (known: {known})")
    spec = asdict(create_planner(name))
    spec["encodings"] = list(spec["encodings"])
    return spec


def _check_encodings(encodings: list[str]) -> None:
    unknown = [e for e in encodings if e not in ENCODINGS]
    if unknown:
        raise UsageError(f"unknown encoding {unknown[0]!r} (known: {', '.join(ENCODINGS)})")


def place_cell(instance: Instance, planner: str, encoding: str, timeout: float, **limits: Any) -> Cell:
    """The cell of one instance with one planner on one encoding (n/a, with the reason, if it cannot run);
    a model-only pseudo-planner gets `-` whatever was asked."""
    pseudo = pseudo_planner(planner)
    if pseudo is None:
        spec = planner_entry(planner)
        refusal = "" if encoding in spec["encodings"] else not_taken(planner, encoding)
    else:
        spec, refusal = {}, pseudo.refusal(encoding)
        encoding = NO_ENCODING if pseudo.model_only else encoding
    return Cell(instance, planner, encoding, timeout, applicable=not refusal, spec=spec, refusal=refusal,
                **limits)


def _pairs(planners: list[str], encodings: list[str]) -> list[tuple[str, str]]:
    """(planner, encoding) pairs of the grid; model-only planners once, with encoding `-`."""
    _check_encodings(encodings)
    pairs = []
    for name in planners:
        pseudo = pseudo_planner(name)
        wanted = [NO_ENCODING] if pseudo is not None and pseudo.model_only else encodings
        pairs += [(name, enc) for enc in wanted]
    return pairs


def build_cells(instances: list[Instance], planners: list[str], encodings: list[str], timeout: float,
                memory_mb: int = DEFAULT_MEMORY_MB, limit_s: float = 0.0, improve: float = 3.0) -> list[Cell]:
    """Every instance x planner x encoding cell, n/a ones included, in a stable order."""
    if not instances or not planners:
        raise UsageError("bench: the matrix is empty (give instances and --planners)")
    pairs = _pairs(planners, encodings)
    return [place_cell(inst, p, e, timeout, memory_mb=memory_mb, limit_s=limit_s, improve=improve)
            for inst in instances for p, e in pairs]


def family_defaults(family: str) -> dict[str, int]:
    """A family's parameters with their default values."""
    from compiler.generate import create_family

    return dict(create_family(family).params)


def grid_instances(family: str, values: dict[str, list[int]], seeds: list[int]) -> list[Instance]:
    """Every combination of the given parameter values (others at their defaults) and seeds."""
    defaults = family_defaults(family)
    unknown = sorted(set(values) - set(defaults))
    if unknown:
        raise UsageError(f"family {family} has no parameter {unknown[0]!r} "
                         f"(parameters: {', '.join(defaults) or 'none'})")
    names = list(defaults)
    axes = [values.get(n) or [defaults[n]] for n in names]
    return [Instance(family, tuple(zip(names, combo, strict=True)), seed)
            for combo in itertools.product(*axes) for seed in seeds]


def materialise(instance: Instance, root: Path) -> tuple[str, ...]:
    """Generate an instance into root/instances/<id>/ once; its input paths (absolute)."""
    from compiler.generate import create_family

    folder = root / "instances" / instance.id
    manifest = folder / "instance.json"
    if manifest.exists():
        return tuple(json.loads(manifest.read_text(encoding="utf-8"))["inputs"])
    paths = create_family(instance.family).write(folder, seed=instance.seed, **dict(instance.params))
    inputs = tuple(str(Path(p).resolve()) for p in paths)
    manifest.write_text(json.dumps({**instance.to_json(), "inputs": list(inputs)}, indent=2) + "\n",
                        encoding="utf-8")
    log.info("generated %s", folder)
    return inputs


def with_inputs(cells: list[Cell], root: Path) -> list[Cell]:
    """The cells with their instance files generated under root (each instance once)."""
    made: dict[Instance, tuple[str, ...]] = {}
    for cell in cells:
        if cell.instance not in made:
            made[cell.instance] = materialise(cell.instance, root)
    return [replace(c, inputs=made[c.instance]) for c in cells]
