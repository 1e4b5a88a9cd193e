"""The compile pipeline: load -> resolve goal -> build problem -> write.

Each stage takes the previous stage's output and logs one line with counts.
The CLI, the planner layer and the runtime all enter through `compile_files`.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from compiler import model as m
from compiler.errors import ModelError, UsageError

log = logging.getLogger(__name__)


@dataclass
class Compilation:
    """What one run of the pipeline produced, with per-stage timings in seconds."""

    model: m.ProcessModel
    goal: m.Goal
    compiled: object  # compiler.encodings.CompiledProblem; None when only the model was loaded
    timings: dict[str, float] = field(default_factory=dict)
    written: list[Path] = field(default_factory=list)


def local_name(uri: str) -> str:
    """The part of a URI after '#' or the last '/'."""
    return uri.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def find_process(model: m.ProcessModel, name: str) -> m.AtomicProcess | m.CompositeProcess:
    """Look a process up by URI or by an unambiguous local name."""
    if name in model.processes:
        return model.processes[name]
    hits = [p for p in model.processes.values() if name in (local_name(p.uri), p.name)]
    if len(hits) == 1:
        return hits[0]
    if not hits:
        known = ", ".join(sorted(p.name for p in model.composite)) or "none"
        raise UsageError(f"goal {name!r}: no such process (composite processes: {known})")
    uris = ", ".join(sorted(p.uri for p in hits))
    raise UsageError(f"goal {name!r} is ambiguous: {uris} (give the full URI)")


def default_goal(model: m.ProcessModel) -> m.CompositeProcess:
    """The single top-level composite, i.e. the one performed by no other."""
    tops = model.top_level()
    if len(tops) == 1:
        return tops[0]
    if not model.processes:
        raise ModelError(", ".join(model.sources) or "input", "no OWL-S processes found",
                         "give the OWL-S process files too, not only a world ontology")
    if not tops:
        raise ModelError(
            ", ".join(model.sources) or "input", "no composite process found to plan for",
            "add a CompositeProcess or pass --goal with an atomic process",
        )
    names = ", ".join(sorted(p.name for p in tops))
    raise UsageError(f"several top-level composite processes: {names} (choose one with --goal)")


def parse_input(process: m.Process, model: m.ProcessModel, text: str) -> tuple[str, m.Term]:
    """Turn `NAME=VALUE` into (input URI, term); VALUE is an individual or a literal."""
    if "=" not in text:
        raise UsageError(f"--input {text!r}: expected NAME=VALUE")
    key, value = (s.strip() for s in text.split("=", 1))
    params = [p for p in process.inputs if key in (p.name, local_name(p.uri), p.uri)]
    if not params:  # `guest` for `TakeOrder_guest`: domains often prefix parameters
        params = [p for p in process.inputs if p.name.lower().endswith("_" + key.lower())]
    if len(params) != 1:
        known = ", ".join(p.name for p in process.inputs) or "none"
        raise UsageError(f"--input {key}: {process.name} has no such input (inputs: {known})")
    param = params[0]
    if param.is_data:
        return param.uri, m.Const(value, param.type)
    individuals = [i for i in model.world.individuals() if value in (i.uri, i.name, local_name(i.uri))]
    if not individuals:
        raise UsageError(f"--input {key}={value}: no individual named {value!r} in the world")
    return param.uri, m.Const(individuals[0].uri)


def resolve_goal(model: m.ProcessModel, goal: str | None, inputs: Sequence[str] = ()) -> m.Goal:
    """Pick the goal process (given or default) and bind its inputs."""
    process = find_process(model, goal) if goal else default_goal(model)
    bound = tuple(parse_input(process, model, text) for text in inputs)
    return m.Goal(process.uri, bound)


def construct_counts(model: m.ProcessModel) -> Counter[str]:
    """How many constructs of each kind the composites use."""
    counts: Counter[str] = Counter()
    for p in model.composite:
        if p.body is not None:
            counts.update(type(c).__name__ for c in m.walk(p.body))
    return counts


def compile_files(
    paths: Sequence[str | Path],
    encoding: str = "htn",
    goal: str | None = None,
    inputs: Sequence[str] = (),
    out_dir: Path | None = None,
) -> Compilation:
    """Run the whole pipeline on input files; write PDDL/HDDL when `out_dir` is given."""
    from compiler.encodings import create_encoding  # UP import costs ~1 s: only when compiling
    from compiler.limits import check_ground_size
    from compiler.load import load

    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    model = load(paths)
    timings["load"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    the_goal = resolve_goal(model, goal, inputs)
    log.info("goal: %s", the_goal.process)
    the_encoding = create_encoding(encoding)  # an unknown name is reported before estimating
    check_ground_size(model, the_goal, encoding, the_goal.process)
    compiled = the_encoding.compile(model, the_goal)
    timings["compile"] = time.perf_counter() - t0

    result = Compilation(model, the_goal, compiled, timings)
    if out_dir is not None:
        from compiler.write import write_problem

        t0 = time.perf_counter()
        result.written = write_problem(compiled, Path(out_dir))
        timings["write"] = time.perf_counter() - t0
        log.info("wrote %s", ", ".join(str(p) for p in result.written))
    return result
