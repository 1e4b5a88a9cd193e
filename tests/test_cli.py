"""The `owlsplan` command line: exit codes, one-line errors, clean --json, written files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from cli import main

ROOT = Path(__file__).resolve().parent.parent
CATALOGUE = ROOT / "domains" / "catalogue"
PARTY = ROOT / "domains" / "cocktail_party"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    """Run the CLI in-process; return (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_version(capsys) -> None:
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.startswith("owlsplan 0.")


@pytest.mark.parametrize("encoding, ext", [("htn", "hddl"), ("flat", "pddl"), ("classical", "pddl")])
def test_compile_party_json_summary(capsys, tmp_path: Path, encoding: str, ext: str) -> None:
    code, out, err = run(capsys, "compile", PARTY, "--encoding", encoding, "--out", tmp_path, "--json")
    assert code == 0, err
    summary = json.loads(out)  # nothing but the JSON document on stdout
    assert summary["goal"].endswith("#CocktailParty")
    assert summary["processes"] == {"atomic": 9, "composite": 9}
    assert summary["world"]["robots"] == ["AMIGO", "PICO"]
    assert summary["generated"]["actions"] >= 9
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == sorted([f"domain.{ext}", f"problem.{ext}", "names.json"])


@pytest.mark.parametrize("domain, encoding, ext", [
    (PARTY, "htn", "hddl"), (CATALOGUE / "B1.2.6", "flat", "pddl"), (CATALOGUE / "D1.1", "classical", "pddl"),
])
def test_compiled_files_read_back(capsys, tmp_path: Path, domain: Path, encoding: str, ext: str) -> None:
    from unified_planning.io import PDDLReader

    code, _, err = run(capsys, "compile", domain, "--encoding", encoding, "--out", tmp_path)
    assert code == 0, err
    problem = PDDLReader().parse_problem(str(tmp_path / f"domain.{ext}"), str(tmp_path / f"problem.{ext}"))
    names = json.loads((tmp_path / "names.json").read_text())["names"]
    for action in problem.actions:
        assert action.name in names, f"{action.name} missing from names.json"


def test_compile_goal_by_local_name_prints_a_summary(capsys) -> None:
    code, out, _ = run(capsys, "compile", PARTY, "--goal", "CocktailParty", "--encoding", "flat")
    assert code == 0
    assert "CocktailParty" in out and "9 atomic, 9 composite" in out


def test_several_top_level_composites_is_a_usage_error(capsys) -> None:
    both = [CATALOGUE / "A1.1" / "process.ttl", CATALOGUE / "A1.2" / "process.ttl"]
    code, out, err = run(capsys, "compile", *both)
    assert code == 2 and out == ""
    assert "several top-level composite processes: test_A1_1, test_A1_2" in err
    assert len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["compile", "domains/nowhere"], "domains/nowhere"),
        (["compile", "domains/catalogue/A1.1", "--encoding", "strips"], "unknown encoding 'strips'"),
        (["compile", "domains/catalogue/A1.1", "--goal", "Nothing"], "goal 'Nothing': no such process"),
        (["plan", "domains/catalogue/A1.1", "--planner", "magic"], "unknown planner 'magic'"),
        (["compile", "domains/catalogue/A1.1", "--input", "robot"], "expected NAME=VALUE"),
    ],
)
def test_bad_usage_is_one_line_and_exit_2(capsys, monkeypatch, argv: list[str], message: str) -> None:
    monkeypatch.chdir(ROOT)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_malformed_rdf_names_file_and_line(capsys, tmp_path: Path) -> None:
    bad = tmp_path / "broken.ttl"
    bad.write_text("@prefix : <http://x#> .\n:a :b :c .\n:d :e\n", encoding="utf-8")
    code, _, err = run(capsys, "compile", bad)
    assert code == 2 and str(bad) in err and "Traceback" not in err


def test_generate_is_reproducible(capsys, tmp_path: Path) -> None:
    for name in ("a", "b"):
        code, _, _ = run(capsys, "generate", "party", "--robots", "3", "--guests", "5", "--seed", "7",
                         "--out", tmp_path / name)
        assert code == 0
    assert (tmp_path / "a" / "world.ttl").read_bytes() == (tmp_path / "b" / "world.ttl").read_bytes()


def test_generated_world_replaces_the_default_world(capsys, tmp_path: Path) -> None:
    run(capsys, "generate", "party", "--robots", "4", "--guests", "6", "--seed", "1", "--out", tmp_path)
    code, out, err = run(capsys, "compile", tmp_path, PARTY, "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert len(summary["world"]["robots"]) == 4


def test_plan_sequence_json(capsys) -> None:
    code, out, err = run(capsys, "plan", CATALOGUE / "A1.1", "--json", "--timeout", "20")
    assert code == 0, err
    doc = json.loads(out)
    steps = doc["steps"]
    assert [s["name"] for s in steps] == ["Arbitrary_Action_1", "Arbitrary_Action_2"]
    assert steps[0]["end"] <= steps[1]["start"]
    assert doc["validated"] and doc["makespan"]["seconds"] == 20.0
    assert doc["robots_used"] in (["AMIGO"], ["PICO"])  # one robot: a second one would not shorten it
    assert 0 < doc["first_plan_seconds"] <= doc["planning_seconds"]  # aries keeps improving after it
    first, *engines = doc["attempts"]
    assert first["planner"] == "greedy" and first["first_plan_seconds"] == doc["first_plan_seconds"]
    assert [a["planner"] for a in engines] == ["aries"] and engines[0]["status"].startswith("solved")


def test_plan_without_order_location_says_why_and_exits_1(capsys) -> None:
    code, out, err = run(capsys, "plan", CATALOGUE / "C1.2")
    assert code == 1 and out == ""
    assert err.strip() == "owlsplan: no plan: no object of class OrderLocation needed by TakeOrder"


def test_plan_gantt_png(capsys, tmp_path: Path) -> None:
    png = tmp_path / "gantt.png"
    code, _, err = run(capsys, "plan", CATALOGUE / "C3", "--gantt", png, "--timeout", "20")
    assert code == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_list_planners_json(capsys) -> None:
    code, out, _ = run(capsys, "plan", "--list-planners", "--json")
    rows = {r["name"]: r for r in json.loads(out)}
    assert code == 0
    assert set(rows) == {"greedy", "aries", "aries-opt", "tamer", "fast-downward", "fast-downward-opt"}
    assert rows["greedy"]["encodings"] == ["htn", "flat", "classical"] and rows["greedy"]["proves"] == "-"
    assert rows["aries-opt"]["installed"] and rows["aries-opt"]["proves"] == "makespan"
    assert rows["tamer"]["encodings"] == ["flat"]


def test_console_script_runs_without_traceback() -> None:
    proc = subprocess.run([sys.executable, "-m", "cli", "compile", str(ROOT / "nowhere.ttl")],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and proc.stdout == ""


def test_run_builds_the_party_world_from_sizes(capsys, tmp_path: Path) -> None:
    saved = tmp_path / "world"
    code, out, err = run(capsys, "run", PARTY, "--robots", "3", "--guests", "2", "--seed", "2", "--world",
                         "memory", "--runs-dir", tmp_path / "runs", "--save-world", saved, "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["status"] == "done"
    from compiler.load import load

    model = load([saved, PARTY])
    assert len(model.world.robots) == 3


def test_run_refuses_a_problem_over_the_grounding_cap(capsys, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("OWLSPLAN_MAX_GROUND", "10")
    code, out, err = run(capsys, "run", PARTY, "--world", "memory", "--runs-dir", tmp_path / "runs")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "problem too large" in err and "OWLSPLAN_MAX_GROUND" in err
    assert not (tmp_path / "runs").exists()  # refused before a run folder was made
