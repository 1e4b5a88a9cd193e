"""owlsplan command line: parses arguments, sets up logging, maps exceptions to exit codes.

Exit codes: 0 success; 1 valid input but no plan; 2 bad input or usage.
Library code never exits; it raises `compiler.errors.OwlsError` subclasses.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path
from typing import Annotated

import typer

from compiler import __version__
from compiler.errors import OwlsError, UsageError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Compile OWL-S robot service models to PDDL/HDDL, plan, and run them on simulated robots.",
)
STATE = {"debug": False}
PIPED_WIDTH = 160  # columns for tables when stdout is a file or pipe (rich would pick 80)

Inputs = Annotated[
    list[Path], typer.Argument(help="OWL-S / world files or folders (RDF/XML, Turtle, N-Triples).")
]
GoalOpt = Annotated[str | None, typer.Option("--goal", help="Goal process: URI or unambiguous local name.")]
EncodingOpt = Annotated[str, typer.Option("--encoding", help="htn | flat | classical")]
InputOpt = Annotated[list[str] | None, typer.Option("--input", help="Bind a goal input: NAME=VALUE.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON document on stdout, nothing else.")]


def _version(value: bool) -> None:
    if value:
        typer.echo(f"owlsplan {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks and debug logs.")] = False,
    verbose: Annotated[bool, typer.Option("--verbose", "-v", help="Log each pipeline stage.")] = False,
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")
    ] = False,
) -> None:
    """Set up logging on stderr; stdout is kept for results."""
    STATE["debug"] = debug
    level = logging.DEBUG if debug else logging.INFO if verbose else logging.WARNING
    logging.basicConfig(level=level, stream=sys.stderr, format="%(levelname)s %(name)s: %(message)s")


def _console():
    """Rich console for stdout; piped output gets a wide fixed width so tables keep whole names."""
    from rich.console import Console

    return Console(highlight=False, width=None if sys.stdout.isatty() else PIPED_WIDTH)


@app.command()
def compile(
    inputs: Inputs,
    out: Annotated[Path | None, typer.Option("--out", help="Write domain, problem, names.json here.")] = None,
    goal: GoalOpt = None,
    encoding: EncodingOpt = "htn",
    input: InputOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Check that an OWL-S model compiles; export PDDL/HDDL for any planner."""
    from compiler.pipeline import compile_files
    from compiler.summary import compile_summary, render_compile_summary

    result = compile_files(inputs, encoding=encoding, goal=goal, inputs=input or (), out_dir=out)
    summary = compile_summary(result)
    if json_out:
        typer.echo(json.dumps(summary, indent=2))
    else:
        render_compile_summary(summary, _console())


@app.command()
def generate(
    family: Annotated[str, typer.Argument(help="Instance family: party, nested or fleet.")],
    out: Annotated[Path, typer.Option("--out", help="Folder for the generated ontology files (Turtle).")],
    robots: Annotated[int | None, typer.Option("--robots", help="Number of robots.")] = None,
    guests: Annotated[int | None, typer.Option("--guests", help="Number of guests (party).")] = None,
    param: Annotated[list[str] | None, typer.Option(
        "--param", help="Family parameter name=value (repeatable), e.g. depth=3.")] = None,
    seed: Annotated[int, typer.Option("--seed", help="Random seed; same seed, same files.")] = 0,
) -> None:
    """Write a reproducible instance of a benchmark family; print the paths to compile together."""
    from compiler.generate import create_family, parse_params

    params = parse_params(param or ())
    params.update({k: v for k, v in (("robots", robots), ("guests", guests)) if v is not None})
    paths = create_family(family).write(out, seed, **params)
    for path in paths:
        if path.is_relative_to(out):
            typer.echo(f"wrote {path}")
    typer.echo("inputs: " + " ".join(str(p) for p in paths))  # what to pass to compile/plan


PlannerOpt = Annotated[str, typer.Option("--planner", help="Planner name or auto (see --list-planners).")]
TimeoutOpt = Annotated[float, typer.Option("--timeout", min=0.1, help="Seconds per planner attempt.")]


def _list_planners(json_out: bool) -> None:
    """Show the planner registry: installed or not, encodings, what each proves."""
    from compiler.encodings import ENCODINGS
    from runtime.planners import PLANNERS, installed
    from runtime.planning import SEED_DESCRIPTION, SEED_PLANNER

    rows = [{"name": SEED_PLANNER, "installed": True, "encodings": list(ENCODINGS), "proves": "-",
             "description": SEED_DESCRIPTION}]
    rows += [{"name": s.name, "installed": installed(s), "encodings": list(s.encodings),
              "proves": s.proves or "-", "description": s.description} for s in PLANNERS.values()]
    if json_out:
        typer.echo(json.dumps(rows, indent=2))
        return
    from rich.table import Table

    table = Table("planner", "installed", "encodings", "proves optimal", "description")
    for r in rows:
        table.add_row(r["name"], "yes" if r["installed"] else "no", ", ".join(r["encodings"]),
                      r["proves"], r["description"])
    _console().print(table)


@app.command()
def plan(
    inputs: Annotated[list[Path] | None, typer.Argument(help="OWL-S / world files or folders.")] = None,
    goal: GoalOpt = None,
    encoding: EncodingOpt = "htn",
    planner: PlannerOpt = "auto",
    timeout: TimeoutOpt = 60.0,
    optimal: Annotated[bool, typer.Option("--optimal", help="Ask for a proven optimal makespan.")] = False,
    input: InputOpt = None,
    gantt: Annotated[Path | None, typer.Option("--gantt", help="Write a Gantt chart PNG here.")] = None,
    polish: Annotated[bool, typer.Option("--polish/--no-polish",
                                         help="Shorten the plan by local search after planning.")] = True,
    json_out: JsonOpt = False,
    list_planners: Annotated[bool, typer.Option("--list-planners", help="List planners and exit.")] = False,
) -> None:
    """Plan for a goal: which robot does what, when, and how long the whole job takes."""
    if list_planners:
        _list_planners(json_out)
        return
    if not inputs:
        raise UsageError("plan: give OWL-S files or folders to plan for (or --list-planners)")
    from compiler.pipeline import compile_files
    from runtime.planning import plan_compiled
    from runtime.report import plan_json, render_plan, write_gantt

    comp = compile_files(inputs, encoding=encoding, goal=goal, inputs=input or ())
    doc = plan_json(plan_compiled(comp, planner=planner, timeout=timeout, optimal=optimal, polish=polish))
    if gantt is not None:
        write_gantt(doc, gantt)
    if json_out:
        typer.echo(json.dumps(doc, indent=2))
    else:
        render_plan(doc, _console())
        if gantt is not None:
            typer.echo(f"wrote {gantt}")


@app.command()
def validate(
    inputs: Inputs,
    plan_file: Annotated[Path, typer.Option("--plan", help="Plan file (unified-planning plan formats).")],
    goal: GoalOpt = None,
    encoding: EncodingOpt = "htn",
    input: InputOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Check a plan from any planner, for our exported PDDL/HDDL, against the OWL-S program."""
    from compiler.pipeline import compile_files
    from runtime.external import read_plan_file
    from runtime.validate import validate as check

    comp = compile_files(inputs, encoding=encoding, goal=goal, inputs=input or ())
    the_plan = read_plan_file(plan_file, comp.compiled)
    verdict = check(the_plan, comp.model, comp.goal)
    doc = {"plan": str(plan_file), "valid": verdict.ok, "reason": verdict.reason,
           "steps": len(the_plan.steps), "makespan_ticks": the_plan.makespan}
    if json_out:
        typer.echo(json.dumps(doc, indent=2))
    elif verdict.ok:
        typer.echo(f"valid: {len(the_plan.steps)} steps, makespan {the_plan.makespan * the_plan.tick:.1f} s")
    else:
        typer.echo(f"invalid: {verdict.reason}")
    if not verdict.ok:
        raise typer.Exit(1)


PlotOpt = Annotated[Path | None, typer.Option("--plot", help="Write a top-down PNG of robot trajectories.")]
RunGanttOpt = Annotated[Path | None, typer.Option("--gantt", help="Write a Gantt PNG of the executed steps.")]
FaultOpt = Annotated[list[str] | None, typer.Option("--fault", help="Inject a fault (docs/formats.md).")]


def _run_pictures(records: list[dict], plot: Path | None, gantt: Path | None, out) -> None:
    """Write the pictures asked for, from journal records."""
    from runtime.plots import executed_gantt_doc, write_trajectories
    from runtime.report import write_gantt

    if plot is not None:
        write_trajectories(records, plot)
        print(f"wrote {plot}", file=out)
    if gantt is not None:
        write_gantt(executed_gantt_doc(records), gantt)
        print(f"wrote {gantt}", file=out)


def _run_end(summary, records: list[dict], run_dir: Path, json_out: bool, out) -> None:
    """Print the summary (human lines or the one JSON document); exit 1 when the mission failed."""
    from runtime.journal import summary_lines

    if json_out:
        doc = {"format": "owlsplan-run/1", "run": str(run_dir), **summary.to_json()}
        typer.echo(json.dumps(doc, indent=2))
    else:
        for line in summary_lines(summary):
            print(line, file=out)
        print(f"journal: {run_dir}", file=out)
    if not summary.ok:
        raise typer.Exit(1)


@app.command()
def run(
    inputs: Annotated[list[Path] | None, typer.Argument(help="OWL-S / world files or folders.")] = None,
    goal: GoalOpt = None,
    input: InputOpt = None,
    encoding: EncodingOpt = "htn",
    planner: PlannerOpt = "auto",
    timeout: TimeoutOpt = 20.0,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the simulation.")] = 0,
    fault: FaultOpt = None,
    world: Annotated[str, typer.Option("--world", help="bullet | memory")] = "bullet",
    gui: Annotated[bool, typer.Option("--gui", help="Show the PyBullet window.")] = False,
    plot: PlotOpt = None,
    gantt: RunGanttOpt = None,
    runs_dir: Annotated[Path, typer.Option("--runs-dir", help="Folder for run journals.")] = Path("runs"),
    resume: Annotated[Path | None, typer.Option("--resume", help="Continue the run journaled here.")] = None,
    robots: Annotated[int | None, typer.Option("--robots", min=0, help="Party world: robots.")] = None,
    guests: Annotated[int | None, typer.Option("--guests", min=0, help="Party world: guests.")] = None,
    save_world: Annotated[Path | None, typer.Option("--save-world", help="Keep that world here.")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Execute a goal on simulated robots, replanning after every step; journal under --runs-dir."""
    from runtime.executive import new_run, resume_run
    from runtime.journal import record_line

    out = sys.stderr if json_out else sys.stdout

    def show(record: dict) -> None:
        line = record_line(record, tick)
        if line is not None:
            print(line, file=out, flush=True)

    if resume is not None:
        executive = resume_run(resume, listener=show, gui=gui)
    elif not inputs:
        raise UsageError("run: give OWL-S files or folders (or --resume runs/<id>)")
    else:
        if robots is not None or guests is not None:
            inputs = [_party_world(robots, guests, seed, save_world or runs_dir / "worlds"), *inputs]
        executive = new_run(inputs, goal, tuple(input or ()), encoding, planner, timeout, seed,
                            tuple(fault or ()), world, gui, runs_dir, tuple(sys.argv[1:]), show)
    tick = executive.model.world.tick
    try:
        summary = executive.run()
    finally:
        executive.close()
    _run_pictures(executive.records, plot, gantt, out)
    _run_end(summary, executive.records, executive.journal.folder, json_out, out)


def _party_world(robots: int | None, guests: int | None, seed: int, folder: Path) -> Path:
    """Generate a party world (defaults: 2 robots, 4 guests) as Turtle; a world input for the run."""
    from compiler.generate import generate_party, write_world

    robots, guests = (2 if robots is None else robots), (4 if guests is None else guests)
    if folder.name == "worlds":  # not chosen by the user: one folder per size and seed, kept for --resume
        folder = folder / f"party-{robots}-{guests}-s{seed}"
    return write_world(generate_party(robots, guests, seed), folder).parent


@app.command()
def replay(
    run_dir: Annotated[Path, typer.Argument(help="A run folder (runs/<id>) or its journal.jsonl.")],
    plot: PlotOpt = None,
    gantt: RunGanttOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Summary and pictures of a run from its journal only (no rerun)."""
    from runtime.journal import read_journal, record_line, summarize

    records = read_journal(run_dir)
    out = sys.stderr if json_out else sys.stdout
    tick = records[0].get("tick_seconds", 0.1)
    for record in records if not json_out else ():
        line = record_line(record, tick)
        if line is not None:
            print(line, file=out)
    _run_pictures(records, plot, gantt, out)
    _run_end(summarize(records), records, run_dir, json_out, out)


# ------------------------------------------------------------------- bench ---
bench_app = typer.Typer(
    add_completion=False, pretty_exceptions_enable=False,
    help="Run planners x encodings x scaled instances (locally or on Dask); `bench report DIR` sums up.")
app.add_typer(bench_app, name="bench")

ListOpt = Annotated[str | None, typer.Option(help="Comma list of integers, e.g. 2,4,8.")]


def _int_list(flag: str, text: str | None) -> list[int]:
    """`2,4,8` -> [2, 4, 8]; UsageError naming the flag otherwise."""
    if not text:
        return []
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise UsageError(f"{flag} {text!r}: expected a comma list of integers, e.g. 2,4,8") from None


def _grid_values(robots: str | None, guests: str | None, params: list[str]) -> dict[str, list[int]]:
    """Family parameter values from --robots, --guests and --param NAME=V1,V2."""
    values = {"robots": _int_list("--robots", robots), "guests": _int_list("--guests", guests)}
    for item in params:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--param {item!r}: expected NAME=V1,V2,...")
        values[name.strip()] = _int_list(f"--param {name.strip()}", text)
    return {k: v for k, v in values.items() if v}


def _bench_cells(family: str | None, suite: str | None, values: dict[str, list[int]], seeds: list[int],
                 planners: str, encodings: str, timeout: float | None, memory_mb: int, improve: float):
    """The matrix asked for: a named suite or the grid of one family."""
    from batch.matrix import build_cells, grid_instances
    from batch.suites import create_suite

    if (family is None) == (suite is None):
        raise UsageError("bench: give exactly one of --family, --suite or --resume DIR")
    if suite is not None:
        return create_suite(suite).cells(timeout, memory_mb, improve)
    instances = grid_instances(family, values, seeds or [0])
    names = [p for p in planners.split(",") if p]
    return build_cells(instances, names, [e for e in encodings.split(",") if e],
                       60.0 if timeout is None else timeout, memory_mb, improve=improve)


def _progress_listener(progress, task):
    """A run_bench listener that advances the progress bar and names the last cell."""
    def done(cell, line) -> None:
        status = line["status"] if line is not None else "could not run"
        progress.update(task, advance=1, description=f"{cell.key}: {status}")
    return done


def _run_batch(cells, out: Path, dask: str | None, jobs: int):
    """Run the batch's unfinished cells with a rich progress bar with ETA on stderr."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

    from batch.bench import run_bench

    options = {"backend": "dask" if dask else "local", "jobs": jobs, "address": dask or ""}
    columns = ("{task.description}", BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), "ETA",
               TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=False) as progress:
        task = progress.add_task("bench", total=None)
        options.update(listener=_progress_listener(progress, task),
                       started=lambda n: progress.update(task, total=n))
        return run_bench(cells, out, **options)


def _bench_end(summary, json_out: bool) -> None:
    """The final table (or the one JSON document); exit 1 when cells could not be run."""
    from collections import Counter

    from batch.report import TERMINAL_COLUMNS, table_cells, with_ratios
    from batch.results import read_results

    rows = with_ratios(read_results(summary.out))
    if json_out:
        doc = {"format": "owlsplan-bench-run/1", "out": str(summary.out), "cells": summary.total,
               "ran": len(summary.written), "skipped": summary.skipped,
               "statuses": dict(Counter(r["status"] for r in rows)),
               "failed": [{"key": k, "why": why} for k, why in summary.failed]}
        typer.echo(json.dumps(doc, indent=2))
    else:
        from rich.table import Table

        title = f"{summary.out} ({len(summary.written)} run now, {summary.skipped} before)"
        table = Table(*TERMINAL_COLUMNS, title=title)
        for row in rows:
            table.add_row(*table_cells(row, TERMINAL_COLUMNS))
        _console().print(table)
    for key, why in summary.failed:
        print(f"owlsplan: cell {key} could not be run: {why}", file=sys.stderr)
    if summary.failed:
        raise typer.Exit(1)


def _opt(flag: str, text: str, **extra):
    """A typer option declaration (keeps the bench signature readable)."""
    return typer.Option(flag, help=text, **extra)


Text = str | None
Folder = Path | None


@bench_app.callback(invoke_without_command=True)
def bench(
    ctx: typer.Context,
    family: Annotated[Text, _opt("--family", "Instance family (party, nested, ...).")] = None,
    robots: Annotated[Text, _opt("--robots", "Robots per instance: comma list.")] = None,
    guests: Annotated[Text, _opt("--guests", "Guests per instance (party): comma list.")] = None,
    param: Annotated[list[str] | None, _opt("--param", "Other family parameter: NAME=V1,V2.")] = None,
    seeds: Annotated[str, _opt("--seeds", "Instance seeds: comma list.")] = "0",
    planners: Annotated[str, _opt("--planners", "Comma list; also baseline, greedy, auto.")] = "aries",
    encodings: Annotated[str, _opt("--encodings", "Comma list of htn, flat, classical.")] = "htn",
    timeout: Annotated[float | None, _opt("--timeout", "Planner seconds per cell.", min=0.1)] = None,
    memory_mb: Annotated[int, _opt("--memory-mb", "Address-space limit per cell.", min=64)] = 4096,
    improve: Annotated[float, _opt("--improve", "Anytime planners: improve for this many times their "
                                   "first plan's time (0: report the first plan).", min=0.0)] = 3.0,
    out: Annotated[Folder, _opt("--out", "Results folder (resumable).")] = None,
    suite: Annotated[Text, _opt("--suite", "A built-in matrix, e.g. smoke.")] = None,
    dask: Annotated[Text, _opt("--dask", "Dask scheduler address: run the cells there.")] = None,
    resume: Annotated[Folder, _opt("--resume", "Finish the batch saved in this folder.")] = None,
    jobs: Annotated[int, _opt("--jobs", "Cells at a time (local backend).", min=1)] = 1,
    json_out: JsonOpt = False,
) -> None:
    """Run a batch: instance x planner x encoding cells, one JSON line each in --out/results.jsonl."""
    if ctx.invoked_subcommand is not None:
        return
    from batch.results import load_matrix

    if dask is not None and not dask.strip():
        raise UsageError("bench: --dask needs a scheduler address, e.g. tcp://host:8786 "
                         "(omit it to run locally)")

    if resume is not None:
        if family or suite:
            raise UsageError("bench: --resume DIR continues a saved batch; do not give --family or --suite")
        cells, out = load_matrix(resume), resume
    elif family is None and suite is None:
        raise UsageError("bench: give --family or --suite with --out DIR, or --resume DIR")
    elif out is None:
        raise UsageError("bench: give --out DIR for the results (or --resume DIR)")
    else:
        values = _grid_values(robots, guests, param or [])
        cells = _bench_cells(family, suite, values, _int_list("--seeds", seeds), planners, encodings,
                             timeout, memory_mb, improve)
    _bench_end(_run_batch(cells, out, dask, jobs), json_out)


@bench_app.command("report")
def bench_report(
    folder: Annotated[Path, typer.Argument(help="A bench --out folder.")],
    json_out: JsonOpt = False,
) -> None:
    """Write DIR/report.md (printed too) and PNG scaling plots from DIR/results.jsonl."""
    from batch.report import write_report

    report = write_report(folder)
    if json_out:
        typer.echo(json.dumps({"format": "owlsplan-bench-report/1", "rows": report.rows,
                               "files": [str(p) for p in report.files]}, indent=2))
        return
    typer.echo(report.markdown)
    for path in report.files:
        print(f"wrote {path}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `owlsplan` console script; returns the exit code."""
    try:
        app(args=argv, prog_name="owlsplan")  # standalone: usage errors exit 2 by themselves
    except SystemExit as done:
        return done.code if isinstance(done.code, int) else (0 if done.code is None else 2)
    except OwlsError as err:
        if STATE["debug"]:
            raise
        print(f"owlsplan: {err}", file=sys.stderr)
        return err.exit_code
    except Exception as err:  # noqa: BLE001 - last line of defence for users
        if STATE["debug"]:
            raise
        what = " ".join(str(err).split())  # one line, whatever the exception says
        print(f"owlsplan: internal error: {type(err).__name__}: {what} (rerun with --debug "
              "for the traceback and please report it)", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
