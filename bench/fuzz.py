"""Mutation fuzzer over the domains/ files: byte flips, deletions, truncation, triple edits.

Each mutant is one domain folder with one file mutated, run in-process as
`owlsplan compile` (or `plan --timeout T` on tiny catalogue domains). It
passes when the exit code is 0, 1 or 2, nothing shows a traceback or an
internal error, and a non-zero exit prints exactly one error line. Mutant i
of seed S is always the same input, so a failure is reproducible by number.
tests/test_fuzz.py runs a small budget; the long run is this script:

    python bench/fuzz.py --mutants 500 --seed 1 --timeout 5 --keep out/fuzz
"""

from __future__ import annotations

import argparse
import contextlib
import io
import logging
import random
import re
import shutil
import signal
import sys
import time
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

ROOT = Path(__file__).resolve().parent.parent
DOMAINS = ROOT / "domains"
TINY = ("A1.1", "A1.4", "A1.7", "C2.2", "D1.3")  # catalogue domains small enough to plan per mutant
HANG_SECONDS = 60  # in-process compile of any domain takes well under this

Mutator = Callable[[bytes, random.Random], bytes]


# ------------------------------------------------------------ mutators ----
def flip_bytes(data: bytes, rng: random.Random) -> bytes:
    """Flip one random bit in each of 1-4 random bytes."""
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        i = rng.randrange(len(out))
        out[i] ^= 1 << rng.randrange(8)
    return bytes(out)


def delete_bytes(data: bytes, rng: random.Random) -> bytes:
    """Delete a random run of 1-16 bytes."""
    i = rng.randrange(len(data))
    return data[:i] + data[i + rng.randint(1, 16):]


def truncate(data: bytes, rng: random.Random) -> bytes:
    """Cut the file at a random point."""
    return data[: rng.randrange(len(data))]


def _graph_edit(data: bytes, rng: random.Random, edit: Callable) -> bytes:
    """Parse Turtle, apply `edit(graph, triples, rng)`, write Turtle back."""
    import rdflib

    graph = rdflib.Graph()
    graph.parse(data=data.decode("utf-8"), format="turtle")
    triples = sorted(graph, key=lambda t: tuple(str(x) for x in t))  # rdflib's order is not stable
    if triples:
        edit(graph, triples, rng)
    with warnings.catch_warnings():  # rdflib warns when it writes an ill-typed literal: that is the point
        warnings.simplefilter("ignore")
        return graph.serialize(format="turtle").encode("utf-8")


def drop_triples(data: bytes, rng: random.Random) -> bytes:
    """Remove 1-3 random triples."""
    def edit(graph, triples, rng):
        for t in rng.sample(triples, min(len(triples), rng.randint(1, 3))):
            graph.remove(t)
    return _graph_edit(data, rng, edit)


def duplicate_triple(data: bytes, rng: random.Random) -> bytes:
    """Give a random subject a second value for one of its properties (the object of another triple)."""
    def edit(graph, triples, rng):
        s, p, _ = rng.choice(triples)
        graph.add((s, p, rng.choice(triples)[2]))
    return _graph_edit(data, rng, edit)


def retarget_triple(data: bytes, rng: random.Random) -> bytes:
    """Replace the object of a random triple by the object of another."""
    def edit(graph, triples, rng):
        s, p, o = rng.choice(triples)
        graph.remove((s, p, o))
        graph.add((s, p, rng.choice(triples)[2]))
    return _graph_edit(data, rng, edit)


HOSTILE_LITERALS = (("NaN", "float"), ("-1", "integer"), ("1e308", "double"), ("", "string"),
                    ("abc", "decimal"), ("0", "integer"), ("INF", "double"), ("(and", "string"))


def hostile_literal(data: bytes, rng: random.Random) -> bytes:
    """Replace a random literal by NaN, a negative, a huge or an ill-typed value."""
    from rdflib import XSD, Literal

    def edit(graph, triples, rng):
        literals = [t for t in triples if isinstance(t[2], Literal)] or triples
        s, p, o = rng.choice(literals)
        text, dtype = rng.choice(HOSTILE_LITERALS)
        graph.remove((s, p, o))
        graph.add((s, p, Literal(text, datatype=XSD[dtype])))
    return _graph_edit(data, rng, edit)


def dangle(data: bytes, rng: random.Random) -> bytes:
    """Point a random triple's object at a node nothing describes."""
    from rdflib import URIRef

    def edit(graph, triples, rng):
        s, p, o = rng.choice(triples)
        graph.remove((s, p, o))
        graph.add((s, p, URIRef(f"http://example.org/fuzz#dangling{rng.randrange(1000)}")))
    return _graph_edit(data, rng, edit)


def as_xml(data: bytes, rng: random.Random) -> bytes:
    """Rewrite the Turtle as RDF/XML, then flip, delete or truncate bytes (the XML reader's turn)."""
    damage = rng.choice((flip_bytes, delete_bytes, truncate))
    return damage(_stable_xml(data).encode("utf-8"), rng)


def _attr(node) -> str:
    return escape(str(node), {'"': "&quot;"})


def _stable_xml(turtle: bytes) -> str:
    """Plain RDF/XML of a Turtle file, the same text in every process (rdflib's writer orders by hash)."""
    import rdflib
    from rdflib.compare import to_canonical_graph

    graph = to_canonical_graph(rdflib.Graph().parse(data=turtle.decode("utf-8"), format="turtle"))
    lines = ['<?xml version="1.0" encoding="utf-8"?>',
             '<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">']
    for s, p, o in sorted(graph, key=lambda t: tuple(str(x) for x in t)):
        ns, local = re.match(r"(.*[#/])([^#/]*)$", str(p)).groups()
        subject = f'rdf:nodeID="{s}"' if isinstance(s, rdflib.BNode) else f'rdf:about="{_attr(s)}"'
        if isinstance(o, rdflib.Literal):
            dtype = f' rdf:datatype="{o.datatype}"' if o.datatype else ""
            value = f'<p:{local} xmlns:p="{ns}"{dtype}>{escape(str(o))}</p:{local}>'
        else:
            ref = "nodeID" if isinstance(o, rdflib.BNode) else "resource"
            value = f'<p:{local} xmlns:p="{ns}" rdf:{ref}="{_attr(o)}"/>'
        lines.append(f"  <rdf:Description {subject}>{value}</rdf:Description>")
    return "\n".join(lines + ["</rdf:RDF>"]) + "\n"


MUTATORS: dict[str, Mutator] = {
    "flip": flip_bytes, "delete": delete_bytes, "truncate": truncate,
    "drop-triples": drop_triples, "duplicate-triple": duplicate_triple, "retarget-triple": retarget_triple,
    "hostile-literal": hostile_literal, "dangle": dangle, "xml": as_xml,
}
XML_MUTATORS = {"xml"}  # their output is RDF/XML: written as .owl so the loader reads it as XML


def create_mutator(name: str) -> Mutator:
    """The mutator registered as `name`."""
    if name not in MUTATORS:
        raise KeyError(f"unknown mutator {name!r}: choose one of {', '.join(MUTATORS)}")
    return MUTATORS[name]


# ------------------------------------------------------------- mutants ----
@dataclass(frozen=True)
class Mutant:
    """One input folder: which domain, which file, how it was mutated, and the command line."""

    index: int
    domain: Path
    file: str
    mutator: str
    argv: tuple[str, ...]  # command and options; the folder is appended


def domain_folders() -> list[Path]:
    """Every folder under domains/ that holds Turtle files, sorted."""
    return sorted({p.parent for p in DOMAINS.rglob("*.ttl")})


def plan_mutant(index: int, seed: int, timeout: float) -> bool:
    """Whether mutant `index` runs `plan` (one in six) rather than `compile`."""
    return random.Random(f"{seed}:{index}:cmd").random() < 1 / 6 and timeout > 0


def make_mutant(index: int, seed: int, timeout: float = 5.0) -> Mutant:
    """Mutant `index` of `seed`: the same every time."""
    rng = random.Random(f"{seed}:{index}")
    if plan_mutant(index, seed, timeout):
        domain = DOMAINS / "catalogue" / rng.choice(TINY)
        argv: tuple[str, ...] = ("plan", "--timeout", f"{timeout:g}")
    else:
        domain = rng.choice(domain_folders())
        argv = ("compile", "--encoding", rng.choice(("htn", "flat", "classical")))
    file = rng.choice(sorted(p.name for p in domain.glob("*.ttl")))
    return Mutant(index, domain, file, rng.choice(sorted(MUTATORS)), argv)


def write_mutant(mutant: Mutant, seed: int, into: Path) -> Path:
    """Copy the domain's Turtle files into `into`, the chosen one mutated; return the folder."""
    into.mkdir(parents=True, exist_ok=True)
    rng = random.Random(f"{seed}:{mutant.index}:bytes")
    for src in sorted(mutant.domain.glob("*.ttl")):
        data = src.read_bytes()
        name = src.name
        if src.name == mutant.file:
            data = create_mutator(mutant.mutator)(data, rng)
            name = src.stem + ".owl" if mutant.mutator in XML_MUTATORS else name
        (into / name).write_bytes(data)
    return into


# ------------------------------------------------------------- running ----
class Hang(BaseException):
    """Raised by the alarm: an in-process run took far too long (BaseException: cli.main lets it out)."""


@dataclass(frozen=True)
class Run:
    code: int | None  # None: it hung
    out: str
    err: str


def _alarm(signum, frame) -> None:
    raise Hang()


def run_cli(argv: list[str], hang_seconds: int = HANG_SECONDS) -> Run:
    """Run `owlsplan argv` in-process, capturing stdout and stderr; code None when it hangs."""
    from cli import main

    out, err = io.StringIO(), io.StringIO()
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(hang_seconds)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code: int | None = main(argv)
    except Hang:
        code = None
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    return Run(code, out.getvalue(), err.getvalue())


def failure(run: Run) -> str:
    """The kind of failure a run shows, or '' when it behaved."""
    text = run.out + run.err
    errors = [line for line in run.err.splitlines() if line.startswith("owlsplan:")]
    checks = (
        (run.code is None, "hang"),
        (run.code not in (0, 1, 2), "exit-code"),
        ("Traceback" in text, "traceback"),
        ("internal error" in text, "internal-error"),
        (run.code != 0 and len(errors) != 1, "error-lines"),
    )
    return next((kind for bad, kind in checks if bad), "")


def try_mutant(mutant: Mutant, seed: int, into: Path) -> tuple[str, Run]:
    """Write and run one mutant; its failure kind ('' if none) and the run."""
    folder = write_mutant(mutant, seed, into)
    run = run_cli([*mutant.argv, str(folder)])
    return failure(run), run


# -------------------------------------------------------------- script ----
def _keep(mutant: Mutant, folder: Path, kind: str, run: Run, keep: Path) -> Path:
    """Copy a failing mutant under `keep`, with what it printed."""
    dest = keep / f"{mutant.index:05d}-{kind}"
    shutil.copytree(folder, dest, dirs_exist_ok=True)
    (dest / "run.txt").write_text(f"argv: {' '.join(mutant.argv)} <folder>\nsource: {mutant.domain}\n"
                                  f"file: {mutant.file}\nmutator: {mutant.mutator}\nexit: {run.code}\n"
                                  f"--- stdout\n{run.out}\n--- stderr\n{run.err}\n")
    return dest


def fuzz(mutants: int, seed: int, timeout: float, keep: Path, show: int = 10) -> tuple[Counter, Counter]:
    """Run `mutants` mutants; failures by kind, exit codes; keep (and print) the first `show` failures."""
    import tempfile

    failures: Counter[str] = Counter()
    codes: Counter[str] = Counter()
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(mutants):
            mutant = make_mutant(i, seed, timeout)
            folder = Path(tmp) / f"m{i}"
            kind, run = try_mutant(mutant, seed, folder)
            codes[f"{mutant.argv[0]} exit {run.code}"] += 1
            if kind:
                failures[kind] += 1
                if sum(failures.values()) <= show:
                    print(f"FAIL {kind}: mutant {i} ({mutant.mutator} of {mutant.domain.name}/{mutant.file}, "
                          f"{mutant.argv[0]}) -> {_keep(mutant, folder, kind, run, keep)}", flush=True)
            shutil.rmtree(folder, ignore_errors=True)
    return failures, codes


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", type=int, default=300, help="how many mutants to try")
    parser.add_argument("--seed", type=int, default=1, help="same seed, same mutants")
    parser.add_argument("--timeout", type=float, default=5.0,
                        help="planner seconds for plan mutants (0: compile only)")
    parser.add_argument("--keep", type=Path, default=ROOT / "out" / "fuzz", help="folder for failing mutants")
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    logging.basicConfig(level=logging.CRITICAL, handlers=[logging.NullHandler()])
    t0 = time.perf_counter()
    failures, codes = fuzz(args.mutants, args.seed, args.timeout, args.keep)
    print(f"{args.mutants} inputs tried in {time.perf_counter() - t0:.0f} s: "
          + ", ".join(f"{k}: {n}" for k, n in sorted(codes.items())))
    print(f"{sum(failures.values())} failures" + "".join(f"\n  {k}: {n}" for k, n in failures.most_common()))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
