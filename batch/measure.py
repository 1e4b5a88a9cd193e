"""What one cell measures, inside its own process: compile, plan, validate, bound, sizes.

An engine cell compiles the cell's encoding and runs the engine
(runtime.planners.solve); a pseudo-planner cell (batch.pseudo) runs its own
search, and one that plans on the model (baseline, greedy) loads the model and
the goal only: no encoding is compiled, so the cell has no `size`.

`measure(cell)` never raises for a planner's misbehaviour: every outcome
becomes a status (solved / optimal / no-plan / timeout / crash / invalid /
memout). Only the containment around it (batch.cell) handles a process that
dies or hangs.
"""

from __future__ import annotations

import logging
import platform
import resource
import time
from typing import Any

from batch.matrix import Cell
from batch.pseudo import pseudo_planner

log = logging.getLogger(__name__)

# what an allocation failure looks like in Python, Rust (aries), C++ (fast-downward) and the dynamic loader
MEMORY_WORDS = ("memoryerror", "memory allocation", "out of memory", "cannot allocate memory", "bad_alloc",
                "failed to map segment")

_PLANNER_STATUS = {
    "solved-optimally": "solved", "solved": "solved", "unsolvable": "no-plan",
    "timeout": "timeout", "error": "crash",
}


def is_memout(text: str) -> bool:
    """Whether a message or log tail says the process ran out of memory."""
    low = text.lower()
    return any(word in low for word in MEMORY_WORDS)


def peak_mb(cell: Cell) -> float:
    """Peak resident memory (MB) of the search: the largest finished child (an engine's solve
    process), this process for a pseudo-planner that searches here, the larger for one that forks."""
    pseudo = pseudo_planner(cell.planner)
    who = [resource.RUSAGE_CHILDREN] if pseudo is None else \
        [resource.RUSAGE_SELF, *([resource.RUSAGE_CHILDREN] if pseudo.forks else [])]
    return round(max(resource.getrusage(w).ru_maxrss for w in who) / 1024, 1)


def _register(cell: Cell) -> None:
    """Make the cell's planner known here, as it was where the matrix was built."""
    from runtime import planners

    if cell.spec and cell.planner not in planners.PLANNERS:
        spec = {**cell.spec, "encodings": tuple(cell.spec["encodings"])}
        planners.PLANNERS[cell.planner] = planners.PlannerSpec(**spec)


def planner_version(cell: Cell) -> str:
    """The version of the Python distribution that provides the cell's planner engine."""
    from importlib.metadata import PackageNotFoundError, version

    from compiler import __version__
    from runtime.planners import create_planner, up_environment

    if pseudo_planner(cell.planner) is not None:
        return f"owlsplan {__version__}"
    engine = up_environment().factory.engine(create_planner(cell.planner).engine)
    top = engine.__module__.split(".")[0]
    try:  # engines ship as distributions named like their top-level package (up_aries -> up-aries)
        return f"{top} {version(top)}"
    except PackageNotFoundError:
        return f"{top} (version unknown)"


NOT_COMPILED = None  # the compiled problem of a model-only Compilation: runtime.planning plans on the model


def load_model(inputs: list[str]):
    """The model and default goal of the inputs, as a Compilation without an encoding."""
    from compiler.load import load
    from compiler.pipeline import Compilation, resolve_goal

    model = load(inputs)
    return Compilation(model, resolve_goal(model, None), NOT_COMPILED)


def _compile(cell: Cell, record: dict[str, Any]):
    """Compile the instance for the cell's encoding (or load only its model); fill time and sizes."""
    from compiler.pipeline import compile_files

    pseudo = pseudo_planner(cell.planner)
    model_only = pseudo is not None and pseudo.model_only
    if not model_only:  # import unified-planning first (seconds when loaded): compile_s is the compile
        from runtime.planners import up_environment

        up_environment()
    t0 = time.perf_counter()
    if model_only:
        comp = load_model(list(cell.inputs))
    else:
        comp = compile_files(list(cell.inputs), encoding=cell.encoding)
    record["compile_s"] = round(time.perf_counter() - t0, 3)
    record["size"] = None if model_only else \
        {k: comp.compiled.stats.get(k, 0) for k in ("actions", "tasks", "methods")}
    world = comp.model.world
    record["instance_size"] = len(world.robots) + len(world.locations) + len(world.things)
    return comp


def _planner(cell: Cell, comp, record: dict[str, Any]):
    """Run the cell's planner; its plan (or None) with status and time recorded."""
    from runtime.planners import PlanStatus, create_planner, solve

    outcome = solve(comp.compiled, cell.planner, cell.timeout, cell.improve)
    record["plan_s"] = round(outcome.seconds, 3)
    record["message"] = outcome.message
    if outcome.status.solved:  # one-shot engines: the first plan is the plan
        record["first_plan_s"] = round(outcome.extra.get("first_plan_seconds", outcome.seconds), 3)
    proves = create_planner(cell.planner).proves == "makespan"
    status = _PLANNER_STATUS[outcome.status.value]
    if outcome.status is PlanStatus.SOLVED_OPTIMALLY and proves:
        status = "optimal"
    if status == "crash" and is_memout(outcome.message + outcome.log_tail):
        status = "memout"
    record["status"] = status
    return outcome.plan


def _judge(plan, comp, bound, record: dict[str, Any]) -> None:
    """Validate a plan with our interpreter and compare its makespan with the lower bound."""
    from runtime.validate import validate

    verdict = validate(plan, comp.model, comp.goal)
    record.update(valid=verdict.ok, makespan=plan.makespan, makespan_s=round(plan.makespan * plan.tick, 3),
                  gap=round(bound.gap(plan.makespan), 4) if bound.ticks else None,
                  found_by=plan.planner or None)
    if record.get("polished_from") is not None:
        record["polished_from_s"] = round(record["polished_from"] * plan.tick, 3)
    if not verdict.ok:
        record["status"], record["message"] = "invalid", f"invalid plan: {verdict.reason}"


def _search(cell: Cell, comp, record: dict[str, Any]) -> None:
    """The cheap no-plan check, then the engine or pseudo-planner; judge any plan found."""
    from runtime.feasibility import no_plan_reason

    reason = no_plan_reason(comp.model, comp.goal)
    if reason:
        record.update(status="no-plan", message=f"no plan: {reason}", plan_s=0.0)
        return
    from runtime.bounds import lower_bound

    pseudo = pseudo_planner(cell.planner)
    plan = (_planner if pseudo is None else pseudo.run)(cell, comp, record)
    bound = lower_bound(comp.model, comp.goal)  # with or without a plan: the table shows it per instance
    record.update(bound=bound.ticks, bound_s=round(bound.ticks * comp.model.world.tick, 3))
    if plan is not None and record["status"] in ("solved", "optimal"):
        _judge(plan, comp, bound, record)


def failure(err: Exception) -> dict[str, str]:
    """The status and message of a cell whose search raised: a memout or a crash, said in one line."""
    from compiler.errors import OwlsError

    if isinstance(err, OwlsError):
        return {"status": "crash", "message": str(err)}
    # judged whole, kept short: numpy's import advice puts the real cause past 500 characters
    message = f"{type(err).__name__}: {err}"
    return {"status": "memout" if is_memout(message) else "crash", "message": message[:500]}


def measure(cell: Cell) -> dict[str, Any]:
    """Run one applicable cell here and return its figures (those known when it failed, if it did)."""
    record: dict[str, Any] = {"status": "crash", "message": "", "host": platform.node()}
    try:
        _register(cell)
        record["planner_version"] = planner_version(cell)
        comp = _compile(cell, record)
        _search(cell, comp, record)
    except MemoryError:
        record.update(status="memout", message=f"out of memory (limit {cell.memory_mb} MB)")
    except Exception as err:  # noqa: BLE001 - a cell reports, the batch goes on
        record.update(failure(err))
    record["peak_mb"] = peak_mb(cell)
    return record
