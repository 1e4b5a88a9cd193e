"""Known-good and known-bad plans of the catalogue, read as external plan files and validated.

Each domains/catalogue/<ID>/plans/ holds `valid-*.plan` and `invalid-*.plan`
in the time-triggered format of `owlsplan validate --plan`, with the PDDL
names of `owlsplan compile <ID> --encoding htn --out DIR`. An invalid plan
says on line 1 what is wrong (`; wrong: ...`) and on line 2 a piece of the
validator's reason (`; reason: ...`), so it must be rejected for that reason.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import pytest
from catalogue_checks import check_plan

from cli import main
from compiler.pipeline import Compilation, compile_files
from runtime.external import read_plan_file
from runtime.validate import validate

CATALOGUE = Path(__file__).resolve().parents[1] / "domains" / "catalogue"
PLAN_FILES = sorted(CATALOGUE.glob("*/plans/*.plan"))
# folders that must carry both kinds (the seed's constructs and its resource/capability tests)
REQUIRED = ("A1.1", "A1.2", "A1.3", "A1.4", "A1.5", "A1.6.1", "A1.6.2", "A1.7", "A1.8",
            "B1.2.6", "C3", "D1.1", "D2")


@functools.cache
def compiled(test_id: str) -> Compilation:
    """The folder compiled with the htn encoding, whose exported names the plan files use."""
    return compile_files([CATALOGUE / test_id], encoding="htn")


def header(path: Path) -> dict[str, str]:
    """The leading `; key: text` comment lines of a plan file."""
    found: dict[str, str] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith(";"):
            break
        key, _, text = line[1:].strip().partition(":")
        found[key] = text.strip()
    return found


def expected(test_id: str) -> dict[str, Any]:
    return json.loads((CATALOGUE / test_id / "expected.json").read_text(encoding="utf-8"))


def _id(path: Path) -> str:
    return f"{path.parents[1].name}/{path.stem}"


@pytest.mark.parametrize("test_id", REQUIRED)
def test_folder_has_good_and_bad_plans(test_id: str) -> None:
    names = [p.name for p in (CATALOGUE / test_id / "plans").glob("*.plan")]
    assert any(n.startswith("valid-") for n in names) and any(n.startswith("invalid-") for n in names)


@pytest.mark.parametrize("path", PLAN_FILES, ids=_id)
def test_plan_file_verdict(path: Path) -> None:
    """The validator accepts every valid-* plan and rejects every invalid-* one for its stated reason."""
    comp = compiled(path.parents[1].name)
    verdict = validate(read_plan_file(path, comp.compiled), comp.model, comp.goal)
    if path.name.startswith("valid-"):
        assert verdict.ok, verdict.reason
        return
    assert path.name.startswith("invalid-"), "plan files are named valid-* or invalid-*"
    notes = header(path)
    assert notes.get("wrong") and notes.get("reason"), "line 1 '; wrong: ...', line 2 '; reason: ...'"
    assert not verdict.ok
    assert notes["reason"] in verdict.reason


@pytest.mark.parametrize("path", [p for p in PLAN_FILES if p.name.startswith("valid-")], ids=_id)
def test_valid_plans_meet_the_catalogue_facts(path: Path) -> None:
    """A validated plan satisfies every fact expected.json states for all valid plans."""
    test_id = path.parents[1].name
    comp = compiled(test_id)
    plan = read_plan_file(path, comp.compiled)
    assert check_plan(expected(test_id), plan, comp.model, optimal=False) == []


@pytest.mark.parametrize(("name", "code", "start"), [
    ("valid-one-robot.plan", 0, "valid: 2 steps, makespan 20.0 s"),
    ("invalid-reversed.plan", 1, "invalid: Arbitrary_Action_2 by AMIGO at t=0 comes too early"),
])
def test_cli_validate(capsys, name: str, code: int, start: str) -> None:
    """`owlsplan validate --plan` exits 0 for a valid plan and 1 with 'invalid: ...' otherwise."""
    plan = CATALOGUE / "A1.1" / "plans" / name
    got = main(["validate", str(CATALOGUE / "A1.1"), "--encoding", "htn", "--plan", str(plan)])
    out, err = capsys.readouterr()
    assert (got, err) == (code, "")
    assert out.startswith(start)
