"""Mutation fuzzing of domains/ (bench/fuzz.py): any mangled input ends in exit 0, 1 or 2, one error line.

A fixed seed and a small budget keep it fast and reproducible; the long run
is `python bench/fuzz.py --mutants 500`. Mutants that once broke the loader
are kept under tests/data/fuzz/ as regression cases.
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from bench_scripts import load_bench

ROOT = Path(__file__).resolve().parent.parent


fuzz = load_bench("fuzz")

SEED = 7
MUTANTS = 60
KEPT = ROOT / "tests" / "data" / "fuzz"


def _explain(mutant: fuzz.Mutant, kind: str, run: fuzz.Run) -> str:
    return (f"{kind}: mutant {mutant.index} of seed {SEED} ({mutant.mutator} of "
            f"{mutant.domain.relative_to(ROOT)}/{mutant.file}, {' '.join(mutant.argv)}), "
            f"exit {run.code}\nstderr: {run.err[-2000:]}")


@pytest.mark.slow
@pytest.mark.parametrize("index", range(MUTANTS))
def test_mutant_fails_cleanly(index: int, tmp_path: Path) -> None:
    mutant = fuzz.make_mutant(index, SEED, timeout=5.0)
    kind, run = fuzz.try_mutant(mutant, SEED, tmp_path / "in")
    assert not kind, _explain(mutant, kind, run)


# ---------------------------------------------------------- the checker --
@pytest.mark.parametrize("run, kind", [
    (fuzz.Run(0, "ok\n", ""), ""),
    (fuzz.Run(2, "", "owlsplan: x.ttl:3: bad turtle\n"), ""),
    (fuzz.Run(1, "", "owlsplan: no plan: no robots in the world\n"), ""),
    (fuzz.Run(None, "", ""), "hang"),
    (fuzz.Run(3, "", "owlsplan: what\n"), "exit-code"),
    (fuzz.Run(2, "", "Traceback (most recent call last):\nowlsplan: boom\n"), "traceback"),
    (fuzz.Run(2, "", "owlsplan: internal error: KeyError: 'x' (rerun with --debug)\n"), "internal-error"),
    (fuzz.Run(2, "", "owlsplan: one\nowlsplan: two\n"), "error-lines"),
    (fuzz.Run(1, "", ""), "error-lines"),
])
def test_failure_kinds(run: fuzz.Run, kind: str) -> None:
    assert fuzz.failure(run) == kind


def test_the_runner_sees_a_crash(monkeypatch, tmp_path: Path) -> None:
    """A loader bug (any non-OwlsError exception) is reported as a failure, not passed as exit 2."""
    import compiler.load

    def broken(paths):
        raise KeyError("boom")

    monkeypatch.setattr(compiler.load, "load", broken)
    run = fuzz.run_cli(["compile", str(ROOT / "domains" / "catalogue" / "A1.1")])
    assert run.code == 2 and fuzz.failure(run) == "internal-error"


# ------------------------------------------------------------ mutators --
@pytest.mark.parametrize("name", sorted(fuzz.MUTATORS))
def test_each_mutator_changes_a_domain_file_reproducibly(name: str) -> None:
    data = (ROOT / "domains" / "catalogue" / "A1.1" / "process.ttl").read_bytes()
    mutate = fuzz.create_mutator(name)
    first = mutate(data, random.Random(3))
    assert first != data
    assert mutate(data, random.Random(3)) == first


def test_mutants_are_reproducible_and_varied() -> None:
    mutants = [fuzz.make_mutant(i, SEED) for i in range(MUTANTS)]
    assert mutants == [fuzz.make_mutant(i, SEED) for i in range(MUTANTS)]
    assert {m.mutator for m in mutants} == set(fuzz.MUTATORS)
    assert {m.argv[0] for m in mutants} == {"compile", "plan"}


# ---------------------------------------------------- kept regressions --
KEPT_FOLDERS = sorted(p.parent for p in KEPT.glob("*/expected.txt"))  # open/ holds unfixed ones


@pytest.mark.parametrize("folder", KEPT_FOLDERS, ids=lambda p: p.name)
def test_kept_mutant(folder: Path) -> None:
    """A mutant the fuzzer once failed on: exit code and message fragment (expected.txt lines 1-2).

    The fixes are in the loader, so one encoding (flat, where most crashed) is enough.
    """
    expected = (folder / "expected.txt").read_text().splitlines()
    code, fragment = int(expected[0]), expected[1]
    run = fuzz.run_cli(["compile", "--encoding", "flat", str(folder)])
    assert fuzz.failure(run) == "" and run.code == code, run.err
    assert fragment in run.err


def test_open_var_bound_to_an_unrelated_class() -> None:
    """fuzz seed 11 mutant 967 (RDF/XML of B1.2.8, a byte deleted: op:Robot became vocabRobot)."""
    run = fuzz.run_cli(["compile", "--encoding", "flat", str(KEPT / "open" / "unrelated-class-binding")])
    assert fuzz.failure(run) == "", run.err
    assert run.code == 2 and "vocabRobot, which no loaded ontology defines" in run.err
