"""Write a compiled problem as PDDL/HDDL with unified-planning's writer, plus names.json."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from unified_planning.io import PDDLWriter

from compiler.encodings import ENCODINGS, CompiledProblem
from compiler.errors import InputError

log = logging.getLogger(__name__)


def _sparse_view(problem):
    """The same problem whose `initial_values` skips false boolean defaults.

    PDDL's closed world makes false facts implicit, but UP's writer asks for
    every grounding of every fluent (193k for the cocktail party, 16 s).
    The view shares all state with `problem`; only that property differs.
    """
    from unified_planning.model import FNode
    from unified_planning.model.fluent import get_all_fluent_exp

    class SparseInit(type(problem)):  # type: ignore[misc]
        @property
        def initial_values(self) -> dict[FNode, FNode]:
            values = dict(self.explicit_initial_values)
            for fluent, default in self.fluents_defaults.items():
                if not fluent.type.is_bool_type():  # numeric defaults must be written out
                    for exp in get_all_fluent_exp(self, fluent):
                        values.setdefault(exp, default)
            return values

    view = object.__new__(SparseInit)
    view.__dict__ = problem.__dict__
    return view


def _stable_writer(problem) -> PDDLWriter:
    """A writer whose domain constants come out sorted (UP collects them in sets)."""
    from unified_planning.io.pddl_writer import ObjectsExtractor

    writer = PDDLWriter(_sparse_view(problem))
    writer._populate_domain_objects(ObjectsExtractor())
    writer.domain_objects = {t: sorted(objs, key=lambda o: o.name)
                             for t, objs in writer.domain_objects.items()}
    return writer


def write_problem(compiled: CompiledProblem, out_dir: Path) -> list[Path]:
    """Write domain.<ext>, problem.<ext> and names.json (PDDL name <-> OWL-S URI) to `out_dir`."""
    ext = ENCODINGS[compiled.encoding].file_extension
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(str(out_dir), f"cannot create output folder: {err.strerror}",
                         hint="choose a writable --out folder") from err
    domain, problem, names = (out_dir / f"domain.{ext}", out_dir / f"problem.{ext}",
                              out_dir / "names.json")
    writer = _stable_writer(compiled.problem)
    writer.write_domain(str(domain))
    writer.write_problem(str(problem))
    table = {"encoding": compiled.encoding, "tick_seconds": compiled.tick,
             "objective": compiled.objective, "stats": compiled.stats,
             "names": compiled.names.to_json(writer)}
    names.write_text(json.dumps(table, indent=2, sort_keys=True) + "\n")
    log.info("%s: wrote %s, %s, %s", compiled.encoding, domain, problem, names)
    return [domain, problem, names]
