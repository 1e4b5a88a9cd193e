"""Write a compiled problem as PDDL/HDDL with unified-planning's writer, plus names.json."""

from __future__ import annotations

import json
import logging
from pathlib import Path

from unified_planning.io import PDDLWriter

from compiler.encodings import ENCODINGS, CompiledProblem
from compiler.errors import InputError

log = logging.getLogger(__name__)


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
    writer = PDDLWriter(compiled.problem)
    writer.write_domain(str(domain))
    writer.write_problem(str(problem))
    table = {"encoding": compiled.encoding, "tick_seconds": compiled.tick,
             "objective": compiled.objective, "stats": compiled.stats,
             "names": compiled.names.to_json(writer)}
    names.write_text(json.dumps(table, indent=2, sort_keys=True) + "\n")
    log.info("%s: wrote %s, %s, %s", compiled.encoding, domain, problem, names)
    return [domain, problem, names]
