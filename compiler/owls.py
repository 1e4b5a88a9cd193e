"""OWL-S 1.1 / 1.2 processes in an rdflib graph -> intermediate-model processes.

OWL-S 1.1 terms are first rewritten to their 1.2 twins (`normalize`), so the
rest of the reader knows one vocabulary and both versions of a model give
equal processes. Control constructs are read through the `CONSTRUCTS`
registry below; conditions and effects by `compiler.expressions`.

Conventions:
- Parameters are sorted by role (inputs, outputs, locals) and then by URI;
  process:hasResultVar variables of a process's results are its locals.
- Constructs and Performs that are blank nodes get a stable id from their
  position: `<composite>/body`, then `/1`, `/2`... for list members,
  `/then`, `/else` for branches and `/body` for loop bodies.
- A SimpleProcess is an alias: Performs of it perform the atomic process it
  is realizedBy (or the composite it expandsTo), and its parameters map to
  the target's parameters of the same local name.
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Callable, Iterator

from rdflib import RDF, RDFS, BNode, Graph, Literal, Namespace, URIRef
from rdflib.term import Node

from compiler import model as m
from compiler.errors import ModelError, UnsupportedError
from compiler.expressions import (
    ExpressionReader,
    Names,
    Scope,
    conjoin,
    const_of,
    inline_swrl_literals,
)
from compiler.limits import MAX_TICKS
from compiler.rdf import OWLS_PREFIX, local_name, read_list
from compiler.world import NameTable

log = logging.getLogger(__name__)

PROCESS = Namespace(OWLS_PREFIX + "1.2/Process.owl#")
OP = Namespace("http://owlsplan.org/vocab#")
SUPPORTED_VERSIONS = ("1.1", "1.2")
MAX_NESTING = 100
"""Deepest construct nesting (and composite Perform chain) accepted: tree walks are recursive."""
_VERSION = re.compile(re.escape(OWLS_PREFIX) + r"([^/#]+)[/#]")

ROLE_PREDICATES = {
    PROCESS.hasInput: m.Role.INPUT,
    PROCESS.hasOutput: m.Role.OUTPUT,
    PROCESS.hasLocal: m.Role.LOCAL,
}
ROLE_CLASSES = {
    PROCESS.Input: m.Role.INPUT,
    PROCESS.Output: m.Role.OUTPUT,
    PROCESS.Local: m.Role.LOCAL,
    PROCESS.ResultVar: m.Role.LOCAL,
}
ROLE_ORDER = {m.Role.INPUT: 0, m.Role.OUTPUT: 1, m.Role.LOCAL: 2}
DEFAULT_AGENT_SECONDS = 10.0
OWL_NS = "http://www.w3.org/2002/07/owl#"
SourceReader = Callable[[Node, str], m.Term]  # (ValueOf node, where) -> term


# ------------------------------------------------------------- versions ----
def normalize(graph: Graph) -> tuple[Graph, str]:
    """Rewrite OWL-S 1.1 terms to 1.2 (in a copy) and inline SWRL XMLLiterals as RDF (in place).

    Also return the OWL-S version(s) found ("1.1", "1.2" or "1.1+1.2"); 1.0 and
    other versions raise UnsupportedError.
    """
    versions: dict[str, str] = {}
    for triple in graph:
        for node in triple:
            match = _VERSION.match(node) if isinstance(node, URIRef) else None
            if match:
                versions.setdefault(match.group(1), str(node))
    for version, example in sorted(versions.items()):
        if version not in SUPPORTED_VERSIONS:
            raise UnsupportedError(example, f"OWL-S version: OWL-S {version}",
                                   hint="use OWL-S 1.1 or 1.2")
    out = _rewrite_11(graph) if "1.1" in versions else graph  # no copy: 1 s per 20k triples
    inline_swrl_literals(out)
    return out, "+".join(sorted(versions)) or "1.2"


def _rewrite_11(graph: Graph) -> Graph:
    """Return a copy of `graph` with every OWL-S 1.1 URI replaced by its 1.2 twin."""
    old, new = OWLS_PREFIX + "1.1/", OWLS_PREFIX + "1.2/"

    def fix(node: Node) -> Node:
        text = str(node)
        return URIRef(new + text[len(old):]) if isinstance(node, URIRef) and text.startswith(old) else node

    out = Graph()
    for s, p, o in graph:
        out.add((fix(s), fix(p), fix(o)))
    return out


# ------------------------------------------------------------- reading -----
def read_processes(graph: Graph, world: m.World) -> dict[str, m.AtomicProcess | m.CompositeProcess]:
    """Read every atomic and composite process (by URI) of a `normalize`d graph."""
    return ProcessReader(graph, world).read()


class ProcessReader:
    """Read the processes of one normalised graph against a world."""

    def __init__(self, graph: Graph, world: m.World):
        self.graph, self.world = graph, world
        self.nodes = _process_nodes(graph)
        self.params: dict[str, tuple[m.Parameter, ...]] = {}
        self.names: dict[str, str] = {}
        self.alias: dict[str, str] = {}  # simple process URI -> realising process URI
        self.param_alias: dict[str, str] = {}  # simple process param -> target param
        self.expressions = ExpressionReader(graph, Names.of(graph, sorted(self.nodes)))
        self._warned: set[str] = set()

    def read(self) -> dict[str, m.AtomicProcess | m.CompositeProcess]:
        """Build atomic and composite processes, then check for loop-free recursion."""
        table = NameTable()
        for uri in sorted(self.nodes):
            self.names[uri] = table.unique(local_name(uri))
            self.params[uri] = self._parameters(uri)
        for uri, kind in sorted(self.nodes.items()):
            if kind == "SimpleProcess":
                self.alias[uri] = self._realisation(uri, [uri])
        for simple, target in self.alias.items():
            self._map_params(simple, target)
        out: dict[str, m.AtomicProcess | m.CompositeProcess] = {}
        for uri, kind in sorted(self.nodes.items()):
            if kind == "AtomicProcess":
                out[uri] = self._atomic(uri)
            elif kind == "CompositeProcess":
                out[uri] = self._composite(uri)
        check_recursion(out)
        check_finished_types(out, self.world)
        return out

    # ----------------------------------------------------------- parameters
    def _parameters(self, uri: str) -> tuple[m.Parameter, ...]:
        """Read inputs, outputs, locals and result variables; give them unique names."""
        found: dict[str, m.Role] = {}
        for param, role in self._param_roles(uri):
            if found.setdefault(str(param), role) is not role:
                raise ModelError(str(param), f"is both {found[str(param)].value} and {role.value} "
                                             f"of {uri}", hint="declare each parameter once")
        ordered = sorted(found.items(), key=lambda item: (ROLE_ORDER[item[1]], item[0]))
        table = NameTable()
        return tuple(m.Parameter(p, table.unique(local_name(p)), self._param_type(uri, p), role)
                     for p, role in ordered)

    def _param_roles(self, uri: str) -> list[tuple[Node, m.Role]]:
        """Pair each parameter node of a process with its role."""
        pairs = []
        node = URIRef(uri)
        for pred, param in self.graph.predicate_objects(node):
            role = self._role(pred, param)
            if role is not None:
                if isinstance(param, (BNode, Literal)):
                    raise ModelError(uri, f"has a parameter without URI via {local_name(pred)}",
                                     hint="give every parameter a URI")
                pairs.append((param, role))
        for result in self.graph.objects(node, PROCESS.hasResult):
            pairs += [(v, m.Role.LOCAL) for v in self.graph.objects(result, PROCESS.hasResultVar)]
        return pairs

    def _role(self, pred: Node, param: Node) -> m.Role | None:
        """Role of a parameter from its property (or super-property), else from its class."""
        supers = set(self.graph.transitive_objects(pred, RDFS.subPropertyOf))
        for p, role in ROLE_PREDICATES.items():
            if p in supers:
                return role
        if PROCESS.hasParameter not in supers:
            return None
        for cls, role in ROLE_CLASSES.items():
            if (param, RDF.type, cls) in self.graph:
                return role
        raise ModelError(str(param), "is a parameter of unknown role",
                         hint="type it process:Input, process:Output or process:Local")

    def _param_type(self, process: str, param: str) -> str:
        """The parameterType URI of a parameter; warn once for classes defined nowhere."""
        value = self.graph.value(URIRef(param), PROCESS.parameterType)
        text = str(value) if value is not None else ""
        if isinstance(value, BNode) or not re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:\S+$", text):
            raise ModelError(param, f"parameter of {process} has parameterType {text or 'none'!r}, "
                                    "not a URI", hint="set process:parameterType to a class or "
                                                      "xsd datatype URI")
        self._check_is_class(text, param, process)
        self._warn_if_undefined(text, param)
        return text

    def _check_is_class(self, cls: str, param: str, process: str) -> None:
        """Refuse a parameterType that names an individual (a Perform, a location...) rather than a class."""
        kinds = sorted(local_name(str(t)) for t in self.graph.objects(URIRef(cls), RDF.type)
                       if not str(t).startswith(LANGUAGE_PREFIXES))
        if kinds and cls not in self.world.superclasses:
            raise ModelError(param, f"parameter of {process} has parameterType {cls}, an individual "
                                    f"({', '.join(kinds)}), not a class",
                             hint="set process:parameterType to a class or xsd datatype URI")

    def _warn_if_undefined(self, cls: str, param: str) -> None:
        """Warn once per class that no input file defines."""
        defined = (cls.startswith(m.XSD) or cls in self.world.superclasses
                   or (URIRef(cls), None, None) in self.graph)
        if not defined and cls not in self._warned:
            self._warned.add(cls)
            log.warning("class %s (type of %s) is defined nowhere; using it as a plain type",
                        cls, param)

    # ------------------------------------------------------ simple processes
    def _realisation(self, uri: str, seen: list[str]) -> str:
        """Follow realizedBy / expandsTo (and their inverses) to a non-simple process."""
        target = self._realiser(URIRef(uri))
        if target is None:
            raise ModelError(uri, "SimpleProcess is neither realizedBy an atomic process nor "
                                  "expandsTo a composite one",
                             hint="add process:realizedBy or process:expandsTo")
        if target in seen:
            raise ModelError(uri, "SimpleProcess expansion is cyclic")
        if self.nodes.get(target) == "SimpleProcess":
            return self._realisation(target, seen + [target])
        if target not in self.nodes:
            raise ModelError(uri, f"SimpleProcess is realised by undefined process <{target}>")
        return target

    def _realiser(self, node: URIRef) -> str | None:
        """Return the process a SimpleProcess is realised by or expands to."""
        g = self.graph
        found = (g.value(node, PROCESS.realizedBy) or g.value(node, PROCESS.expandsTo)
                 or g.value(None, PROCESS.realizes, node) or g.value(None, PROCESS.collapsesTo, node))
        return str(found) if found is not None else None

    def _map_params(self, simple: str, target: str) -> None:
        """Map a SimpleProcess's parameters to its target's by local name."""
        by_name = {local_name(p.uri): p.uri for p in self.params[target]}
        for p in self.params[simple]:
            if local_name(p.uri) in by_name:
                self.param_alias[p.uri] = by_name[local_name(p.uri)]

    def target(self, uri: str) -> str:
        """The process a Perform of `uri` really runs (simple processes are aliases)."""
        return self.alias.get(uri, uri)

    # ---------------------------------------------------------- processes --
    def _common(self, uri: str, source: SourceReader | None = None) -> dict:
        """Fields shared by atomic and composite processes.

        `source` resolves ValueOf in withOutput bindings; by default only the
        process's own parameters may be named (a composite passes its Performs too).
        """
        scope = Scope(uri, self.params[uri])
        node = URIRef(uri)
        pre = sorted((self.expressions.condition(c, scope)
                      for c in self.graph.objects(node, PROCESS.hasPrecondition)), key=repr)
        source = source or self._own_param_reader(scope)
        results = sorted((self._result(r, scope, source)
                          for r in self.graph.objects(node, PROCESS.hasResult)), key=repr)
        return dict(uri=uri, name=self.names[uri], parameters=self.params[uri],
                    preconditions=conjoin(pre), results=tuple(results))

    def _result(self, node: Node, scope: Scope, source: SourceReader) -> m.Result:
        """Read inCondition, hasEffect and withOutput of one process:Result."""
        g = self.graph
        cond = conjoin(sorted((self.expressions.condition(c, scope)
                               for c in g.objects(node, PROCESS.inCondition)), key=repr))
        effects = sorted((self.expressions.effects(e, scope)
                          for e in g.objects(node, PROCESS.hasEffect)), key=repr)
        outputs = sorted(self._output_binding(b, scope, source)
                         for b in g.objects(node, PROCESS.withOutput))
        return m.Result(cond, tuple(e for part in effects for e in part), tuple(outputs))

    def _output_binding(self, node: Node, scope: Scope, source: SourceReader) -> tuple[str, m.Term]:
        """Read one OutputBinding: an output of this process and its value."""
        to = self.graph.value(node, PROCESS.toParam)
        param = scope.by_uri(str(to))
        if param is None or param.role is not m.Role.OUTPUT:
            raise ModelError(scope.owner, f"withOutput binds {to}, which is not an output",
                             hint="bind one of the process's outputs")
        return param.uri, self.binding_value(node, scope.owner, source, None)

    def _own_param_reader(self, scope: Scope) -> SourceReader:
        """Resolve ValueOf to a parameter of the process itself."""
        def own_param(source: Node, where: str) -> m.Term:
            var = self.graph.value(source, PROCESS.theVar)
            found = scope.by_uri(str(var))
            if found is None:
                raise ModelError(where, f"value source {var} is not a parameter of {scope.owner}")
            return found.var
        return own_param

    def binding_value(self, node: Node, where: str, source: SourceReader,
                      fresh: m.Var | None) -> m.Term:
        """valueData -> Const, valueSource -> `source(ValueOf)`, valueType -> a fresh Var."""
        g = self.graph
        for unsupported in (PROCESS.valueForm, PROCESS.valueFunction):
            if g.value(node, unsupported) is not None:
                raise UnsupportedError(where, f"binding by {local_name(unsupported)}",
                                       hint="use valueSource, valueData or valueType")
        data = g.value(node, PROCESS.valueData)
        if data is not None:
            return const_of(data, where) if isinstance(data, Literal) else m.Const(str(data))
        value_of = g.value(node, PROCESS.valueSource)
        if value_of is not None:
            return source(value_of, where)
        vtype = g.value(node, PROCESS.valueType)
        if vtype is not None and fresh is not None:
            return m.Var(fresh.id, str(vtype))
        raise ModelError(where, "binding has no value", hint="give valueSource or valueData")

    def _atomic(self, uri: str) -> m.AtomicProcess:
        """Read an atomic process with its robot agent and extension annotations."""
        fields = self._common(uri)
        inputs = [p for p in self.params[uri] if p.role is m.Role.INPUT]
        agent = self._agent(uri, inputs)
        node = URIRef(uri)
        requires = self._requires(uri)
        skill = self.graph.value(node, OP.skill)
        return m.AtomicProcess(**fields, agent=agent, requires=tuple(requires),
                               duration=self._duration(uri, agent, inputs),
                               skill=str(skill) if skill is not None else None,
                               assumed=self._assumed(uri))

    def _requires(self, uri: str) -> list[str]:
        """The capability classes of op:requires; each must be a hardware class (encodings type it so)."""
        found = sorted(str(r) for r in self.graph.objects(URIRef(uri), OP.requires))
        for cls in found:
            if not self.world.is_subclass(cls, m.HARDWARE_CLASS):
                raise ModelError(uri, f"op:requires {cls}, which is not a hardware class",
                                 hint="require a subclass of op:Hardware, e.g. op:Arm or op:Camera")
        return found

    def _agent(self, uri: str, inputs: list[m.Parameter]) -> str | None:
        """The input named by op:agent, else the one input typed by a robot class."""
        named = self.graph.value(URIRef(uri), OP.agent)
        if named is not None:
            if str(named) not in {p.uri for p in inputs}:
                raise ModelError(uri, f"op:agent names {named}, which is not an input")
            return str(named)
        robots = [p.uri for p in inputs
                  if not p.is_data and self.world.is_subclass(p.type, m.ROBOT_CLASS)]
        if len(robots) > 1:
            raise ModelError(uri, f"has several robot inputs ({', '.join(robots)})",
                             hint="name the acting one with op:agent")
        return robots[0] if robots else None

    def _duration(self, uri: str, agent: str | None, inputs: list[m.Parameter]) -> m.Duration:
        """op:duration seconds in ticks (default 10 s with an agent, else 0) and op:travelTo."""
        node = URIRef(uri)
        raw = self.graph.value(node, OP.duration)
        try:
            seconds = float(raw) if raw is not None else DEFAULT_AGENT_SECONDS * (agent is not None)
        except ValueError:
            raise ModelError(uri, f"op:duration {raw!r} is not a number of seconds") from None
        if seconds < 0:
            raise ModelError(uri, f"op:duration {seconds} is negative")
        if not math.isfinite(seconds):
            raise ModelError(uri, f"op:duration {seconds} is not a finite number of seconds")
        travel = self.graph.value(node, OP.travelTo)
        if travel is not None and str(travel) not in {p.uri for p in inputs}:
            raise ModelError(uri, f"op:travelTo names {travel}, which is not an input",
                             hint="point op:travelTo at the target-location input")
        self._check_travel_type(uri, travel, inputs)
        if not math.isfinite(seconds / self.world.tick):  # 1e308 s is finite, its ticks are not
            raise ModelError(uri, f"op:duration {seconds:g} s is too long to count in ticks",
                             hint="give a shorter duration")
        ticks = round(seconds / self.world.tick)
        if ticks > MAX_TICKS:
            raise ModelError(uri, f"op:duration {seconds:g} s is {ticks:.3g} ticks, over {MAX_TICKS}",
                             hint="use a longer op:tickSeconds or a shorter duration")
        return m.Duration(ticks, str(travel) if travel is not None else None)

    def _check_travel_type(self, uri: str, travel: Node | None, inputs: list[m.Parameter]) -> None:
        """The op:travelTo input must be typed by a location class: travel time needs coordinates."""
        target = next((p for p in inputs if p.uri == str(travel)), None)
        if target is not None and not self.world.is_subclass(target.type, m.LOCATION_CLASS):
            raise ModelError(uri, f"op:travelTo input {target.name} has type {target.type}, "
                                  "which is not a location class",
                             hint="type it op:Location or a subclass (rdfs:subClassOf op:Location)")

    def _assumed(self, uri: str) -> tuple[tuple[str, m.Term], ...]:
        """op:assumedValue of each output: the value planned with until observed."""
        out = []
        for p in self.params[uri]:
            value = self.graph.value(URIRef(p.uri), OP.assumedValue)
            if p.role is m.Role.OUTPUT and value is not None:
                term = const_of(value, p.uri) if isinstance(value, Literal) else m.Const(str(value))
                out.append((p.uri, term))
        return tuple(out)

    def _composite(self, uri: str) -> m.CompositeProcess:
        """Read a composite process and its control-construct body."""
        reader = CompositeReader(self, uri)
        body = reader.body()  # first: results may take values from its Performs
        return m.CompositeProcess(**self._common(uri, reader.source), body=body)


def _process_nodes(graph: Graph) -> dict[str, str]:
    """Map every process URI to its kind (AtomicProcess, CompositeProcess, SimpleProcess)."""
    found: dict[str, str] = {}
    for kind in ("AtomicProcess", "CompositeProcess", "SimpleProcess"):
        for node in graph.subjects(RDF.type, PROCESS[kind]):
            if not isinstance(node, URIRef):
                raise ModelError(f"a {kind}", "process without URI", hint="give every process a URI")
            if found.setdefault(str(node), kind) != kind:
                raise ModelError(str(node), f"is both {found[str(node)]} and {kind}")
    return found


# ----------------------------------------------------------- constructs ----
class CompositeReader:
    """Read the control-construct tree of one composite process."""

    def __init__(self, reader: ProcessReader, uri: str):
        self.r, self.graph, self.uri = reader, reader.graph, uri
        self.scope = Scope(uri, reader.params[uri])
        self.ids: dict[Node, str] = {}
        self.kinds: dict[Node, str] = {}
        self.args: dict[Node, dict[str, m.Term]] = {}
        self._busy: set[Node] = set()

    def body(self) -> m.Construct | None:
        """Number every construct (stable ids, cycle check), then build the tree."""
        roots = list(self.graph.objects(URIRef(self.uri), PROCESS.composedOf))
        if not roots:
            raise ModelError(self.uri, "composite process has no process:composedOf",
                             hint="give it a control construct")
        if len(roots) > 1:
            raise ModelError(self.uri, f"composite process has {len(roots)} process:composedOf",
                             hint="give it one control construct, e.g. a Sequence of the others")
        root = roots[0]
        self._number(root, f"{self.uri}/body", ())
        return self.build(root)

    def _number(self, node: Node, default_id: str, path: tuple[Node, ...]) -> None:
        """Give `node` and its sub-constructs ids; reject constructs containing themselves."""
        if node in path:
            raise ModelError(self.ids[node], "control construct contains itself",
                             hint="use Repeat-While or Repeat-Until for loops")
        if len(path) >= MAX_NESTING:
            raise ModelError(self.uri, f"control constructs nested more than {MAX_NESTING} deep",
                             hint="flatten the program into sub-composites or longer lists")
        cid = str(node) if isinstance(node, URIRef) else default_id
        self.ids.setdefault(node, cid)
        self.kinds[node] = self._kind(node, cid)
        for suffix, child in self.child_nodes(node):
            self._number(child, f"{self.ids[node]}/{suffix}", path + (node,))

    def _kind(self, node: Node, cid: str) -> str:
        """The construct kind (local name in Process.owl) of a node."""
        types = {str(t) for t in self.graph.objects(node, RDF.type)}
        known = sorted(local_name(t) for t in types
                       if t.startswith(str(PROCESS)) and local_name(t) in CONSTRUCTS)
        if known:
            return known[0]
        if str(PROCESS.Iterate) in types:
            raise UnsupportedError(cid, f"control construct {cid} of type Iterate",
                                   hint="Iterate is abstract: use Repeat-While or Repeat-Until")
        own = sorted(t for t in types if not t.startswith((str(RDF), str(RDFS), OWL_NS)))
        if not types or not own:
            raise ModelError(cid, "control construct has no OWL-S type",
                             hint="type it process:Sequence, process:Perform, ...")
        raise UnsupportedError(cid, f"control construct {cid} of type {own[0]}",
                               hint="supported: " + ", ".join(sorted(CONSTRUCTS)))

    def child_nodes(self, node: Node) -> list[tuple[str, Node]]:
        """Sub-construct nodes with their id suffixes, in document order."""
        kind, cid = self.kinds[node], self.ids[node]
        if kind in LIST_KINDS:
            comps = self.graph.value(node, PROCESS.components)
            if comps is None:
                raise ModelError(cid, f"{kind} has no process:components")
            return [(str(i), c) for i, c in enumerate(read_list(self.graph, comps, cid), 1)]
        slots = CHILD_SLOTS.get(kind, ())
        found = []
        for suffix, pred, required in slots:
            child = self.graph.value(node, pred)
            if required and child is None:
                raise ModelError(cid, f"{kind} has no process:{local_name(pred)}")
            if child is not None:
                found.append((suffix, child))
        return found

    def build(self, node: Node) -> m.Construct | None:
        """Build the construct at `node` (None for skipped Produce constructs)."""
        return CONSTRUCTS[self.kinds[node]](self, node, self.ids[node])

    def built_children(self, node: Node) -> dict[str, m.Construct | None]:
        """Build the sub-constructs of `node`, keyed by id suffix."""
        return {suffix: self.build(child) for suffix, child in self.child_nodes(node)}

    def condition(self, node: Node, pred: URIRef) -> m.Condition:
        """Read a construct's condition, in the scope of the enclosing composite."""
        cond = self.graph.value(node, pred)
        if cond is None:
            raise ModelError(self.ids[node], f"{self.kinds[node]} has no process:{local_name(pred)}")
        return self.r.expressions.condition(cond, self.scope)

    # ------------------------------------------------------------ performs -
    def perform(self, node: Node, cid: str) -> m.Perform:
        """Build a Perform with all its arguments resolved."""
        target = self._target(node, cid)
        return m.Perform(cid, process=target, args=tuple(self.perform_args(node).items()))

    def _target(self, node: Node, cid: str) -> str:
        """Return the (alias-resolved) process a Perform runs; ModelError if undefined."""
        procs = sorted(set(self.graph.objects(node, PROCESS.process)), key=str)
        if not procs:
            raise ModelError(cid, "Perform has no process:process", hint="name the process to run")
        if len(procs) > 1:
            raise ModelError(cid, f"Perform names {len(procs)} processes: {', '.join(map(str, procs))}",
                             hint="a Perform runs one process; use a Choice for alternatives")
        proc = procs[0]
        target = self.r.target(str(proc))
        if target not in self.r.nodes:
            raise ModelError(cid, f"Perform of undefined process <{proc}>",
                             hint="define it as an atomic or composite process, or fix the URI")
        return target

    def perform_args(self, node: Node) -> dict[str, m.Term]:
        """Terms for every input and output of a Perform (memoised; data-flow cycles rejected)."""
        if node in self.args:
            return self.args[node]
        cid = self.ids[node]
        if node in self._busy:
            raise ModelError(cid, "data flow between Performs is cyclic")
        self._busy.add(node)
        target = self._target(node, cid)
        params = [p for p in self.r.params[target] if p.role is not m.Role.LOCAL]
        terms: dict[str, m.Term] = {p.uri: m.Var(f"{cid}/{local_name(p.uri)}", p.type)
                                    for p in params}
        inputs = {p.uri for p in params if p.role is m.Role.INPUT}
        deferred = []
        for binding in sorted(self.graph.objects(node, PROCESS.hasDataFrom), key=str):
            to = self._to_param(binding, cid, target, inputs)
            source = self.graph.value(binding, PROCESS.valueSource)
            if source is not None and self.graph.value(source, PROCESS.fromProcess) == PROCESS.ThisPerform:
                deferred.append((to, source))
            else:
                fresh = terms[to] if isinstance(terms[to], m.Var) else None
                terms[to] = self.r.binding_value(binding, cid, self.source, fresh)
        for to, source in deferred:
            terms[to] = terms[self._param_of(source, target, terms, cid)]
        for p in params:
            if p.role is m.Role.INPUT:
                _check_type(self.r.world, cid, p, terms[p.uri])
        self._busy.discard(node)
        self.args[node] = terms
        return terms

    def _to_param(self, binding: Node, cid: str, target: str, inputs: set[str]) -> str:
        """Return the input an InputBinding binds; ModelError if the process lacks it."""
        to = str(self.graph.value(binding, PROCESS.toParam))
        mapped = self.r.param_alias.get(to, to)
        if mapped not in inputs:
            raise ModelError(cid, f"Perform binds {to}, which is not an input of {target}",
                             hint="bind one of the performed process's inputs")
        return mapped

    def _param_of(self, source: Node, target: str, terms: dict[str, m.Term], cid: str) -> str:
        """Return the performed process's parameter a ValueOf names."""
        var = str(self.graph.value(source, PROCESS.theVar))
        mapped = self.r.param_alias.get(var, var)
        if mapped not in terms:
            raise ModelError(cid, f"takes {var} from a Perform of {target}, "
                                  "which has no such input or output")
        return mapped

    def source(self, source: Node, where: str) -> m.Term:
        """Resolve a ValueOf: the composite's own parameter, or a Perform's input/output."""
        var = self.graph.value(source, PROCESS.theVar)
        origin = self.graph.value(source, PROCESS.fromProcess)
        if origin in (None, PROCESS.TheParentPerform, PROCESS.ThisPerform):
            param = self.scope.by_uri(str(var))
            if param is None:
                raise ModelError(where, f"takes {var} from the parent perform, but it is not a "
                                        f"parameter of {self.uri}")
            return param.var
        if self.kinds.get(origin) != "Perform":
            raise ModelError(where, f"fromProcess {origin} is not a Perform of {self.uri}",
                             hint="use a Perform of this composite, ThisPerform or TheParentPerform")
        terms = self.perform_args(origin)
        return terms[self._param_of(source, self._target(origin, self.ids[origin]), terms, where)]


LANGUAGE_PREFIXES = (str(RDF), str(RDFS), "http://www.w3.org/2002/07/owl#")  # owl:Class, rdfs:Datatype...


# ------------------------------------------------------------ type clashes -
WORLD_KINDS = {m.ROBOT_CLASS: "robot", m.LOCATION_CLASS: "location", m.HARDWARE_CLASS: "hardware"}
OWL_THING = "http://www.w3.org/2002/07/owl#Thing"


def _check_type(world: m.World, cid: str, param: m.Parameter, term: m.Term) -> None:
    """Reject a binding whose value can never have the input's type (a literal for a robot, ...)."""
    want, got = _class_kind(world, param.type), _term_kind(world, term)
    if want is None and got == "value":  # any class-typed input takes an individual, never a literal
        want = "class instance"
    if want is not None and got is not None and want != got:
        raise ModelError(cid, f"type clash: binds {term} (a {got}) to {local_name(param.uri)}, "
                              f"which takes a {want}", hint="bind a value of the input's parameterType")
    # a typo such as vocabRobot for op:Robot on either side: no individual could ever fill both
    if want in WORLD_KINDS.values() and isinstance(term, m.Var) and _undefined(world, term.type):
        raise ModelError(cid, f"type clash: binds {term} of class {term.type}, which no loaded ontology "
                              f"defines, to {local_name(param.uri)}, which takes a {want}",
                         hint=f"fix the class URI or declare it rdfs:subClassOf {param.type}")
    if got in WORLD_KINDS.values() and want is None and _undefined(world, param.type):
        raise ModelError(cid, f"type clash: binds {term} (a {got}) to {local_name(param.uri)} of class "
                              f"{param.type}, which no loaded ontology defines",
                         hint="fix the class URI or declare it under op:Robot, op:Location or op:Hardware")


def _undefined(world: m.World, cls: str) -> bool:
    """Whether nothing loaded says anything about class `cls` (no superclass, no instance)."""
    return not cls.startswith(m.XSD) and cls not in WORLD_KINDS and cls != OWL_THING \
        and not world.superclasses.get(cls) and not world.instances(cls)


def _class_kind(world: m.World, cls: str) -> str | None:
    """value, robot, location or hardware for classes of those disjoint kinds; None otherwise."""
    if cls.startswith(m.XSD):
        return "value"
    return next((kind for root, kind in WORLD_KINDS.items() if world.is_subclass(cls, root)), None)


def _term_kind(world: m.World, term: m.Term) -> str | None:
    """The kind of a bound value: its variable's class, a literal, or the individual's classes."""
    if isinstance(term, m.Var):
        return _class_kind(world, term.type)
    if not term.is_individual:
        return "value"
    ind = next((i for i in world.individuals() if i.uri == term.value), None)
    kinds = {kind for root, kind in WORLD_KINDS.items() if ind is not None and root in ind.types}
    return kinds.pop() if len(kinds) == 1 else None


def _list(cls: type) -> Callable[[CompositeReader, Node, str], m.Construct]:
    """Make a builder for a construct with a list of children."""
    def build(reader: CompositeReader, node: Node, cid: str) -> m.Construct:
        kids = tuple(k for k in reader.built_children(node).values() if k is not None)
        if cls is m.Choice and not kids:  # nothing to choose: the program could never go on
            raise ModelError(cid, "Choice has no branches", hint="give it at least one component")
        return cls(cid, kids)
    return build


def _if(reader: CompositeReader, node: Node, cid: str) -> m.Construct:
    """Build an If-Then-Else (else is optional)."""
    kids = reader.built_children(node)
    return m.IfThenElse(cid, reader.condition(node, PROCESS.ifCondition),
                        kids.get("then"), kids.get("else"))


def _loop(cls: type, pred: URIRef) -> Callable[[CompositeReader, Node, str], m.Construct]:
    """Make a builder for Repeat-While / Repeat-Until."""
    def build(reader: CompositeReader, node: Node, cid: str) -> m.Construct:
        return cls(cid, reader.condition(node, pred), reader.built_children(node).get("body"))
    return build


def _produce(reader: CompositeReader, node: Node, cid: str) -> None:
    """Skip a Produce: it only moves data, nothing to plan."""
    log.warning("%s: Produce is data flow only; skipped", cid)
    return None


CONSTRUCTS: dict[str, Callable[[CompositeReader, Node, str], m.Construct | None]] = {
    "Sequence": _list(m.Sequence),
    "Split": _list(m.Split),
    "Split-Join": _list(m.SplitJoin),
    "Choice": _list(m.Choice),
    "Any-Order": _list(m.AnyOrder),
    "If-Then-Else": _if,
    "Repeat-While": _loop(m.RepeatWhile, PROCESS.whileCondition),
    "Repeat-Until": _loop(m.RepeatUntil, PROCESS.untilCondition),
    "Perform": lambda reader, node, cid: reader.perform(node, cid),
    "Produce": _produce,
}
LIST_KINDS = ("Sequence", "Split", "Split-Join", "Choice", "Any-Order")
CHILD_SLOTS = {  # kind -> (id suffix, property, required)
    "If-Then-Else": (("then", PROCESS["then"], True), ("else", PROCESS["else"], False)),
    "Repeat-While": (("body", PROCESS.whileProcess, True),),
    "Repeat-Until": (("body", PROCESS.untilProcess, True),),
}


# ------------------------------------------------------------ recursion ----
def check_recursion(processes: dict[str, m.AtomicProcess | m.CompositeProcess]) -> None:
    """Reject composites that perform themselves outside any Repeat-While/Until."""
    edges = {uri: sorted({c.process for c in _unlooped(p.body)})
             for uri, p in processes.items()
             if isinstance(p, m.CompositeProcess) and p.body is not None}
    done: set[str] = set()
    for start in sorted(edges):
        _dfs(start, edges, [], done)


def _dfs(uri: str, edges: dict[str, list[str]], path: list[str], done: set[str]) -> None:
    """Depth-first search for a Perform cycle through `path`."""
    if uri in path:
        cycle = " -> ".join(local_name(u) for u in path[path.index(uri):] + [uri])
        raise ModelError(uri, f"performs itself without a loop construct ({cycle})",
                         hint="put the recursive Perform inside Repeat-While or Repeat-Until")
    if uri in done:
        return
    if len(path) >= MAX_NESTING:
        raise ModelError(uri, f"composites perform each other more than {MAX_NESTING} deep",
                         hint="flatten the chain of composite processes")
    for nxt in edges.get(uri, ()):
        _dfs(nxt, edges, path + [uri], done)
    done.add(uri)


def _unlooped(c: m.Construct | None) -> Iterator[m.Perform]:
    """Performs of a construct tree that are not inside a loop body."""
    if c is None or isinstance(c, (m.RepeatWhile, m.RepeatUntil)):
        return
    if isinstance(c, m.Perform):
        yield c
    for child in m.children(c):
        yield from _unlooped(child)


# ------------------------------------------------------- finished atoms ---
def check_finished_types(processes: dict[str, m.AtomicProcess | m.CompositeProcess], world: m.World) -> None:
    """Reject finished(P, ?x...) where a variable's class cannot fill P's input (encodings type it)."""
    for proc in processes.values():
        for where, cond in _conditions(proc):
            for atom in m.atoms(cond):
                target = processes.get(str(atom.args[0].value)) if atom.predicate == m.FINISHED else None
                if target is not None and len(atom.args) == len(target.inputs) + 1:
                    for arg, param in zip(atom.args[1:], target.inputs, strict=True):
                        _check_finished_arg(world, where, target, arg, param)


def _check_finished_arg(world: m.World, where: str, target: m.Process, arg: m.Term,
                        param: m.Parameter) -> None:
    """One argument of finished(target, ...) against the input it stands for."""
    if isinstance(arg, m.Var) and not param.is_data and not arg.type.startswith(m.XSD) \
            and not world.is_subclass(arg.type, param.type):
        raise ModelError(where, f"type clash: finished({target.name}) gets {arg} of type {arg.type} "
                                f"for input {param.name} of type {param.type}",
                         hint="pass a parameter of the input's type (or a subclass)")


def _conditions(proc: m.AtomicProcess | m.CompositeProcess) -> Iterator[tuple[str, m.Condition]]:
    """(where, condition) for the preconditions, result conditions and construct conditions."""
    yield proc.uri, proc.preconditions
    for result in proc.results:
        yield proc.uri, result.condition
    body = proc.body if isinstance(proc, m.CompositeProcess) else None
    for c in m.walk(body) if body is not None else ():
        if isinstance(c, (m.IfThenElse, m.RepeatWhile, m.RepeatUntil)):
            yield c.uri, c.condition

