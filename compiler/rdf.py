"""Read RDF files and folders into one rdflib graph, safely and without the network.

Inputs are files or folders (searched recursively for RDF_EXTENSIONS). Every
file is parsed into its own graph first so that errors name the file and line,
then the graphs are merged.

World-file rule: a domain folder may hold a default world in files named
`world.*` (e.g. `world.ttl`). If any explicitly given path declares no OWL-S
atomic process, it is a world input (e.g. a generated world, which may still
hold the world's own top-level composite) and the
`world.*` files found inside the *other* given folders are skipped, so
`owlsplan plan worlds/party-4-12 domains/cocktail_party` plans in the
generated world instead of the domain's default one.

Safety: nothing is fetched. owl:imports are satisfied only by the ontology
IRIs of the given files (and the built-in vocabularies); any other import is
reported once and ignored. In RDF/XML, plain internal entities (namespace
abbreviations, as real OWL-S files use) are expanded by owlsplan itself and
every other DTD feature (external DTD or entities, parameter or nested
entities) is rejected before parsing; the XML parser never sees a DTD. The
total input size is capped (OWLSPLAN_MAX_INPUT_BYTES, default 50 MB).
"""

from __future__ import annotations

import codecs
import logging
import os
import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import rdflib
from rdflib import OWL, RDF, Graph, URIRef

from compiler.errors import InputError, ModelError, UsageError

log = logging.getLogger(__name__)

RDF_EXTENSIONS = (".owl", ".rdf", ".xml", ".ttl", ".nt", ".n3")
FORMAT_BY_EXTENSION = {".rdf": "xml", ".xml": "xml", ".ttl": "turtle", ".nt": "nt", ".n3": "n3"}
DEFAULT_MAX_INPUT_BYTES = 50 * 1024 * 1024
MAX_BYTES_ENV = "OWLSPLAN_MAX_INPUT_BYTES"
VOCABULARY_IRI = "http://owlsplan.org/vocab"
OWLS_PREFIX = "http://www.daml.org/services/owl-s/"
ATOMIC_CLASSES = ("AtomicProcess", "SimpleProcess")
# Ontologies owlsplan understands natively: importing them needs no file.
BUILTIN_IMPORTS = (VOCABULARY_IRI, OWLS_PREFIX, "http://www.w3.org/2003/11/swrl",
                   "http://www.w3.org/2003/11/swrlb")

_DOCTYPE = re.compile(r"<!DOCTYPE\b(?P<head>[^\[>]*)(?:\[(?P<subset>.*?)\]\s*)?>", re.S)
_EXTERNAL_ID = re.compile(r"\b(SYSTEM|PUBLIC)\b")
_NO_ENTITIES = "XML entity declarations are not allowed (external entities are never resolved)"


@dataclass
class _Parsed:
    path: Path
    graph: Graph
    given: Path  # the command-line path this file was found under
    in_folder: bool


def read_graph(paths: Sequence[str | Path]) -> tuple[Graph, list[str]]:
    """Parse files and folders into one graph; return it and the files actually used."""
    found = _collect(paths)
    _check_size(found)
    parsed = [_Parsed(f, parse_file(f), given, in_folder) for f, given, in_folder in found]
    kept = _apply_world_rule(parsed)
    graph = Graph()
    for p in kept:
        graph += p.graph
    _check_imports(graph, [p.graph for p in kept])
    return graph, [str(p.path) for p in kept]


def vocabulary_graph() -> Graph:
    """Return the owlsplan extension vocabulary shipped as package data."""
    text = resources.files("compiler").joinpath("data/owlsplan.ttl").read_text("utf-8")
    return Graph().parse(data=text, format="turtle")


# ------------------------------------------------------------ collecting ---
def _collect(paths: Sequence[str | Path]) -> list[tuple[Path, Path, bool]]:
    """List (file, given path, found-in-folder) for every input file."""
    if not paths:
        raise InputError("<no input>", "no files or folders given", hint="pass OWL-S files or folders")
    found: list[tuple[Path, Path, bool]] = []
    for raw in paths:
        given = Path(raw)
        if given.is_dir():
            files = sorted(f for f in given.rglob("*")
                           if f.is_file() and f.suffix.lower() in RDF_EXTENSIONS)
            if not files:
                raise InputError(str(given), "folder holds no RDF files",
                                 hint="expected " + " ".join(RDF_EXTENSIONS))
            found += [(f, given, True) for f in files]
        elif given.is_file():
            found.append((given, given, False))
        else:
            raise InputError(str(given), "no such file or folder")
    return found


def max_input_bytes() -> int:
    """Return the input size cap, from OWLSPLAN_MAX_INPUT_BYTES if set."""
    raw = os.environ.get(MAX_BYTES_ENV)
    if raw is None:
        return DEFAULT_MAX_INPUT_BYTES
    cap = int(raw) if raw.strip().isdigit() else 0
    if cap <= 0:
        raise UsageError(f"{MAX_BYTES_ENV}={raw!r} is not a positive whole number of bytes; "
                         "unset it or give e.g. 100000000")
    return cap


def _check_size(found: list[tuple[Path, Path, bool]]) -> None:
    """Refuse inputs larger than the cap before reading any of them."""
    cap = max_input_bytes()
    total = sum(f.stat().st_size for f, _, _ in found)
    if total > cap:
        where = str(found[0][1]) if len(found) == 1 else f"{len(found)} input files"
        raise InputError(where, f"input is {total} bytes, more than the limit of {cap} bytes",
                         hint=f"set {MAX_BYTES_ENV} to raise the limit")


# -------------------------------------------------------------- parsing ---
def parse_file(path: Path) -> Graph:
    """Parse one file into a graph; every failure becomes an InputError naming the file."""
    data = path.read_bytes()
    text = _decode(path, data)
    if not text.strip():
        raise InputError(str(path), "file is empty", hint="give an RDF/XML, Turtle or N-Triples file")
    fmt = _format_of(path, text)
    if fmt == "xml":
        text = expand_entities(str(path), text)
    else:
        check_no_entities(str(path), text)
    return parse_text(text, fmt, str(path), public_id=path.resolve().as_uri())


def parse_text(text: str, fmt: str, source: str, public_id: str | None = None) -> Graph:
    """Parse `text` in format `fmt`; report errors as InputError(source, line)."""
    graph = Graph()
    try:
        with quiet_rdflib():
            graph.parse(data=text, format=fmt, publicID=public_id)
    except Exception as err:  # rdflib raises many unrelated types for bad input
        raise InputError(source, f"malformed {_FORMAT_NAMES.get(fmt, fmt)}: {_reason(err)}",
                         line=_line_of(err, text)) from None
    _check_iris(graph, source)
    return graph


_BAD_IRI_CHAR = re.compile(r'[<>"{}|\\^`\s]')


def _check_iris(graph: Graph, source: str) -> None:
    """Refuse IRIs with spaces or brackets, which rdflib's Turtle parser lets through but cannot write."""
    for triple in graph:
        for node in triple:
            if isinstance(node, URIRef) and _BAD_IRI_CHAR.search(node):
                shown = str(node)[:80].replace("\n", "\\n")
                raise InputError(source, f"invalid IRI <{shown}>",
                                 hint="IRIs may not contain spaces, quotes or angle brackets")


_FORMAT_NAMES = {"xml": "RDF/XML", "turtle": "Turtle", "nt": "N-Triples", "n3": "N3"}


def _decode(path: Path, data: bytes) -> str:
    """Decode UTF-8, UTF-16 with a byte-order mark, or the XML-declared encoding; reject binary files."""
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        return _decode_as(path, data, "utf-16")
    if b"\x00" in data:
        if _looks_utf16(data):
            raise InputError(str(path), "looks like UTF-16 text without a byte-order mark",
                             hint="save the file as UTF-8")
        raise InputError(str(path), "binary file, not RDF text", hint="give an RDF/XML or Turtle file")
    declared = re.match(rb"\s*<\?xml[^>]*encoding=[\"']([A-Za-z0-9._-]+)[\"']", data)
    encoding = declared.group(1).decode("ascii") if declared else "utf-8-sig"
    return _decode_as(path, data, encoding)


def _decode_as(path: Path, data: bytes, encoding: str) -> str:
    """Decode with `encoding`; InputError naming the line of the first bad byte."""
    try:
        return data.decode(encoding)
    except LookupError:
        raise InputError(str(path), f"unknown text encoding {encoding!r} in the XML declaration",
                         hint="save the file as UTF-8") from None
    except UnicodeDecodeError as err:
        shown = "utf-8" if encoding == "utf-8-sig" else encoding
        line = data[:err.start].count(b"\n") + 1
        raise InputError(str(path), f"not valid {shown} text at line {line} (wrong encoding or binary file)",
                         hint="save the file as UTF-8") from None


def _looks_utf16(data: bytes) -> bool:
    """ASCII-range text in UTF-16: every other byte is NUL."""
    head = data[:4096]
    return head[1::2].count(0) > 0.9 * len(head[1::2]) or head[0::2].count(0) > 0.9 * len(head[0::2])


def check_no_entities(source: str, text: str) -> None:
    """Reject any entity declaration or external DTD (for non-XML files and XML fragments)."""
    if "<!ENTITY" in text.upper() or any(_EXTERNAL_ID.search(d.group("head"))
                                         for d in _DOCTYPE.finditer(text)):
        raise InputError(source, _NO_ENTITIES)


def expand_entities(source: str, text: str) -> str:
    """Expand simple internal entities (`<!ENTITY process "http://...#">`) ourselves; drop the DOCTYPE.

    Real OWL-S RDF/XML abbreviates namespaces this way. Anything else in a
    DOCTYPE -- an external DTD, external or parameter entities, entities that
    refer to other entities (billion laughs), other declarations -- is
    rejected, so the XML parser never sees a DTD and nothing is ever fetched.
    """
    doctype = _DOCTYPE.search(text)
    if doctype is None:
        check_no_entities(source, text)
        return text
    if _EXTERNAL_ID.search(doctype.group("head")):
        raise InputError(source, _NO_ENTITIES)
    entities = _internal_entities(source, doctype.group("subset") or "")
    body = text[:doctype.start()] + text[doctype.end():]
    check_no_entities(source, body)
    size = len(body) + sum(len(_replacement(source, ref.group(1), entities)) - len(ref.group(0))
                           for ref in _ENTITY_REF.finditer(body))
    if size > max_input_bytes():  # measured before building it: one entity x many refs is a bomb too
        raise InputError(source, f"entity expansion gives {size} characters, more than the limit of "
                                 f"{max_input_bytes()}", hint=f"set {MAX_BYTES_ENV} to raise the limit")
    return _ENTITY_REF.sub(lambda ref: _replacement(source, ref.group(1), entities), body)


def _internal_entities(source: str, subset: str) -> dict[str, str]:
    """Read `<!ENTITY name "plain text">` declarations; reject anything else."""
    entities: dict[str, str] = {}
    rest = _COMMENT.sub("", subset)
    for decl in _ENTITY_DECL.finditer(rest):
        value = decl.group("value")[1:-1]
        if decl.group("pe") or any(c in _SAFE_REF.sub("", value) for c in "&%<"):
            raise InputError(source, _NO_ENTITIES,
                             hint="only plain internal entities such as namespace abbreviations")
        entities[decl.group("name")] = value
    if _ENTITY_DECL.sub("", rest).strip():
        raise InputError(source, _NO_ENTITIES,
                         hint="the DOCTYPE may only declare plain internal entities")
    return entities


def _replacement(source: str, name: str, entities: dict[str, str]) -> str:
    """Return an entity's text; predefined XML entities stay for the parser."""
    if name in _PREDEFINED:
        return f"&{name};"
    if name not in entities:
        raise InputError(source, f"undefined XML entity &{name};")
    return entities[name]


_ENTITY_DECL = re.compile(
    r"""<!ENTITY\s+(?P<pe>%\s*)?(?P<name>[A-Za-z_][\w.:-]*)\s+(?P<value>"[^"]*"|'[^']*')\s*>""")
_ENTITY_REF = re.compile(r"&([A-Za-z_][\w.:-]*);")
_SAFE_REF = re.compile(r"&(?:amp|lt|gt|quot|apos|#[0-9]+|#x[0-9A-Fa-f]+);")  # no expansion needed
_COMMENT = re.compile(r"<!--.*?-->", re.S)
_PREDEFINED = ("amp", "lt", "gt", "quot", "apos")


def _format_of(path: Path, text: str) -> str:
    """Pick the rdflib format from the extension, else from the content."""
    fmt = FORMAT_BY_EXTENSION.get(path.suffix.lower())
    if fmt is not None:
        return fmt
    head = text.lstrip()[:4096]
    if head.startswith("<") and ("rdf:RDF" in head or "<?xml" in head):
        return "xml"
    if re.match(r"<[^>\s]+>\s+<[^>\s]+>", head) and "@prefix" not in head:
        return "nt"
    return "turtle"


def _reason(err: Exception) -> str:
    """Return the parser's own one-line explanation."""
    why = getattr(err, "_why", None) or getattr(err, "msg", None) or getattr(err, "_msg", None)
    text = str(why if why else err).strip().splitlines()
    return text[0] if text else type(err).__name__


def _line_of(err: Exception, text: str) -> int | None:
    """Return the 1-based line the parser complained about, when it says."""
    if hasattr(err, "getLineNumber"):
        return int(err.getLineNumber())
    if isinstance(getattr(err, "lines", None), int):
        return err.lines + 1  # BadSyntax counts from 0
    bad = re.match(r"Invalid line: (.*)", str(getattr(err, "msg", "")))
    if bad:
        for number, line in enumerate(text.splitlines(), 1):
            if bad.group(1).strip() in line:
                return number
    return None


@contextmanager
def quiet_rdflib() -> Iterator[None]:
    """Silence rdflib's loggers: it logs tracebacks for malformed XMLLiterals."""
    names = ["rdflib"] + [n for n in logging.root.manager.loggerDict if n.startswith("rdflib.")]
    loggers = [logging.getLogger(n) for n in names]
    saved = [lg.disabled for lg in loggers]
    for lg in loggers:
        lg.disabled = True
    try:
        yield
    finally:
        for lg, was in zip(loggers, saved, strict=True):
            lg.disabled = was


# --------------------------------------------------- world-file rule -------
def has_atomic_process(graph: Graph) -> bool:
    """Say whether a graph declares an OWL-S atomic (or simple) process, any OWL-S version."""
    for cls in graph.objects(None, RDF.type):
        text = str(cls)
        if text.startswith(OWLS_PREFIX) and text.rsplit("#", 1)[-1] in ATOMIC_CLASSES:
            return True
    return False


def _apply_world_rule(parsed: list[_Parsed]) -> list[_Parsed]:
    """Drop default `world.*` files of domain folders when a world-only input is given."""
    by_given: dict[Path, list[_Parsed]] = {}
    for p in parsed:
        by_given.setdefault(p.given, []).append(p)
    world_only = {g for g, items in by_given.items() if not any(has_atomic_process(p.graph) for p in items)}
    if not world_only:
        return parsed
    kept = []
    for p in parsed:
        if p.in_folder and p.given not in world_only and p.path.stem.lower() == "world":
            log.info("skipping default world %s: a world-only input was given", p.path)
            continue
        kept.append(p)
    return kept


# -------------------------------------------------------------- imports ---
def _check_imports(graph: Graph, graphs: list[Graph]) -> None:
    """Warn once per owl:imports that no given file satisfies; never fetch it."""
    known = {_norm(s) for g in graphs for s in g.subjects(RDF.type, OWL.Ontology)}
    for iri in sorted({str(o) for o in graph.objects(None, OWL.imports)}):
        if _norm(URIRef(iri)) in known or iri.startswith(BUILTIN_IMPORTS):
            continue
        log.warning("owl:imports <%s> not found locally; continuing without it", iri)


def _norm(iri: rdflib.term.Node) -> str:
    """Compare ontology IRIs without a trailing '#' or '/'."""
    return str(iri).rstrip("#/")


# ------------------------------------------------------ graph helpers ------
def local_name(uri: str) -> str:
    """Return the part of a URI after its last '#', '/' or ':'."""
    for sep in ("#", "/", ":"):
        if sep in uri:
            tail = uri.rsplit(sep, 1)[1]
            if tail:
                return tail
    return uri


OBJLIST = rdflib.Namespace(OWLS_PREFIX + "1.2/generic/ObjectList.owl#")
_FIRST = (RDF.first, OBJLIST.first)
_REST = (RDF.rest, OBJLIST.rest)
_NIL = (RDF.nil, OBJLIST.nil)


def read_list(graph: Graph, head: rdflib.term.Node, owner: str) -> list[rdflib.term.Node]:
    """Read an rdf:List or OWL-S ObjectList (first/rest/nil); ModelError if broken or cyclic."""
    items: list[rdflib.term.Node] = []
    seen: set[rdflib.term.Node] = set()
    node = head
    while node not in _NIL:
        if node in seen:
            raise ModelError(owner, "list is cyclic", hint="end the list with rdf:nil / objList:nil")
        seen.add(node)
        first = _one_of(graph, node, _FIRST, owner)
        rest = _one_of(graph, node, _REST, owner)
        if first is None or rest is None:
            what = "has no first element" if first is None else "does not end in nil"
            raise ModelError(owner, f"list {what} (at {node.n3()})",
                             hint="every list cell needs first and rest; the last rest is nil")
        items.append(first)
        node = rest
    return items


def _one_of(graph: Graph, node: rdflib.term.Node, preds: tuple[URIRef, ...],
            owner: str) -> rdflib.term.Node | None:
    """Return the one value `node` has for `preds` (rdf: or objList: spelling); None if none."""
    values = {v for pred in preds for v in graph.objects(node, pred)}
    if len(values) > 1:
        raise ModelError(owner, f"list cell {node.n3()} has {len(values)} values for "
                                f"{local_name(str(preds[0]))}",
                         hint="a list cell holds one first and one rest")
    return values.pop() if values else None
