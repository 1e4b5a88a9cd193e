"""Turtle-building helpers shared by the instance families (compiler/gen_*.py).

Every node gets a name in the family's namespace: blank nodes would get new
ids on every run, and a family must give the same bytes for the same seed.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from decimal import Decimal
from pathlib import Path

from rdflib import OWL, RDF, RDFS, Graph, Literal, Namespace, URIRef

log = logging.getLogger(__name__)

OP = Namespace("http://owlsplan.org/vocab#")
PROCESS = Namespace("http://www.daml.org/services/owl-s/1.2/Process.owl#")
LIST = Namespace("http://www.daml.org/services/owl-s/1.2/generic/ObjectList.owl#")
EXPR = Namespace("http://www.daml.org/services/owl-s/1.2/generic/Expression.owl#")
SENSOR_CLASSES = frozenset({"Kinect", "Laser", "Camera", "DepthCamera"})  # op classes under op:Sensor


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


def add_class(g: Graph, ns: Namespace, name: str, parent: URIRef, comment: str = "") -> URIRef:
    """An OWL class `name`, a subclass of `parent`."""
    node = ns[name]
    g.add((node, RDF.type, OWL.Class))
    g.add((node, RDFS.subClassOf, parent))
    if comment:
        g.add((node, RDFS.comment, Literal(comment)))
    return node


def add_atomic(g: Graph, ns: Namespace, name: str, inputs: Iterable[tuple[str, URIRef]],
               seconds: Decimal, requires: Iterable[URIRef] = (), travel_to: str | None = None) -> URIRef:
    """An atomic process with typed inputs `name_<param>`, a duration, capabilities and travel."""
    node = ns[name]
    g.add((node, RDF.type, PROCESS.AtomicProcess))
    for param, cls in inputs:
        p = ns[f"{name}_{param}"]
        g.add((p, RDF.type, PROCESS.Input))
        g.add((p, PROCESS.parameterType, cls))
        g.add((node, PROCESS.hasInput, p))
    g.add((node, OP.duration, Literal(seconds)))
    for cls in requires:
        g.add((node, OP.requires, cls))
    if travel_to is not None:
        g.add((node, OP.travelTo, ns[f"{name}_{travel_to}"]))
    return node


def add_pddl_condition(g: Graph, ns: Namespace, name: str, body: str) -> URIRef:
    """A named PDDL-string condition (the form the catalogue uses for loop and branch tests)."""
    node = ns[name]
    g.add((node, RDF.type, EXPR["PDDL-Condition"]))
    g.add((node, EXPR.expressionLanguage, EXPR.PDDL))
    g.add((node, EXPR.expressionBody, Literal(body)))
    return node


def add_robot(g: Graph, ns: Namespace, name: str, at: str, speed: Decimal,
              kit: Iterable[tuple[str, str]]) -> URIRef:
    """A robot at location `at` carrying hardware `kit` of (label, op class) pairs."""
    robot = ns[name]
    g.add((robot, RDF.type, OP.Robot))
    g.add((robot, OP.at, ns[at]))
    g.add((robot, OP.speed, Literal(speed)))
    for label, cls in kit:
        part = ns[f"{name}_{label}"]
        g.add((part, RDF.type, OP[cls]))
        g.add((robot, OP.hasSensor if cls in SENSOR_CLASSES else OP.hasActuator, part))
    return robot


def add_location(g: Graph, ns: Namespace, name: str, cls: URIRef, x: float, y: float) -> URIRef:
    """A location individual of class `cls` at (x, y) metres."""
    node = ns[name]
    g.add((node, RDF.type, cls))
    g.add((node, OP.x, Literal(Decimal(str(x)))))
    g.add((node, OP.y, Literal(Decimal(str(y)))))
    return node


def add_if(g: Graph, ns: Namespace, name: str, condition: URIRef, then: URIRef, orelse: URIRef) -> URIRef:
    """An If-Then-Else construct."""
    node = ns[name]
    g.add((node, RDF.type, PROCESS["If-Then-Else"]))
    g.add((node, PROCESS.ifCondition, condition))
    g.add((node, PROCESS.then, then))
    g.add((node, PROCESS["else"], orelse))
    return node


def add_while(g: Graph, ns: Namespace, name: str, condition: URIRef, body: URIRef) -> URIRef:
    """A Repeat-While construct."""
    node = ns[name]
    g.add((node, RDF.type, PROCESS["Repeat-While"]))
    g.add((node, PROCESS.whileCondition, condition))
    g.add((node, PROCESS.whileProcess, body))
    return node
