"""Hostile and broken inputs (tests/data/bad): exit codes, one-line messages, no traceback, no leaks.

Every case of tests/data/bad/cases.json runs through `cli.main` in-process
with the network cut off: any attempt to open a socket or a URL fails the
test loudly instead of hanging or leaking.
"""

from __future__ import annotations

import json
import logging
import socket
import tracemalloc
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest

from cli import main
from compiler.limits import DEFAULT_MAX_GROUND, MAX_GROUND_ENV, max_ground
from compiler.rdf import DEFAULT_MAX_INPUT_BYTES, MAX_BYTES_ENV, max_input_bytes

ROOT = Path(__file__).resolve().parent.parent
BAD = ROOT / "tests" / "data" / "bad"
CASES = json.loads((BAD / "cases.json").read_text(encoding="utf-8"))


class NetworkUsed(AssertionError):
    """Raised when code under test tries to reach the network."""


@pytest.fixture(autouse=True)
def no_network(monkeypatch: pytest.MonkeyPatch) -> Iterator[list[str]]:
    """Make every connection attempt raise, and fail the test even if the code swallowed it."""
    attempts: list[str] = []

    def refuse(*args: object, **kwargs: object) -> None:
        attempts.append(repr(args))
        raise NetworkUsed(f"network access attempted: {args!r}")

    monkeypatch.setattr(socket.socket, "connect", refuse)
    monkeypatch.setattr(socket.socket, "connect_ex", refuse)
    monkeypatch.setattr(socket, "create_connection", refuse)
    monkeypatch.setattr(urllib.request, "urlopen", refuse)
    yield attempts
    assert not attempts, f"network access attempted: {attempts}"


def run(capsys: pytest.CaptureFixture[str], caplog: pytest.LogCaptureFixture,
        argv: list[str]) -> tuple[int, str, str]:
    """Run the CLI in-process; return (exit code, stdout, stderr plus warnings logged)."""
    with caplog.at_level(logging.WARNING):
        code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    logged = "".join(f"{r.levelname} {r.name}: {r.getMessage()}\n" for r in caplog.records)
    return code, out, err + logged


def test_network_is_cut_off(no_network: list[str]) -> None:
    with pytest.raises(NetworkUsed):
        socket.create_connection(("example.org", 80))
    with pytest.raises(NetworkUsed):
        urllib.request.urlopen("http://example.org/")
    assert len(no_network) == 2
    no_network.clear()  # expected attempts: the fixture's final check is for the code under test


def owlsplan_lines(err: str) -> list[str]:
    """The error lines the CLI printed (warnings are separate log lines)."""
    return [line for line in err.splitlines() if line.startswith("owlsplan: ")]


def test_corpus_is_big_and_covers_every_exit_code() -> None:
    assert len(CASES) >= 45
    assert {c["exit"] for c in CASES.values()} == {0, 1, 2}
    for name, case in CASES.items():
        assert case["why"], f"{name}: say why the case exists"
        for arg in case["args"]:
            if arg.startswith("tests/data/bad/") and "does_not_exist" not in arg:
                assert (ROOT / arg).exists(), f"{name}: {arg} is missing"


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_input(name: str, capsys, caplog, monkeypatch: pytest.MonkeyPatch) -> None:
    case = CASES[name]
    monkeypatch.chdir(ROOT)
    for key, value in case.get("env", {}).items():
        monkeypatch.setenv(key, value)
    code, out, err = run(capsys, caplog, case["args"])
    assert "Traceback" not in out + err
    assert code == case["exit"], f"{name}: exit {code}, stderr: {err}"
    assert case["message"] in err, f"{name}: {case['message']!r} not in {err!r}"
    if code == 0 and "--json" in case["args"]:
        json.loads(out)  # nothing but the JSON document on stdout
    if code == 2:
        lines = owlsplan_lines(err)
        assert len(lines) == 1 and "internal error" not in lines[0], err
        assert _names_a_place(lines[0], case), f"{name}: the message names no file or URI: {lines[0]}"


def _names_a_place(line: str, case: dict) -> bool:
    """A message names an input file or folder, a URI, or the environment variable at fault."""
    places = [a for a in case["args"] if "/" in a] + ["http://", "https://", *case.get("env", {})]
    return any(p in line for p in places) or "--input" in line


XXE = """<?xml version="1.0"?>
<!DOCTYPE rdf:RDF [ <!ENTITY secret SYSTEM "{uri}"> ]>
<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"
         xmlns:rdfs="http://www.w3.org/2000/01/rdf-schema#">
  <rdf:Description rdf:about="http://example.org/leak"><rdfs:comment>&secret;</rdfs:comment></rdf:Description>
</rdf:RDF>
"""
XXE_VARIANTS = {  # name -> (template, file encoding)
    "general entity": (XXE, "utf-8"),
    "parameter entity": (XXE.replace('<!ENTITY secret SYSTEM "{uri}">', '<!ENTITY % s SYSTEM "{uri}"> %s;'),
                         "utf-8"),
    "external DTD": (XXE.replace('[ <!ENTITY secret SYSTEM "{uri}"> ]', 'SYSTEM "{uri}"')
                     .replace("&secret;", "x"), "utf-8"),
    "comment hides ]>": (XXE.replace("[ <!ENTITY", "[ <!-- ]> --> <!ENTITY"), "utf-8"),
    "entity value holds ]>": (XXE.replace("[ <!ENTITY", '[ <!ENTITY a "]>"> <!ENTITY'), "utf-8"),
    "second DOCTYPE": (XXE.replace("<!DOCTYPE", '<!DOCTYPE rdf:RDF [ <!ENTITY a "ok"> ]>\n<!DOCTYPE', 1),
                       "utf-8"),
    "UTF-16 file": (XXE, "utf-16"),
    "UTF-7 declared": (XXE.replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="utf-7"?>'),
                       "utf-7"),
    "corpus file": ((BAD / "xxe_local_file.rdf").read_text(encoding="utf-8")
                    .replace("file:///etc/passwd", "{uri}"), "utf-8"),
}


@pytest.mark.parametrize("variant", sorted(XXE_VARIANTS))
@pytest.mark.parametrize("command", ["compile", "plan"])
def test_xxe_never_leaks_the_local_file(variant: str, command: str, tmp_path: Path, capsys, caplog) -> None:
    marker = "SECRET-7f3a9c-do-not-print"
    secret = tmp_path / "secret.txt"
    secret.write_text(marker + "\n", encoding="utf-8")
    attack = tmp_path / "attack.rdf"
    template, encoding = XXE_VARIANTS[variant]
    attack.write_bytes(template.replace("{uri}", secret.as_uri()).encode(encoding))
    code, out, err = run(capsys, caplog, [command, attack, "--json"])
    assert code == 2 and marker not in out + err and "Traceback" not in err
    assert str(attack) in err and "entity declarations are not allowed" in err


def test_billion_laughs_is_refused_with_bounded_memory(capsys, caplog, monkeypatch) -> None:
    monkeypatch.chdir(ROOT)
    tracemalloc.start()
    try:
        code, _, err = run(capsys, caplog, ["compile", BAD / "billion_laughs.rdf"])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert code == 2 and "entity declarations are not allowed" in err
    assert peak < 200 * 1024 * 1024, f"peak {peak / 1e6:.0f} MB"


def test_one_big_entity_repeated_is_refused_before_expanding(capsys, caplog, monkeypatch) -> None:
    """60 kB x 20000 references would be 1.2 GB: the size is computed, not built."""
    monkeypatch.chdir(ROOT)
    tracemalloc.start()
    try:
        code, _, err = run(capsys, caplog, ["compile", BAD / "quadratic_blowup.rdf"])
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert code == 2 and "more than the limit of 52428800" in err
    assert peak < 200 * 1024 * 1024, f"peak {peak / 1e6:.0f} MB"


# ------------------------------------------------------------ size limits --
@pytest.mark.parametrize("raw, expected", [(None, DEFAULT_MAX_INPUT_BYTES), ("1234", 1234)])
def test_input_cap_is_overridable(monkeypatch, raw: str | None, expected: int) -> None:
    if raw is None:
        monkeypatch.delenv(MAX_BYTES_ENV, raising=False)
    else:
        monkeypatch.setenv(MAX_BYTES_ENV, raw)
    assert max_input_bytes() == expected


@pytest.mark.parametrize("raw, expected", [(None, DEFAULT_MAX_GROUND), ("1000", 1000), ("2e6", 2_000_000)])
def test_ground_cap_is_overridable(monkeypatch, raw: str | None, expected: int) -> None:
    if raw is None:
        monkeypatch.delenv(MAX_GROUND_ENV, raising=False)
    else:
        monkeypatch.setenv(MAX_GROUND_ENV, raw)
    assert max_ground() == expected


def test_input_cap_counts_all_files_before_parsing(tmp_path: Path, capsys, caplog, monkeypatch) -> None:
    """Garbage beyond the cap is refused by size, not by parsing it."""
    monkeypatch.setenv(MAX_BYTES_ENV, "100")
    big = tmp_path / "big.ttl"
    big.write_bytes(b"\x00" * 101)
    code, _, err = run(capsys, caplog, ["compile", big])
    assert code == 2 and "input is 101 bytes, more than the limit of 100 bytes" in err


def test_grounding_estimate_names_size_and_cap(capsys, caplog, monkeypatch) -> None:
    from compiler.errors import TooLarge
    from compiler.limits import check_ground_size
    from compiler.load import load
    from compiler.pipeline import resolve_goal

    model = load([ROOT / "domains" / "cocktail_party"])
    goal = resolve_goal(model, None)
    sizes = {e: check_ground_size(model, goal, e, goal.process) for e in ("htn", "flat", "classical")}
    assert 0 < sizes["htn"] <= sizes["flat"] <= sizes["classical"]
    monkeypatch.setenv(MAX_GROUND_ENV, str(sizes["htn"] - 1))
    with pytest.raises(TooLarge, match=rf"CocktailParty: problem too large: ~{sizes['htn']} ground actions "
                                       rf"\(limit {sizes['htn'] - 1}; raise {MAX_GROUND_ENV}"):
        check_ground_size(model, goal, "htn", goal.process)


def test_generated_party_8x30_passes_the_default_ground_cap(tmp_path: Path, monkeypatch) -> None:
    from compiler.generate import generate_party, write_world
    from compiler.limits import estimate_ground_actions
    from compiler.load import load
    from compiler.pipeline import resolve_goal

    monkeypatch.delenv(MAX_GROUND_ENV, raising=False)
    world = write_world(generate_party(8, 30, 0), tmp_path).parent
    model = load([world, ROOT / "domains" / "cocktail_party"])
    goal = resolve_goal(model, None)
    for encoding in ("htn", "flat", "classical"):
        assert estimate_ground_actions(model, goal, encoding) * 5 < max_ground(), encoding


@pytest.mark.parametrize("error, code, line", [
    (RuntimeError("first\nsecond"), 2, "owlsplan: internal error: RuntimeError: first second (rerun"),
    (RecursionError("maximum recursion depth exceeded"), 2, "owlsplan: internal error: RecursionError"),
    (KeyboardInterrupt(), 130, ""),  # typer turns Ctrl-C into exit 130
])
def test_crashes_and_interrupts_are_one_line(error: BaseException, code: int, line: str, capsys, caplog,
                                             monkeypatch) -> None:
    import compiler.pipeline

    def explode(*args: object, **kwargs: object) -> None:
        raise error

    monkeypatch.setattr(compiler.pipeline, "compile_files", explode)
    got, out, err = run(capsys, caplog, ["compile", ROOT / "domains" / "catalogue" / "A1.1"])
    assert got == code and out == "" and "Traceback" not in err
    assert err.strip().startswith(line) and len(err.strip().splitlines()) <= 1
