"""Turtle-building helpers shared by the instance families (compiler/gen_*.py).

Every node gets a name in the family's namespace: blank nodes would get new
ids on every run, and a family must give the same bytes for the same seed.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from pathlib import Path

from rdflib import OWL, RDF, RDFS, Graph, Literal, Namespace, URIRef

log = logging.getLogger(__name__)

OP = Namespace("http://owlsplan.org/vocab#")
PROCESS = Namespace("http://www.daml.org/services/owl-s/1.2/Process.owl#")
LIST = Namespace("http://www.daml.org/services/owl-s/1.2/generic/ObjectList.owl#")
EXPR = Namespace("http://www.daml.org/services/owl-s/1.2/generic/Expression.owl#")


def new_graph(ns: Namespace, ontology: str, comment: str) -> Graph:
    """An empty graph with the usual prefixes and an owl:Ontology header."""
    g = Graph()
    for prefix, space in (("", ns), ("op", OP), ("process", PROCESS), ("list", LIST), ("expr", EXPR)):
        g.bind(prefix, space)
    g.add((URIRef(ontology), RDF.type, OWL.Ontology))
    g.add((URIRef(ontology), RDFS.comment, Literal(comment)))
    return g


def add_list(g: Graph, ns: Namespace, owner: str, kind: URIRef, members: list[URIRef]) -> URIRef:
    """An OWL-S object list with named cells (no blank nodes, so output is stable)."""
    head: URIRef = LIST.nil
    for i in range(len(members), 0, -1):
        cell = ns[f"{owner}_list_{i}"]
        g.add((cell, RDF.type, kind))
        g.add((cell, LIST.first, members[i - 1]))
        g.add((cell, LIST.rest, head))
        head = cell
    return head


def add_construct(g: Graph, ns: Namespace, name: str, cls: str, members: list[URIRef]) -> URIRef:
    """A list construct (Sequence uses a list, the others a bag)."""
    kind = PROCESS.ControlConstructList if cls == "Sequence" else PROCESS.ControlConstructBag
    node = ns[name]
    g.add((node, RDF.type, PROCESS[cls]))
    g.add((node, PROCESS.components, add_list(g, ns, name, kind, members)))
    return node


def add_perform(g: Graph, ns: Namespace, name: str, process: str,
                data: Iterable[tuple[str, str]] = ()) -> URIRef:
    """Perform `process`, binding inputs to individuals (valueData) by local name."""
    node = ns[name]
    g.add((node, RDF.type, PROCESS.Perform))
    g.add((node, PROCESS.process, ns[process]))
    for param, value in data:
        binding = ns[f"{name}_{param}"]
        g.add((binding, RDF.type, PROCESS.InputBinding))
        g.add((binding, PROCESS.toParam, ns[f"{process}_{param}"]))
        g.add((binding, PROCESS.valueData, ns[value]))
        g.add((node, PROCESS.hasDataFrom, binding))
    return node


def add_composite(g: Graph, ns: Namespace, name: str, comment: str, body: URIRef) -> URIRef:
    """A composite process `name` whose body is `body`."""
    node = ns[name]
    g.add((node, RDF.type, PROCESS.CompositeProcess))
    g.add((node, RDFS.comment, Literal(comment)))
    g.add((node, PROCESS.composedOf, body))
    return node


def write_turtle(graph: Graph, path: Path) -> Path:
    """Serialise `graph` as Turtle into `path` (creating the folder); return the path."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(graph.serialize(format="turtle", encoding="utf-8"))
    log.info("wrote %s (%d triples)", path, len(graph))
    return path
