"""bench/optimum.py: the default pipeline's makespan next to aries-opt's proven optimum."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from bench_scripts import load_bench

from batch.results import read_results
from batch.suites import create_suite
from compiler.errors import UsageError

ROOT = Path(__file__).resolve().parent.parent


bench_optimum = load_bench("optimum")


def test_a_small_run_puts_the_proven_optimum_next_to_the_default_and_resumes(tmp_path, capsys) -> None:
    argv = ["--domains", "A1.4,C3", "--sizes", "2x1", "--timeout", "3", "--opt-timeout", "2",
            "--out", str(tmp_path), "--json"]
    assert bench_optimum.main(argv) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    assert doc["format"] == "owlsplan-bench-optimum/1" and doc["opt_timeout"] == 2.0
    rows = {row["problem"]: row for row in doc["rows"]}
    assert list(rows) == ["A1.4", "C3", "party 2x1"]
    for name, optimum in (("A1.4", 10.0), ("C3", 14.0)):  # expected.json's optimal makespans
        row = rows[name]
        assert row["optimum_status"] == "optimal" and row["optimum_s"] == row["expected_s"] == optimum, row
        assert row["optimum_by"] == "aries-opt"
        assert row["to_optimum"] == pytest.approx(row["makespan_s"] / optimum - 1, abs=1e-4)
        assert row["within"] == (row["to_optimum"] <= 0.10) and row["bound_s"] <= optimum
    party = rows["party 2x1"]  # aries-opt proves no party in 2 s; the default still plans it
    assert party["optimum_s"] is None and party["to_optimum"] is None and party["within"] is None
    assert party["optimum_by"] is None and party["gap"] > 0  # above its bound: no proof by the bound
    assert party["default_status"] == "solved" and party["makespan_s"] >= party["bound_s"] > 0
    total = doc["summary"]
    assert (total["problems"], total["proven"], total["optimum_mismatches"]) == (3, 2, [])
    assert total["within"] == sum(rows[n]["within"] for n in ("A1.4", "C3"))
    assert total["worst_to_optimum"] == max(rows[n]["to_optimum"] for n in ("A1.4", "C3"))
    assert "[6/6" in captured.err and "C3 aries-opt/htn: optimal, makespan 14.0 s" in captured.err
    assert bench_optimum.main(argv[:-1]) == 0  # the table, from the finished cells
    again = capsys.readouterr()
    assert "0 cells to run" in again.err and len(read_results(tmp_path)) == 6
    lines = again.out.splitlines()
    assert lines[2].split()[:2] == ["C3", "14.0"] and "no proven optimum: aries-opt timeout" in lines[3]
    assert lines[-1].startswith("3 problems, 2 with a proven optimum (2 by aries-opt)")


def _line(status: str, makespan_s: float | None = None, message: str = "") -> dict:
    return {"status": status, "makespan_s": makespan_s, "plan_s": 1.0, "bound_s": 9.0, "message": message}


def test_rows_judge_the_ratio_against_ten_percent_and_flag_an_optimum_off_expected_json() -> None:
    a14, c12 = bench_optimum.catalogue_problems("A1.4, C1.2")
    over = bench_optimum.problem_row(a14, _line("optimal", 10.0), _line("solved", 11.5))
    assert (over["to_optimum"], over["within"], over["shown"]) == (0.15, False, "OVER 10%")
    edge = bench_optimum.problem_row(a14, _line("optimal", 12.0), _line("solved", 13.2))
    assert edge["within"] and edge["shown"] == "within 10%"
    none = bench_optimum.problem_row(c12, _line("no-plan", message="no plan: no object of class X"),
                                     _line("no-plan", message="no plan: no object of class X"))
    assert none["shown"] == "no plan (as expected): no object of class X" and none["to_optimum"] is None
    unrun = bench_optimum.problem_row(a14, None, _line("solved", 10.0))  # above the bound: no proof
    assert unrun["optimum_status"] == "not-run" and "could not run" in unrun["shown"]
    assert unrun["optimum_s"] is None and unrun["optimum_by"] is None
    tight = bench_optimum.problem_row(a14, _line("timeout"), _line("solved", 9.0))  # at the bound 9.0
    assert (tight["optimum_s"], tight["optimum_by"], tight["to_optimum"]) == (9.0, "bound", 0.0)
    assert tight["shown"] == "within 10% (optimum by bound; aries-opt timeout)"
    inside = bench_optimum.problem_row(a14, _line("crash", message="boom"), _line("optimal", 10.0))
    assert (inside["optimum_s"], inside["optimum_by"]) == (10.0, "auto")
    total = bench_optimum.summary([over, edge, none, unrun, tight, inside])
    assert (total["proven"], total["within"], total["no_plan"]) == (4, 3, 1)
    assert total["proven_by"] == {"aries-opt": 2, "auto": 1, "bound": 1}
    assert (total["worst_problem"], total["worst_to_optimum"]) == ("A1.4", 0.15)
    assert total["optimum_mismatches"] == ["A1.4", "A1.4"]  # edge's 12.0 and tight's 9.0, expected 10.0
    assert bench_optimum.summary_line(total).startswith(
        "6 problems, 4 with a proven optimum (2 by aries-opt, 1 by auto, 1 by bound): the default within "
        "10% of it on 3, worst +15.0% (A1.4); 1 without a plan; optimum differs")


def test_problems_are_the_catalogue_folders_and_bench_plans_parties() -> None:
    everything = bench_optimum.catalogue_problems("all")
    assert len(everything) == len(list((ROOT / "domains" / "catalogue").glob("*/expected.json")))
    assert {p.instance.id for p in everything} >= {"catalogue-A1.1-s0", "catalogue-E2-s0"}
    (party,) = bench_optimum.party_problems("2x4", 1)
    assert party.instance in {c.instance for c in create_suite("party-scale").cells()}
    cells = bench_optimum.problem_cells([party], 60.0, 30.0, 512)
    assert [(c.planner, c.encoding, c.timeout) for c in cells] == [("aries-opt", "htn", 30.0),
                                                                   ("auto", "htn", 60.0)]
    assert bench_optimum.catalogue_problems("none") == [] == bench_optimum.party_problems("none", 1)


@pytest.mark.parametrize("call, message", [
    (lambda: bench_optimum.catalogue_problems("A1.1,Z9"), "--domains 'Z9': not a folder"),
    (lambda: bench_optimum.party_problems("2by2", 1), "--sizes '2by2': expected ROBOTSxGUESTS"),
    (lambda: bench_optimum.problem_cells([], 5.0, 5.0, 512), "nothing to run"),
])
def test_bad_arguments_are_usage_errors(call, message: str) -> None:
    with pytest.raises(UsageError, match=message):
        call()
