"""Default makespan next to aries-opt's proven optimum, side by side (issue 3's 10 % target).

Issue 3 asks for the default makespan "within 10 % of the proven optimum
where one exists". This script measures that in one run on one machine: for
every domain of domains/catalogue/* (model + world + expected.json) and for
small generated parties (ROBOTSxGUESTS, seed 1, as bench/plan.py's `party`
instances) it runs two bench cells (batch.matrix, each in a contained
process of its own, batch.cell): aries-opt on the htn encoding under
--opt-timeout, and `auto`/htn, the default pipeline of `owlsplan plan`
(runtime.planning.plan_compiled, planner "auto", under --timeout, default 60
s as in `plan`). A row per problem shows aries-opt's proven optimum and how
long the proof took, the default's makespan and planning time, the lower
bound (runtime.bounds) and the ratio default / optimum - 1. Where aries-opt
proves nothing (a timeout, a crash), a proof by the default itself counts
and says so: an engine inside it proved its plan optimal (`auto`), or its
makespan meets the lower bound (`bound`); these give a ratio of 0 by
construction, so the summing-up line counts them apart. A catalogue row
also shows expected.json's makespan (the optimum where it is marked
`optimal_only`, the makespan of every plan otherwise). The "no plan"
catalogue cases (C1.2, C2.2, D1.3) run too: their row says what each cell
found. The last line sums up: how many problems have a proven optimum, how
many of those the default is within 10 % of, and the worst ratio.
Which parties aries-opt proves (seed 1, measured Dec 2026 on a 2-core
machine shared with other jobs, load 6-12): none. Within 60 s it proved no
party of 1x1, 1x2, 2x1, 2x2, 2x3, 3x1, 3x2 or 3x3, and 2x1 (one guest,
bound 54.2 s) not even within 480 s; so bench/plan.py's default --sizes gain
no provable size, and the 10 % target is measured on the catalogue, where
aries-opt proves each solvable case in well under a second but the loops
A1.7, A1.8 and E2 (Repeat-While/Until: it times out; E1's loop it proves);
on A1.6.2 and B3 its server (up-aries 0.5.0) panics now and then ("inactive
constraint" in its STN, the call ends "Socket closed"): a `crash` row, rerun
it with a fresh --out. The default --sizes
here keep four small parties anyway: their rows show the gap to the bound
(issue 3's 25 % target), and a faster prover or a longer --opt-timeout fills
their ratio.
Progress: one line per finished cell on stderr. --json prints one
`owlsplan-bench-optimum/1` document (docs/formats.md) on stdout instead of
the table. --out DIR keeps the cells' results (DIR/results.jsonl, as
`owlsplan bench`); a rerun with the same DIR runs only the cells without a
result.
Usage: python bench/optimum.py [--domains all|A1.1,C3,...|none] [--sizes 2x1,2x2,2x3,3x2|none]
       [--timeout 60] [--opt-timeout 60] [--seed 1] [--memory-mb 8192] [--out DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from batch.matrix import Cell, Instance, grid_instances, place_cell  # noqa: E402
from batch.pseudo import AUTO  # noqa: E402
from batch.results import SOLVED  # noqa: E402
from batch.script import failure, parse_sizes, run_cells, run_in  # noqa: E402
from compiler.errors import UsageError  # noqa: E402
from runtime.planning import BOUND_PROOF  # noqa: E402

FORMAT = "owlsplan-bench-optimum/1"
CATALOGUE = ROOT / "domains" / "catalogue"
OPTIMUM, DEFAULT = ("aries-opt", "htn"), (AUTO, "htn")  # (planner, encoding) of the two cells per problem
TARGET = 0.10  # issue 3: the default within 10 % of the proven optimum
DEFAULT_SIZES = "2x1,2x2,2x3,3x2"
NONE = "none"  # --domains / --sizes: no problems of that kind
HEADER = (f"{'problem':<10} {'optimum':>8} {'opt s':>7} {'default':>8} {'plan s':>7} {'bound':>7} "
          f"{'gap':>6} {'to opt':>7} {'expected':>8}  verdict")


@dataclass(frozen=True)
class Problem:
    """One problem of the table: a catalogue folder or a generated party, as a bench instance."""

    name: str  # the catalogue folder's name, or `party RxG`
    instance: Instance
    folder: Path | None = None  # a catalogue domain's folder (its input); None: generated
    expected: dict[str, Any] = field(default_factory=dict, compare=False)  # expected.json, catalogue only

    @property
    def expected_s(self) -> float | None:
        """expected.json's makespan (s), where it gives one."""
        return self.expected.get("makespan_s")


def catalogue_problems(text: str) -> list[Problem]:
    """The catalogue domains named in `text` (comma list; `all`: every folder; `none`), in name order."""
    folders = sorted(p for p in CATALOGUE.iterdir() if (p / "expected.json").exists())
    by_name = {p.name: p for p in folders}
    if text.strip() == "all":
        names = list(by_name)
    else:
        names = [n for n in (part.strip() for part in text.split(",")) if n and n != NONE]
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise UsageError(f"--domains {unknown[0]!r}: not a folder of {CATALOGUE} (e.g. A1.1, C3, all)")
    return [Problem(n, Instance(f"catalogue-{n}", ()), by_name[n],
                    json.loads((by_name[n] / "expected.json").read_text(encoding="utf-8"))) for n in names]


def party_problems(text: str, seed: int) -> list[Problem]:
    """The generated parties of `text` (ROBOTSxGUESTS comma list, or `none`), bench/plan.py's instances."""
    problems = []
    for robots, guests in parse_sizes(text) if text.strip() != NONE else ():
        (party,) = grid_instances("party", {"robots": [robots], "guests": [guests]}, [seed])
        problems.append(Problem(f"party {robots}x{guests}", party))
    return problems


def problem_cells(problems: list[Problem], timeout: float, opt_timeout: float, memory_mb: int) -> list[Cell]:
    """Two cells per problem, in table order: aries-opt under its own timeout, then the default."""
    if not problems:
        raise UsageError("bench/optimum.py: nothing to run (give --domains or --sizes)")
    return [place_cell(p.instance, planner, encoding, limit, memory_mb=memory_mb)
            for p in problems
            for (planner, encoding), limit in ((OPTIMUM, opt_timeout), (DEFAULT, timeout))]


def place_catalogue(problems: list[Problem], out: Path) -> None:
    """Give each catalogue problem its folder as the instance's input.

    batch.matrix.materialise generates an instance into out/instances/<id>/
    once and reads that folder's manifest afterwards; a catalogue domain is
    not generated, so its manifest is written here, naming the folder.
    """
    for problem in problems:
        if problem.folder is None:
            continue
        manifest = out / "instances" / problem.instance.id / "instance.json"
        manifest.parent.mkdir(parents=True, exist_ok=True)
        doc = {**problem.instance.to_json(), "inputs": [str(problem.folder.resolve())]}
        manifest.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")


def _ratio(span: float | None, optimum: float | None) -> float | None:
    return round(span / optimum - 1, 4) if span is not None and optimum else None


def _by_prover(opt: dict[str, Any], dflt: dict[str, Any], span: float | None) -> float | None:
    """aries-opt's makespan where it proved it optimal."""
    return opt.get("makespan_s") if opt.get("status") == "optimal" else None


def _by_pipeline(opt: dict[str, Any], dflt: dict[str, Any], span: float | None) -> float | None:
    """The default's makespan where an engine inside it (aries) proved it optimal."""
    return span if dflt.get("status") == "optimal" and dflt.get("optimal_by") != BOUND_PROOF else None


def _by_bound(opt: dict[str, Any], dflt: dict[str, Any], span: float | None) -> float | None:
    """The default's makespan where it meets the lower bound: no plan can be shorter."""
    bound = dflt.get("bound_s")
    return span if span is not None and bound is not None and abs(span - bound) < 1e-6 else None


# who proves a problem's optimum, first come first served: aries-opt's proof is the measurement asked
# for; where it has none (a timeout on a loop, a crash), a proof inside the default pipeline or a
# plan at the lower bound is a proof too, though one that gives the default a ratio of 0 by construction
PROOFS = (("aries-opt", _by_prover), ("auto", _by_pipeline), ("bound", _by_bound))


def proven_optimum(opt: dict[str, Any], dflt: dict[str, Any], span: float | None) -> tuple[float | None,
                                                                                            str | None]:
    """The problem's proven optimal makespan (s) and which entry of PROOFS proved it; (None, None)."""
    for name, proof in PROOFS:
        optimum = proof(opt, dflt, span)
        if optimum is not None:
            return optimum, name
    return None, None


def problem_row(problem: Problem, opt: dict[str, Any] | None, dflt: dict[str, Any] | None) -> dict[str, Any]:
    """One problem's row from its two results lines (None: the backend could not run that cell)."""
    opt_line, dflt_line = opt or {}, dflt or {}
    span = dflt_line.get("makespan_s") if dflt_line.get("status") in SOLVED else None
    optimum, proved_by = proven_optimum(opt_line, dflt_line, span)
    ratio = _ratio(span, optimum)
    return {"problem": problem.name, "kind": "party" if problem.folder is None else "catalogue",
            "instance": problem.instance.id, "expected_s": problem.expected_s,
            "solvable": problem.expected.get("solvable"),
            "optimum_status": opt_line.get("status", "not-run"), "optimum_s": optimum,
            "optimum_by": proved_by,
            "optimum_plan_s": opt_line.get("plan_s"), "optimum_message": opt_line.get("message") or "",
            "default_status": dflt_line.get("status", "not-run"), "makespan_s": span,
            "plan_s": dflt_line.get("plan_s"), "first_plan_s": dflt_line.get("first_plan_s"),
            "found_by": dflt_line.get("found_by"), "default_message": dflt_line.get("message") or "",
            "bound_s": opt_line.get("bound_s", dflt_line.get("bound_s")),
            "gap": dflt_line.get("gap") if span is not None else None,
            "to_optimum": ratio, "within": None if ratio is None else ratio <= TARGET,
            "shown": _verdict(problem, opt, dflt, ratio, proved_by)}


def _verdict(problem: Problem, opt: dict[str, Any] | None, dflt: dict[str, Any] | None,
             ratio: float | None, proved_by: str | None) -> str:
    """The row's last column: within or over the target, or why there is no ratio."""
    if ratio is not None:
        judged = f"within {TARGET:.0%}" if ratio <= TARGET else f"OVER {TARGET:.0%}"
        return judged if proved_by == OPTIMUM[0] else f"{judged} (optimum by {proved_by}; aries-opt " \
                                                      f"{failure(opt, 40)})"
    both = [line.get("status") if line else None for line in (opt, dflt)]
    if both == ["no-plan", "no-plan"]:
        said = "as expected" if problem.expected.get("solvable") is False else "expected a plan"
        why = str((dflt or {}).get("message", "")).removeprefix("no plan: ")
        return f"no plan ({said}): {why[:70]}"
    if both[0] != "optimal":
        return f"no proven optimum: aries-opt {failure(opt, 70)}"
    return f"no default plan: auto {failure(dflt, 70)}"


def table_rows(problems: list[Problem], cells: list[Cell], lines: dict[str, dict[str, Any]]) -> list[dict]:
    """One row per problem, in problem order, from its two cells' lines."""
    pairs = [cells[i:i + 2] for i in range(0, len(cells), 2)]
    return [problem_row(p, lines.get(o.key), lines.get(d.key)) for p, (o, d) in zip(problems, pairs,
                                                                                      strict=True)]


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The run in figures: problems, proven optima, how many defaults are within the target, the worst."""
    proven = [r for r in rows if r["to_optimum"] is not None]
    worst = max(proven, key=lambda r: r["to_optimum"], default=None)
    return {"problems": len(rows), "proven": len(proven),
            "proven_by": {name: sum(r["optimum_by"] == name for r in proven) for name, _ in PROOFS},
            "within": sum(r["within"] for r in proven),
            "target": TARGET, "worst_problem": worst["problem"] if worst else None,
            "worst_to_optimum": worst["to_optimum"] if worst else None,
            "no_plan": sum(r["optimum_status"] == "no-plan" and r["default_status"] == "no-plan"
                           for r in rows),
            "optimum_mismatches": [r["problem"] for r in rows if _mismatch(r)]}


def _mismatch(row: dict[str, Any]) -> bool:
    """Whether the proven optimum differs from expected.json's makespan (both known)."""
    return row["optimum_s"] is not None and row["expected_s"] is not None and \
        abs(row["optimum_s"] - row["expected_s"]) > 1e-6


def summary_line(total: dict[str, Any]) -> str:
    """The table's last line."""
    worst = "" if total["worst_problem"] is None else \
        f", worst {total['worst_to_optimum']:+.1%} ({total['worst_problem']})"
    mismatch = "" if not total["optimum_mismatches"] else \
        f"; optimum differs from expected.json on {', '.join(total['optimum_mismatches'])}"
    by = ", ".join(f"{n} by {name}" for name, n in total["proven_by"].items() if n)
    return (f"{total['problems']} problems, {total['proven']} with a proven optimum ({by or 'none'}): "
            f"the default within "
            f"{total['target']:.0%} of it on {total['within']}{worst}; {total['no_plan']} without a plan"
            f"{mismatch}\n")


def _num(value: float | None, width: int, digits: int = 1) -> str:
    return f"{'-':>{width}}" if value is None else f"{value:{width}.{digits}f}"


def _pct(value: float | None, width: int) -> str:
    return f"{'-':>{width}}" if value is None else f"{value * 100:+{width - 1}.1f}%"


def format_row(row: dict[str, Any]) -> str:
    """One table line."""
    return (f"{row['problem']:<10} {_num(row['optimum_s'], 8)} {_num(row['optimum_plan_s'], 7, 2)} "
            f"{_num(row['makespan_s'], 8)} {_num(row['plan_s'], 7, 2)} {_num(row['bound_s'], 7)} "
            f"{_pct(row['gap'], 6)} {_pct(row['to_optimum'], 7)} {_num(row['expected_s'], 8)}  "
            f"{row['shown']}")


def table(rows: list[dict[str, Any]]) -> str:
    """The whole table and the summing-up line."""
    return "\n".join([HEADER, *map(format_row, rows)]) + "\n" + summary_line(summary(rows))


def _arguments(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domains", default="all", help="catalogue folders: all, A1.1,C3,..., or none")
    parser.add_argument("--sizes", default=DEFAULT_SIZES, help="parties ROBOTSxGUESTS,... or none")
    parser.add_argument("--timeout", type=float, default=60.0, help="the default pipeline's timeout (s)")
    parser.add_argument("--opt-timeout", type=float, default=60.0, help="aries-opt's timeout (s)")
    parser.add_argument("--seed", type=int, default=1, help="the parties' seed")
    parser.add_argument("--memory-mb", type=int, default=8192, help="address-space limit per cell")
    parser.add_argument("--out", type=Path, help="keep the results here (a rerun resumes)")
    parser.add_argument("--json", action="store_true", help=f"print one {FORMAT} document instead")
    return parser.parse_args(argv)


def _document(args: argparse.Namespace, out: Path, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The --json document: the run's settings, the rows (without the table's `shown` text), the summary."""
    return {"format": FORMAT, "seed": args.seed, "timeout": args.timeout, "opt_timeout": args.opt_timeout,
            "memory_mb": args.memory_mb, "out": str(out) if args.out else None,
            "rows": [{k: v for k, v in row.items() if k != "shown"} for row in rows],
            "summary": summary(rows)}


def run(args: argparse.Namespace, out: Path) -> int:
    """Run the unfinished cells into `out`, then print the table (or the JSON document); 1 if some failed."""
    problems = catalogue_problems(args.domains) + party_problems(args.sizes, args.seed)
    cells = problem_cells(problems, args.timeout, args.opt_timeout, args.memory_mb)
    place_catalogue(problems, out)
    names = {p.instance.id: p.name for p in problems}
    complete, lines = run_cells("bench/optimum.py", cells, out, lambda cell: names[cell.instance.id])
    rows = table_rows(problems, cells, lines)
    sys.stdout.write(json.dumps(_document(args, out, rows), indent=1) + "\n" if args.json else table(rows))
    return 0 if complete else 1


def main(argv: list[str] | None = None) -> int:
    """Entry point: exit 0 with every row, 1 when the backend could not run a cell, 2 on bad usage."""
    args = _arguments(argv)
    return run_in("bench/optimum.py", args.out, lambda out: run(args, out))


if __name__ == "__main__":
    sys.exit(main())
