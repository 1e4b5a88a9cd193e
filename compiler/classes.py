"""Class reasoning: the superclass closure of every class, computed by owlready2.

owlready2 keeps global state and fetches imported ontologies over the network,
so each call gets a fresh `owlready2.World`, is fed N-Triples from memory with
every owl:imports triple removed, and `urllib.request.urlopen` is blocked while
owlready2 runs. No external DL reasoner (HermiT/Pellet) is started: told
subsumption (rdfs:subClassOf, owl:equivalentClass, both transitive) is what the
capability checks need, and it answers in milliseconds without Java.
"""

from __future__ import annotations

import io
import logging
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from typing import Any

import owlready2
from rdflib import Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS
from rdflib.term import Node

from compiler.errors import InputError, ModelError

log = logging.getLogger(__name__)

_SCRATCH_IRI = "urn:owlsplan:reasoning#"
_CLASS_TYPES = (OWL.Class, RDFS.Class)
_CLASS_LINKS = (RDFS.subClassOf, OWL.equivalentClass)
# RDF/RDFS/OWL/XSD terms are the language itself, not classes of the domain.
_BUILTIN_NAMESPACES = (str(RDF), str(RDFS), str(OWL), "http://www.w3.org/2001/XMLSchema#")


def superclass_closure(graph: Graph) -> dict[str, frozenset[str]]:
    """Map every named class in `graph` to all its named superclasses (not itself, not owl:Thing)."""
    classes = class_uris(graph)
    data = _ntriples_without_imports(graph, classes)
    with _no_network(), _owlready_prints():
        world = owlready2.World()
        try:
            _load(world, data)
            closure = {c: _ancestors(world, c) for c in classes}
        finally:
            world.close()
    log.debug("class closure: %d classes", len(closure))
    return closure


def class_uris(graph: Graph) -> set[str]:
    """Every named class: declared, linked by subClassOf/equivalentClass, or used as an rdf:type."""
    found: set[URIRef] = set()
    for cls_type in _CLASS_TYPES:
        found.update(s for s in graph.subjects(RDF.type, cls_type) if isinstance(s, URIRef))
    for link in _CLASS_LINKS:
        for s, o in graph.subject_objects(link):
            found.update(x for x in (s, o) if isinstance(x, URIRef))
    found.update(o for o in graph.objects(None, RDF.type) if isinstance(o, URIRef))
    return {str(c) for c in found if not str(c).startswith(_BUILTIN_NAMESPACES)}


def _ntriples_without_imports(graph: Graph, classes: set[str]) -> bytes:
    """Write the schema part of `graph` as N-Triples, minus owl:imports (owlready2 would fetch them).

    Only OWL/RDFS/RDF axioms between URIs and blank nodes are kept: instance
    data, OWL-S descriptions and literals do not change which classes are
    superclasses, and leaving them out keeps large worlds fast. Every class in
    `classes` is declared an owl:Class, because owlready2 treats an undeclared
    URI as a plain entity and would not follow its subClassOf.
    """
    lines = [f"{s.n3()} {p.n3()} {o.n3()} ." for s, p, o in graph if _is_schema(p, o)]
    lines += [f"<{c}> {RDF.type.n3()} {OWL.Class.n3()} ." for c in sorted(classes)]
    return ("\n".join(lines) + "\n").encode("utf-8")


def _is_schema(pred: Node, obj: Node) -> bool:
    """A language-level axiom (subClassOf, equivalentClass, list cells, declarations...)."""
    if pred == OWL.imports or isinstance(obj, Literal):
        return False
    if not str(pred).startswith(_BUILTIN_NAMESPACES):
        return False
    return pred != RDF.type or str(obj).startswith(_BUILTIN_NAMESPACES)


def _load(world: owlready2.World, data: bytes) -> None:
    """Parse N-Triples `data` into `world` as one scratch ontology."""
    onto = world.get_ontology(_SCRATCH_IRI)
    try:
        onto.load(fileobj=io.BytesIO(data), format="ntriples")
    except owlready2.OwlReadyError as err:
        raise InputError("class reasoning", f"owlready2 could not read the triples: {err}",
                         hint="check the ontology files for malformed OWL") from err


def _ancestors(world: owlready2.World, uri: str) -> frozenset[str]:
    """Named superclasses of the class `uri`: a breadth-first walk over told parents."""
    start = world[uri]
    if not isinstance(start, owlready2.ThingClass):
        return frozenset()  # used as a type but never defined: a plain type
    seen, todo = {start}, [start]
    while todo:
        for parent in _parents(todo.pop()):
            if parent not in seen:
                seen.add(parent)
                todo.append(parent)
    found = {c.iri for c in seen} - {uri, str(OWL.Thing)}
    return frozenset(found)


def _parents(cls: owlready2.ThingClass) -> list[owlready2.ThingClass]:
    """Direct named parents: subClassOf, equivalentClass, and named conjuncts of either."""
    parents: list[owlready2.ThingClass] = []
    for expr in list(cls.is_a) + list(cls.equivalent_to.indirect()):
        # A subclass (or equivalent) of "B and R" is a subclass of B.
        operands = expr.Classes if isinstance(expr, owlready2.And) else [expr]
        parents.extend(o for o in operands if isinstance(o, owlready2.ThingClass))
    return parents


@contextmanager
def _owlready_prints() -> Iterator[None]:
    """Turn what owlready2 prints (warnings, some on stdout) into one log line: stdout stays clean."""
    buffer = io.StringIO()
    with redirect_stdout(buffer), redirect_stderr(buffer):
        yield
    text = " ".join(buffer.getvalue().split())
    if text:
        log.warning("class reasoning: %s", text.replace("* Owlready2 * ", ""))


@contextmanager
def _no_network() -> Iterator[None]:
    """Make any urlopen call inside the block fail loudly instead of fetching."""
    original = urllib.request.urlopen

    def refuse(url: Any, *args: Any, **kwargs: Any) -> Any:
        target = getattr(url, "full_url", url)
        raise ModelError(str(target), "owlready2 tried to fetch an ontology over the network",
                         hint="pass the ontology file on the command line")

    urllib.request.urlopen = refuse  # type: ignore[assignment]
    try:
        yield
    finally:
        urllib.request.urlopen = original  # type: ignore[assignment]

