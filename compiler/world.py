"""Build the `World` (robots, hardware, locations, things, ground facts) from RDF triples.

Individuals are the subjects typed by a domain class: any class outside the
RDF/RDFS/OWL/XSD languages and outside the OWL-S, SWRL and expression
vocabularies (OWL-S Inputs, Performs, SWRL variables... are program parts, not
objects of the world). Their types are the asserted classes plus every
superclass from `compiler.classes.superclass_closure`.

Facts are ground atoms over individuals: one unary atom per type of each
individual (including op:Robot, op:Hardware, op:Location, so conditions may
test them), one binary atom per object-property assertion between two
individuals, and one per datatype-property assertion on an individual; each
property assertion also holds for the property's super-properties. op:x, op:y,
op:z, op:speed and op:tickSeconds live in fields, not facts.
"""

from __future__ import annotations

import itertools
import logging
import math
import re
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS, XSD
from rdflib.term import Node

from compiler import model as m
from compiler.classes import superclass_closure
from compiler.errors import ModelError
from compiler.limits import MAX_TICKS

log = logging.getLogger(__name__)

OP = "http://owlsplan.org/vocab#"

LANGUAGE_NAMESPACES = (str(RDF), str(RDFS), str(OWL), str(XSD))
"""Namespaces of the RDF/OWL languages themselves: never domain classes or properties."""

PROGRAM_NAMESPACES = (
    "http://www.daml.org/services/owl-s/",  # OWL-S 1.0/1.1/1.2, incl. generic/Expression.owl
    "http://www.w3.org/2003/11/swrl",  # swrl# and swrlb#
    "http://www.isi.edu/~pan/damltime/",  # time ontology imported by OWL-S
    "http://www.daml.org/2001/03/daml+oil",
    "urn:owlsplan:",
)
"""Namespaces of process-model vocabularies: their instances are not world individuals."""

FIELD_PROPERTIES = frozenset(OP + p for p in ("x", "y", "z", "speed", "tickSeconds"))
HARDWARE_PROPERTY = OP + "hasHardware"
AT = OP + "at"
DEFAULT_TICK = 0.1


# ------------------------------------------------------------------ names --
def pddl_safe(local: str) -> str:
    """Turn a local name into a PDDL identifier: letters, digits, _; starts with a letter."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", local).strip("_")
    if not name:
        return "x"
    return name if name[0].isalpha() else "x" + name


def local_name(uri: str) -> str:
    """The part of `uri` after its last '#', '/' or ':'."""
    return re.split(r"[#/:]", uri.rstrip("#/"))[-1]


class NameTable:
    """Hand out unique PDDL-safe names; PDDL is case-insensitive, so 'A' and 'a' collide."""

    def __init__(self, taken: Iterable[str] = ()) -> None:
        self._taken = {n.lower() for n in taken}

    def unique(self, local: str) -> str:
        """A fresh name from `local`, with a numeric suffix when it is already taken."""
        base = pddl_safe(local)
        name, n = base, 1
        while name.lower() in self._taken:
            n += 1
            name = f"{base}_{n}"
        self._taken.add(name.lower())
        return name


# ----------------------------------------------------------- the reading --
@dataclass
class _Reading:
    """What one pass over the graph found, before the World is assembled."""

    graph: Graph
    closure: dict[str, frozenset[str]]
    types: dict[Node, frozenset[str]] = field(default_factory=dict)
    names: dict[Node, str] = field(default_factory=dict)
    super_props: dict[str, frozenset[str]] = field(default_factory=dict)

    def uri(self, node: Node) -> str:
        """The URI used in the model; a blank node gets a skolem IRI (unique within one run)."""
        return str(node.skolemize()) if isinstance(node, BNode) else str(node)


def build_world(graph: Graph) -> m.World:
    """Read robots, hardware, locations, things and ground facts from `graph`."""
    reading = _Reading(graph, superclass_closure(graph))
    # sorted, so names, objects and written files do not depend on hash order
    reading.types = dict(sorted(_individual_types(graph, reading.closure).items(), key=lambda kv: str(kv[0])))
    reading.super_props = _property_closure(graph)
    _assign_names(reading)
    world = m.World(superclasses=reading.closure, tick=_tick(graph))
    world.locations = {reading.uri(n): _location(reading, n) for n in _locations(reading)}
    world.robots = _robots(reading, world.locations)
    _check_travel_span(world)
    mounted = {h.uri for r in world.robots.values() for h in r.hardware}
    for node in reading.types:
        uri = reading.uri(node)
        if uri not in world.robots and uri not in world.locations and uri not in mounted:
            world.things[uri] = _thing(reading, node, world.locations)
    world.facts = set(_facts(reading))
    world.robots = dict(sorted(world.robots.items()))
    world.locations = dict(sorted(world.locations.items()))
    world.things = dict(sorted(world.things.items()))
    log.info("world: %d robots (%d hardware), %d locations, %d things, %d facts",
             len(world.robots), len(mounted), len(world.locations), len(world.things),
             len(world.facts))
    return world


def _check_travel_span(world: m.World) -> None:
    """The longest drive of the slowest robot must count in ticks (1e308 m coordinates would overflow)."""
    if not world.robots or len(world.locations) < 2:
        return
    points = [loc.coords + (0.0,) * (3 - len(loc.coords)) for loc in world.locations.values()]
    axes = list(zip(*points, strict=True))
    span = math.dist(tuple(map(min, axes)), tuple(map(max, axes)))  # the box's diagonal: >= any drive
    slowest = min(world.robots.values(), key=lambda r: (r.speed, r.uri))
    if span / slowest.speed / world.tick > MAX_TICKS:  # rare: find the true longest drive
        span = max(math.dist(a, b) for a, b in itertools.combinations(points, 2))
    ticks = span / slowest.speed / world.tick
    if not ticks <= MAX_TICKS:  # also catches inf and nan
        raise ModelError(slowest.uri, f"driving {span:.3g} m between locations at {slowest.speed:g} m/s "
                                      f"takes {ticks:.3g} ticks, over {MAX_TICKS}",
                         hint="bring the locations closer or use a longer op:tickSeconds")


def _is_language(uri: str) -> bool:
    return uri.startswith(LANGUAGE_NAMESPACES)


def _is_program(uri: str) -> bool:
    return uri.startswith(PROGRAM_NAMESPACES)


def _individual_types(graph: Graph, closure: dict[str, frozenset[str]]) -> dict[Node, frozenset[str]]:
    """Types (asserted plus superclasses) of every subject that is a world individual."""
    asserted: dict[Node, set[str]] = {}
    for s, cls in graph.subject_objects(RDF.type):
        if isinstance(cls, URIRef) and isinstance(s, (URIRef, BNode)):
            asserted.setdefault(s, set()).add(str(cls))
    found: dict[Node, frozenset[str]] = {}
    for node, classes in asserted.items():
        full = set(classes).union(*(closure.get(c, frozenset()) for c in classes))
        domain = {c for c in full if not _is_language(c)}
        if domain and not any(_is_program(c) for c in domain):
            found[node] = frozenset(domain)
    return found


def _property_closure(graph: Graph) -> dict[str, frozenset[str]]:
    """Map each property URI to itself and all its super-properties (rdfs:subPropertyOf*)."""
    props = {str(p) for _, p, _ in graph} | {
        str(x) for s, o in graph.subject_objects(RDFS.subPropertyOf) for x in (s, o)
    }
    return {
        p: frozenset(str(x) for x in graph.transitive_objects(URIRef(p), RDFS.subPropertyOf))
        for p in props
    }


def _sub_properties(reading: _Reading, prop: str) -> list[URIRef]:
    """`prop` and every property whose super-properties include it."""
    return [URIRef(p) for p, sups in reading.super_props.items() if prop in sups]


def _assign_names(reading: _Reading) -> None:
    """Give every individual a unique PDDL-safe name; URIs sorted so names are stable.

    Names nobody else wants are handed out first, so that a literal `kitchen_2`
    keeps its name and the second `kitchen` becomes `kitchen_3`.
    """
    nodes = sorted(reading.types, key=lambda n: (isinstance(n, BNode), str(n)))
    bases = {n: pddl_safe(_name_base(reading, n)) for n in nodes}
    wanted = Counter(b.lower() for b in bases.values())
    table = NameTable()
    for node in sorted(nodes, key=lambda n: wanted[bases[n].lower()] > 1):  # stable sort
        reading.names[node] = table.unique(bases[node])


def _name_base(reading: _Reading, node: Node) -> str:
    """Local name of a URI; for a blank node, the local name of its first asserted class."""
    if isinstance(node, URIRef):
        return local_name(str(node))
    classes = sorted(str(c) for c in reading.graph.objects(node, RDF.type))
    return local_name(classes[0]).lower() if classes else "anon"


# --------------------------------------------------------------- literals --
_INTEGER_TYPES = {str(XSD[t]) for t in (
    "integer", "int", "long", "short", "byte", "nonNegativeInteger", "positiveInteger",
    "nonPositiveInteger", "negativeInteger", "unsignedInt", "unsignedLong", "unsignedShort",
    "unsignedByte")}
_REAL_TYPES = {str(XSD[t]) for t in ("decimal", "float", "double")}


def literal_value(lit: Literal, subject: str) -> m.Const:
    """Turn an RDF literal into a Const: ints and floats for numbers, the datatype kept."""
    datatype = str(lit.datatype) if lit.datatype else str(XSD.string)
    text = str(lit)
    try:
        if datatype in _INTEGER_TYPES:
            return m.Const(int(text), datatype)
        if datatype in _REAL_TYPES:
            return m.Const(float(text), datatype)
    except ValueError as err:
        raise ModelError(subject, f"literal {text!r} is not a valid {local_name(datatype)}",
                         hint="fix the value or its datatype") from err
    if datatype == str(XSD.boolean):
        return m.Const(text.strip() in ("true", "1"), datatype)
    return m.Const(text, datatype)


def _number(reading: _Reading, node: Node, prop: str) -> float | None:
    """The single numeric value of `prop` on `node`, or None when absent."""
    values = list(reading.graph.objects(node, URIRef(prop)))
    if not values:
        return None
    subject = reading.uri(node)
    if len(values) > 1:
        raise ModelError(subject, f"has {len(values)} values for {local_name(prop)}",
                         hint="state it once")
    value = values[0]
    if not isinstance(value, Literal):
        raise ModelError(subject, f"{local_name(prop)} is not a number", hint="use a literal")
    try:
        return float(str(value))
    except ValueError as err:
        raise ModelError(subject, f"{local_name(prop)} {str(value)!r} is not a number",
                         hint="use a decimal literal") from err


def _tick(graph: Graph) -> float:
    """Seconds per tick from op:tickSeconds on any subject (default 0.1)."""
    values = {(s, float(str(o))) for s, o in graph.subject_objects(URIRef(OP + "tickSeconds"))
              if isinstance(o, Literal) and _is_float(str(o))}
    stated = {v for _, v in values}
    if not stated:
        return DEFAULT_TICK
    subject = str(sorted(values)[0][0])
    if len(stated) > 1:
        raise ModelError(subject, f"conflicting op:tickSeconds values {sorted(stated)}",
                         hint="state one tick length")
    tick = stated.pop()
    if not math.isfinite(tick) or tick <= 0:
        raise ModelError(subject, f"op:tickSeconds {tick} must be a positive number")
    return tick


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# -------------------------------------------------------------- locations --
def _locations(reading: _Reading) -> list[Node]:
    """Individuals typed op:Location (or a subclass), robots excluded."""
    return [n for n, t in reading.types.items()
            if m.LOCATION_CLASS in t and m.ROBOT_CLASS not in t]


def _location(reading: _Reading, node: Node) -> m.Location:
    """A Location with 2-D (op:x, op:y) or 3-D (plus op:z) coordinates."""
    uri = reading.uri(node)
    x, y, z = (_number(reading, node, OP + axis) for axis in "xyz")
    if x is None or y is None:
        raise ModelError(uri, "location has no coordinates",
                         hint="give it op:x and op:y (and optionally op:z) in metres")
    coords = (x, y) if z is None else (x, y, z)
    if not all(math.isfinite(c) for c in coords):
        raise ModelError(uri, f"location coordinates {coords} are not finite numbers",
                         hint="use finite decimal values for op:x/op:y/op:z")
    return m.Location(uri, reading.names[node], reading.types[node], coords)


def _place(reading: _Reading, node: Node, locations: dict[str, m.Location]) -> str | None:
    """The Location URI that op:at gives for `node`, checked against the known locations."""
    uri = reading.uri(node)
    places = [reading.uri(o) for o in reading.graph.objects(node, URIRef(AT))]
    if not places:
        return None
    if len(places) > 1:
        raise ModelError(uri, f"is at {len(places)} places {sorted(places)}",
                         hint="give one op:at at the start")
    if places[0] not in locations:
        raise ModelError(uri, f"op:at points at {places[0]}, which is not a known location",
                         hint="type it op:Location and give it op:x and op:y")
    return places[0]


# ----------------------------------------------------------------- robots --
def _robots(reading: _Reading, locations: dict[str, m.Location]) -> dict[str, m.Robot]:
    """Every individual typed op:Robot, with its hardware, location and speed."""
    robots: dict[str, m.Robot] = {}
    owner: dict[str, str] = {}
    for node, types in sorted(reading.types.items(), key=lambda kv: str(kv[0])):
        if m.ROBOT_CLASS not in types:
            continue
        robot = _robot(reading, node, locations)
        for hw in robot.hardware:
            if hw.uri in owner:
                raise ModelError(hw.uri, f"hardware is mounted on both {owner[hw.uri]} "
                                 f"and {robot.uri}", hint="give each robot its own item")
            owner[hw.uri] = robot.uri
        robots[robot.uri] = robot
    return robots


def _robot(reading: _Reading, node: Node, locations: dict[str, m.Location]) -> m.Robot:
    """One Robot: op:at, op:speed (m/s, default 1.0) and mounted hardware."""
    uri = reading.uri(node)
    speed = _number(reading, node, OP + "speed")
    speed = 1.0 if speed is None else speed
    if not math.isfinite(speed) or speed <= 0:
        raise ModelError(uri, f"robot speed {speed} must be a positive number of m/s",
                         hint="set op:speed to e.g. 0.5")
    hardware = tuple(sorted(_hardware(reading, node), key=lambda h: h.uri))
    return m.Robot(uri, reading.names[node], reading.types[node],
                   _place(reading, node, locations), speed, hardware)


def _hardware(reading: _Reading, robot: Node) -> Iterator[m.Hardware]:
    """Objects of op:hasHardware or any sub-property, typed with the property's range too."""
    seen: set[Node] = set()
    for prop in _sub_properties(reading, HARDWARE_PROPERTY):
        ranges = {str(r) for r in reading.graph.objects(prop, RDFS.range)}
        for item in reading.graph.objects(robot, prop):
            if item in seen or isinstance(item, Literal):
                continue
            seen.add(item)
            _check_hardware_item(reading, robot, item)
            types = _hardware_types(reading, item, ranges)
            reading.types[item] = types  # untyped items become individuals too
            if item not in reading.names:
                reading.names[item] = _late_name(reading, item)
            yield m.Hardware(reading.uri(item), reading.names[item], types)


def _check_hardware_item(reading: _Reading, robot: Node, item: Node) -> None:
    """A mounted item is an individual of its own: not a class, a robot or a location."""
    types = reading.types.get(item, frozenset())
    kind = ("a class" if str(item) in reading.closure or str(item).startswith(OP) else
            "a robot" if m.ROBOT_CLASS in types else "a location" if m.LOCATION_CLASS in types else "")
    if kind:
        raise ModelError(reading.uri(robot), f"mounts {str(item)}, which is {kind}, as hardware",
                         hint="mount hardware individuals, e.g. :AMIGO_arm a op:Arm")


def _hardware_types(reading: _Reading, item: Node, ranges: set[str]) -> frozenset[str]:
    """Asserted types of a hardware item plus op:Hardware and the property range, closed."""
    classes = reading.types.get(item, frozenset()) | ranges | {m.HARDWARE_CLASS}
    full = set(classes).union(*(reading.closure.get(c, frozenset()) for c in classes))
    return frozenset(c for c in full if not _is_language(c))


def _late_name(reading: _Reading, node: Node) -> str:
    """A unique name for an individual discovered after naming (untyped hardware)."""
    table = NameTable(reading.names.values())
    return table.unique(_name_base(reading, node))


# ----------------------------------------------------------------- things --
def _thing(reading: _Reading, node: Node, locations: dict[str, m.Location]) -> m.Thing:
    """Any other individual, with its op:at location if it has one."""
    return m.Thing(reading.uri(node), reading.names[node], reading.types[node],
                   _place(reading, node, locations))


# ------------------------------------------------------------------ facts --
def _facts(reading: _Reading) -> Iterator[m.Atom]:
    """Class memberships and property assertions of individuals as ground atoms."""
    annotations = {str(p) for p in reading.graph.subjects(RDF.type, OWL.AnnotationProperty)}
    for node, types in reading.types.items():
        uri = reading.uri(node)
        subject = m.Const(uri)
        for cls in types:
            yield m.Atom(cls, (subject,))
        for prop, obj in reading.graph.predicate_objects(node):
            p = str(prop)
            if _is_language(p) or _is_program(p) or p in FIELD_PROPERTIES or p in annotations:
                continue
            value = _fact_value(reading, obj, uri)
            if value is None:
                continue
            for sup in reading.super_props.get(p, frozenset({p})):
                yield m.Atom(sup, (subject, value))


def _fact_value(reading: _Reading, obj: Node, subject: str) -> m.Const | None:
    """The Const for an object: an individual, a literal, or None (not part of the world)."""
    if isinstance(obj, Literal):
        return literal_value(obj, subject)
    if obj in reading.types:
        return m.Const(reading.uri(obj))
    return None
