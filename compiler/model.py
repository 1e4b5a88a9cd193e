"""The intermediate model: OWL-S meaning without RDF.

The loader produces a `ProcessModel`; the encodings, the validator and the
runtime consume it. Everything here is a plain, mostly frozen dataclass so
that it can be compared, hashed and printed. Identifiers are URIs (strings);
`name` fields are unique, PDDL-safe local names chosen by the loader.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from enum import Enum
from typing import TypeVar

FINISHED = "urn:owlsplan:finished"
"""Predicate of the implicit `finished(process, args...)` effect."""

XSD = "http://www.w3.org/2001/XMLSchema#"


# --------------------------------------------------------------- terms ----
@dataclass(frozen=True)
class Var:
    """A program variable: a process parameter or a Perform's argument."""

    id: str
    type: str  # class URI or xsd datatype URI

    def __str__(self) -> str:
        return "?" + self.id.rsplit("#", 1)[-1].rsplit("/", 1)[-1]


@dataclass(frozen=True)
class Const:
    """An individual (URI string) or a data literal."""

    value: str | int | float | bool
    datatype: str | None = None  # None: an individual URI

    @property
    def is_individual(self) -> bool:
        return self.datatype is None

    def __str__(self) -> str:
        v = str(self.value)
        return v.rsplit("#", 1)[-1] if self.is_individual else repr(self.value)


Term = Var | Const


# ----------------------------------------------------------- conditions ---
@dataclass(frozen=True)
class Atom:
    """`predicate(args)`: a class (unary), a property (binary) or FINISHED.

    For FINISHED the first argument is a Const holding the process URI and
    the rest are that process's inputs; with only the process given, the atom
    means "some execution of the process finished".
    """

    predicate: str
    args: tuple[Term, ...]


@dataclass(frozen=True)
class Compare:
    """A comparison builtin or same/different-individual atom."""

    op: str  # one of COMPARE_OPS
    left: Term
    right: Term

    def __post_init__(self) -> None:
        if self.op not in COMPARE_OPS:
            raise ValueError(f"unknown comparison {self.op!r}")


COMPARE_OPS = ("=", "!=", "<", "<=", ">", ">=")


@dataclass(frozen=True)
class Not:
    arg: Condition


@dataclass(frozen=True)
class And:
    args: tuple[Condition, ...]


@dataclass(frozen=True)
class Or:
    args: tuple[Condition, ...]


Condition = Atom | Compare | Not | And | Or
TRUE = And(())


def map_terms(c: Condition, f: Callable[[Term], Term]) -> Condition:
    """The same condition with every argument term replaced by `f(term)`."""
    if isinstance(c, Atom):
        return Atom(c.predicate, tuple(f(a) for a in c.args))
    if isinstance(c, Compare):
        return Compare(c.op, f(c.left), f(c.right))
    if isinstance(c, Not):
        return Not(map_terms(c.arg, f))
    return type(c)(tuple(map_terms(a, f) for a in c.args))


def conjuncts(c: Condition) -> list[Condition]:
    """The parts of a (nested) conjunction; any other condition is its own one part."""
    return [x for arg in c.args for x in conjuncts(arg)] if isinstance(c, And) else [c]


def atoms(c: Condition) -> Iterator[Atom]:
    """Every atom of a condition, negated ones included (comparisons have none)."""
    if isinstance(c, Atom):
        yield c
    elif isinstance(c, Not):
        yield from atoms(c.arg)
    elif isinstance(c, (And, Or)):
        for arg in c.args:
            yield from atoms(arg)


@dataclass(frozen=True)
class Effect:
    """Make `atom` true (positive) or false."""

    atom: Atom
    positive: bool = True


@dataclass(frozen=True)
class Result:
    """One OWL-S Result: effects that happen when `condition` holds."""

    condition: Condition = TRUE
    effects: tuple[Effect, ...] = ()
    outputs: tuple[tuple[str, Term], ...] = ()  # withOutput: param URI -> value


# ----------------------------------------------------------- processes ----
class Role(Enum):
    INPUT = "input"
    OUTPUT = "output"
    LOCAL = "local"


@dataclass(frozen=True)
class Parameter:
    uri: str
    name: str
    type: str
    role: Role

    @property
    def is_data(self) -> bool:
        """Typed by an xsd datatype: a value, not an object of the world."""
        return self.type.startswith(XSD)

    @property
    def var(self) -> Var:
        return Var(self.uri, self.type)


@dataclass(frozen=True)
class Duration:
    """Fixed ticks, plus travel time to the `travel_to` input if given."""

    ticks: int = 0
    travel_to: str | None = None  # URI of the target-location input

    def __post_init__(self) -> None:
        if self.ticks < 0:
            raise ValueError(f"negative duration {self.ticks}")


@dataclass(frozen=True)
class Process:
    """Common part of atomic and composite processes."""

    uri: str
    name: str
    parameters: tuple[Parameter, ...]
    preconditions: Condition = TRUE
    results: tuple[Result, ...] = ()

    def params(self, role: Role) -> tuple[Parameter, ...]:
        return tuple(p for p in self.parameters if p.role is role)

    @property
    def inputs(self) -> tuple[Parameter, ...]:
        return self.params(Role.INPUT)

    @property
    def outputs(self) -> tuple[Parameter, ...]:
        return self.params(Role.OUTPUT)

    def parameter(self, uri: str) -> Parameter:
        for p in self.parameters:
            if p.uri == uri:
                return p
        raise KeyError(uri)


@dataclass(frozen=True)
class AtomicProcess(Process):
    agent: str | None = None  # URI of the input that is the acting robot
    requires: tuple[str, ...] = ()  # hardware class URIs (capabilities)
    duration: Duration = Duration()
    skill: str | None = None
    assumed: tuple[tuple[str, Term], ...] = ()  # output URI -> planned value

    @property
    def finished_effect(self) -> Effect:
        args = (Const(self.uri),) + tuple(p.var for p in self.inputs)
        return Effect(Atom(FINISHED, args))


@dataclass(frozen=True)
class CompositeProcess(Process):
    body: Construct | None = None


V = TypeVar("V")


def drive_target(process: Process | None, args: Iterable[tuple[str, V]]) -> V | None:
    """What `args` (parameter URI, value or term pairs: a step's or a Perform's) give the input a
    process drives its robot to; None if it drives nowhere or leaves that input out."""
    to = process.duration.travel_to if isinstance(process, AtomicProcess) else None
    return next((v for uri, v in args if uri == to), None) if to else None


# ---------------------------------------------------- control constructs --
@dataclass(frozen=True)
class Construct:
    uri: str


@dataclass(frozen=True)
class Perform(Construct):
    """Run `process` with every parameter bound to a term.

    `args` covers all inputs and outputs of the performed process: a Var of
    the enclosing composite (shared across steps), a fresh Var for an unbound
    input or an output, or a Const from valueData.
    """

    process: str = ""
    args: tuple[tuple[str, Term], ...] = ()

    def arg(self, param_uri: str) -> Term:
        for uri, term in self.args:
            if uri == param_uri:
                return term
        raise KeyError(param_uri)


@dataclass(frozen=True)
class Sequence(Construct):
    children: tuple[Construct, ...] = ()


@dataclass(frozen=True)
class Split(Construct):
    children: tuple[Construct, ...] = ()


@dataclass(frozen=True)
class SplitJoin(Construct):
    children: tuple[Construct, ...] = ()


@dataclass(frozen=True)
class Choice(Construct):
    children: tuple[Construct, ...] = ()


@dataclass(frozen=True)
class AnyOrder(Construct):
    children: tuple[Construct, ...] = ()


@dataclass(frozen=True)
class IfThenElse(Construct):
    condition: Condition = TRUE
    then: Construct | None = None
    orelse: Construct | None = None


@dataclass(frozen=True)
class RepeatWhile(Construct):
    condition: Condition = TRUE
    body: Construct | None = None


@dataclass(frozen=True)
class RepeatUntil(Construct):
    condition: Condition = TRUE
    body: Construct | None = None


LIST_CONSTRUCTS = (Sequence, Split, SplitJoin, Choice, AnyOrder)


def children(c: Construct) -> tuple[Construct, ...]:
    """Direct sub-constructs in document order."""
    if isinstance(c, LIST_CONSTRUCTS):
        return c.children
    if isinstance(c, IfThenElse):
        return tuple(x for x in (c.then, c.orelse) if x is not None)
    if isinstance(c, (RepeatWhile, RepeatUntil)):
        return (c.body,) if c.body is not None else ()
    return ()


def walk(c: Construct) -> Iterator[Construct]:
    """All constructs of a tree, pre-order."""
    yield c
    for child in children(c):
        yield from walk(child)


# ---------------------------------------------------------------- world ---
@dataclass(frozen=True)
class Individual:
    uri: str
    name: str
    types: frozenset[str]  # asserted classes and all their superclasses


@dataclass(frozen=True)
class Hardware(Individual):
    """An actuator or sensor mounted on a robot; one action at a time."""


@dataclass(frozen=True)
class Location(Individual):
    coords: tuple[float, ...] = ()


@dataclass(frozen=True)
class Robot(Individual):
    location: str | None = None  # Location URI
    speed: float = 1.0  # metres per second
    hardware: tuple[Hardware, ...] = ()

    def has_capability(self, cls: str) -> bool:
        return any(cls in h.types for h in self.hardware)


@dataclass(frozen=True)
class Thing(Individual):
    """Any other individual: cans, guests, data values."""

    location: str | None = None


@dataclass
class World:
    """Robots, hardware, locations and other individuals, plus ground facts."""

    robots: dict[str, Robot] = field(default_factory=dict)
    locations: dict[str, Location] = field(default_factory=dict)
    things: dict[str, Thing] = field(default_factory=dict)
    facts: set[Atom] = field(default_factory=set)  # ground atoms (Const args)
    superclasses: dict[str, frozenset[str]] = field(default_factory=dict)
    tick: float = 0.1  # seconds per tick

    def individuals(self) -> Iterator[Individual]:
        yield from self.robots.values()
        for r in self.robots.values():
            yield from r.hardware
        yield from self.locations.values()
        yield from self.things.values()

    def individual(self, uri: str) -> Individual:
        """The individual named `uri`, looked up by key (the interpreter asks millions of times).

        In the order `individuals` yields them: robots, hardware, locations, things.
        """
        robot = self.robots.get(uri)
        if robot is not None and robot.uri == uri:
            return robot
        for r in self.robots.values():
            for hw in r.hardware:
                if hw.uri == uri:
                    return hw
        for table in (self.locations, self.things):
            ind = table.get(uri)
            if ind is not None and ind.uri == uri:
                return ind
        for ind in self.individuals():  # a table keyed otherwise than by URI
            if ind.uri == uri:
                return ind
        raise KeyError(uri)

    def instances(self, cls: str) -> list[Individual]:
        return [i for i in self.individuals() if cls in i.types]

    def is_subclass(self, sub: str, sup: str) -> bool:
        return sub == sup or sup in self.superclasses.get(sub, frozenset())

    def travel_ticks(self, robot: str, origin: str, target: str) -> int:
        """Ticks `robot` needs to drive from location `origin` to `target` (straight line)."""
        a, b = self.locations[origin].coords, self.locations[target].coords
        dist = math.dist(a + (0.0,) * (len(b) - len(a)), b + (0.0,) * (len(a) - len(b)))
        return math.ceil(round(dist / self.robots[robot].speed / self.tick, 6))


# ---------------------------------------------------------------- model ---
ROBOT_CLASS = "http://owlsplan.org/vocab#Robot"
LOCATION_CLASS = "http://owlsplan.org/vocab#Location"
HARDWARE_CLASS = "http://owlsplan.org/vocab#Hardware"


@dataclass
class ProcessModel:
    """Everything the loader found: processes, world, and where they came from."""

    processes: dict[str, AtomicProcess | CompositeProcess] = field(default_factory=dict)
    world: World = field(default_factory=World)
    sources: list[str] = field(default_factory=list)
    owls_version: str = "1.2"

    def process(self, uri: str) -> AtomicProcess | CompositeProcess:
        return self.processes[uri]

    @property
    def atomic(self) -> list[AtomicProcess]:
        return [p for p in self.processes.values() if isinstance(p, AtomicProcess)]

    @property
    def composite(self) -> list[CompositeProcess]:
        return [p for p in self.processes.values() if isinstance(p, CompositeProcess)]

    def top_level(self) -> list[CompositeProcess]:
        """Composites performed by no other composite: the goal candidates."""
        performed = {
            c.process
            for p in self.composite
            if p.body is not None
            for c in walk(p.body)
            if isinstance(c, Perform)
        }
        return [p for p in self.composite if p.uri not in performed]


@dataclass(frozen=True)
class Goal:
    """What to plan for: a composite (or atomic) process and bound inputs."""

    process: str
    inputs: tuple[tuple[str, Term], ...] = ()
