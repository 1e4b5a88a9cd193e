"""OWL-S conditions and effects (SWRL as RDF, SWRL in XMLLiterals, PDDL strings) -> model terms.

A SWRL variable IS a process parameter URI in OWL-S; PDDL `?x` names a
parameter by local name. Both readers build the same normal form (nested
conjunctions flattened, a one-element conjunction is its element,
`not =` is `!=`), so the same condition written in either language gives
equal `Condition` objects.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from dataclasses import dataclass, field

from rdflib import RDF, RDFS, BNode, Graph, Literal, Namespace, URIRef
from rdflib.term import Node

from compiler import model as m
from compiler.errors import ModelError, UnsupportedError
from compiler.rdf import OWLS_PREFIX, check_no_entities, local_name, parse_text, read_list
from compiler.world import literal_value

log = logging.getLogger(__name__)

EXPR = Namespace(OWLS_PREFIX + "1.2/generic/Expression.owl#")
SWRL = Namespace("http://www.w3.org/2003/11/swrl#")
SWRLB = Namespace("http://www.w3.org/2003/11/swrlb#")
XSD = Namespace(m.XSD)
OWL_NS = "http://www.w3.org/2002/07/owl#"

BUILTINS = {"equal": "=", "notEqual": "!=", "lessThan": "<", "lessThanOrEqual": "<=",
            "greaterThan": ">", "greaterThanOrEqual": ">="}
NEGATED = {"=": "!=", "!=": "="}


# ------------------------------------------------------------- scopes ------
@dataclass(frozen=True)
class Scope:
    """The parameters an expression may name, and whose they are (for messages)."""

    owner: str
    params: tuple[m.Parameter, ...]

    def by_uri(self, uri: str) -> m.Parameter | None:
        return next((p for p in self.params if p.uri == uri), None)

    def by_name(self, name: str) -> m.Parameter | None:
        """Find a parameter by URI local name (exact first, then ignoring case)."""
        for same in (str.__eq__, lambda a, b: a.lower() == b.lower()):
            hits = [p for p in self.params if same(local_name(p.uri), name) or same(p.name, name)]
            if hits:
                return hits[0]
        return None


# -------------------------------------------------------------- names ------
STANDARD_PREFIXES = (str(RDF), str(RDFS), OWL_NS, m.XSD, OWLS_PREFIX, str(SWRL), str(SWRLB))
META_CLASSES = {OWL_NS + c for c in ("Class", "ObjectProperty", "DatatypeProperty", "Ontology",
                                     "FunctionalProperty", "TransitiveProperty", "Restriction",
                                     "SymmetricProperty", "InverseFunctionalProperty",
                                     "AnnotationProperty", "NamedIndividual")}
META_CLASSES |= {str(RDFS.Class), str(RDF.Property), str(RDFS.Datatype)}
PROPERTY_CLASSES = {c for c in META_CLASSES if c.endswith("Property")}


@dataclass
class Names:
    """Local-name indexes of a graph: predicates (with arity), individuals, processes."""

    predicates: dict[str, set[tuple[str, int]]] = field(default_factory=dict)
    individuals: dict[str, set[str]] = field(default_factory=dict)
    processes: dict[str, set[str]] = field(default_factory=dict)

    @classmethod
    def of(cls, graph: Graph, process_uris: list[str]) -> Names:
        """Index the classes, properties and individuals a graph declares or uses."""
        names = cls()
        classes, props = _classes_and_properties(graph)
        for uri in classes:
            names.predicates.setdefault(local_name(uri), set()).add((uri, 1))
        for uri in props:
            names.predicates.setdefault(local_name(uri), set()).add((uri, 2))
        for uri in _individuals(graph, classes | props):
            names.individuals.setdefault(local_name(uri), set()).add(uri)
        for uri in process_uris:
            names.processes.setdefault(local_name(uri), set()).add(uri)
        return names

    def knows(self, uri: str, arity: int) -> bool:
        """Whether a class (arity 1) or property (2) URI is declared or used anywhere."""
        return not _user(URIRef(uri)) or (uri, arity) in self.predicates.get(local_name(uri), ())


def _user(node: Node) -> bool:
    return isinstance(node, URIRef) and not str(node).startswith(STANDARD_PREFIXES)


def _classes_and_properties(graph: Graph) -> tuple[set[str], set[str]]:
    """Collect user classes (declared, subclassed or instantiated) and properties."""
    classes: set[str] = set()
    props: set[str] = set()
    for s, p, o in graph:
        if p == RDF.type and str(o) in PROPERTY_CLASSES and _user(s):
            props.add(str(s))
        elif p == RDF.type and str(o) in META_CLASSES and _user(s):
            classes.add(str(s))
        elif p == RDF.type and _user(o):
            classes.add(str(o))
        elif p == RDFS.subClassOf:
            classes.update(str(n) for n in (s, o) if _user(n))
        if _user(p):
            props.add(str(p))
    return classes - props, props


def _individuals(graph: Graph, schema: set[str]) -> set[str]:
    """Collect typed subjects and objects of user properties, minus schema and program parts."""
    found = {str(s) for s, o in graph.subject_objects(RDF.type) if str(o) not in META_CLASSES}
    found |= {str(o) for _, p, o in graph if _user(p) and isinstance(o, URIRef)}
    program = {str(s) for s, o in graph.subject_objects(RDF.type)
               if str(o).startswith((OWLS_PREFIX, str(SWRL)))}
    return {u for u in found if u not in schema and u not in program}


def _unique(where: str, kind: str, name: str, index: dict[str, set], near: str) -> object:
    """Pick the one entry named `name` (exact, then ignoring case); ModelError otherwise.

    Among several, the one in the namespace of `near` (the expression's owner) wins.
    """
    hits = index.get(name) or set().union(
        *(v for k, v in index.items() if k.lower() == name.lower()))
    if not hits:
        raise ModelError(where, f"unknown {kind} {name!r}",
                         hint=f"declare the {kind} in the ontology or fix the spelling")
    if len(hits) > 1:
        local = {h for h in hits if _namespace(h[0] if isinstance(h, tuple) else h) == _namespace(near)}
        if len(local) != 1:
            listed = ", ".join(sorted(str(h[0] if isinstance(h, tuple) else h) for h in hits))
            raise ModelError(where, f"{kind} name {name!r} is ambiguous: {listed}",
                             hint="use SWRL with full URIs")
        hits = local
    return next(iter(hits))


def _namespace(uri: str) -> str:
    return uri[: len(uri) - len(local_name(uri))]


# ------------------------------------------------------------ helpers ------
def conjoin(parts: list[m.Condition]) -> m.Condition:
    """Flatten nested conjunctions; one conjunct is itself, none is TRUE."""
    flat: list[m.Condition] = []
    for part in parts:
        flat.extend(part.args if isinstance(part, m.And) else (part,))
    return flat[0] if len(flat) == 1 else m.And(tuple(flat))


def negate(cond: m.Condition) -> m.Condition:
    """Negate, writing `not =` as `!=` so that SWRL and PDDL agree."""
    if isinstance(cond, m.Compare) and cond.op in NEGATED:
        return m.Compare(NEGATED[cond.op], cond.left, cond.right)
    return m.Not(cond)


def const_of(lit: Literal, where: str) -> m.Const:
    """Turn an RDF literal into a Const exactly as the world loader does."""
    return literal_value(lit, where)


def where_of(node: Node, scope: Scope) -> str:
    """Name an expression in messages: its URI, else its owner's."""
    return str(node) if isinstance(node, URIRef) else f"{scope.owner} (unnamed expression)"


# ------------------------------------------------------------- reader ------
class ExpressionReader:
    """Read conditions and effects of one (normalised to OWL-S 1.2) graph."""

    def __init__(self, graph: Graph, names: Names):
        self.graph = graph
        self.names = names

    def condition(self, node: Node, scope: Scope) -> m.Condition:
        """Read an expr:Condition (or a bare swrl:AtomList) into a Condition."""
        where = where_of(node, scope)
        return self._language(node, where).condition(self, node, scope, where)

    def effects(self, node: Node, scope: Scope) -> tuple[m.Effect, ...]:
        """Read an expr:Expression used as an effect into a tuple of Effects."""
        where = where_of(node, scope)
        return self._language(node, where).effects(self, node, scope, where)

    def _language(self, node: Node, where: str) -> Language:
        """Find the expression's language in the registry; UnsupportedError if unknown."""
        if isinstance(node, Literal):
            raise ModelError(where, f"expected an expression resource, found literal {node!r}")
        name = self._language_name(node, where)
        if name not in LANGUAGES:
            raise UnsupportedError(where, f"expression language {name} in {where}",
                                   hint="use SWRL or PDDL")
        return LANGUAGES[name]

    def _language_name(self, node: Node, where: str) -> str:
        name = language_name(self.graph, node)
        if name is None:
            raise UnsupportedError(where, f"expression language (none given) in {where}",
                                   hint="set expr:expressionLanguage to SWRL or PDDL")
        return name


def language_name(graph: Graph, node: Node) -> str | None:
    """Name an expression's language: expressionLanguage, else its type, else its body's shape."""
    lang = graph.value(node, EXPR.expressionLanguage)
    if lang is not None:
        return _language_key(local_name(str(lang)) if isinstance(lang, URIRef) else str(lang))
    for t in graph.objects(node, RDF.type):
        key = _language_key(local_name(str(t)))
        if key in LANGUAGES or (str(t).startswith(str(EXPR)) and key):
            return key
    if swrl_list(graph, node) is not None or (node, RDF.first, None) in graph:
        return "SWRL"
    return None


def swrl_list(graph: Graph, node: Node) -> Node | None:
    """Return the swrl:AtomList node an expression points to, if it is RDF (not a literal)."""
    for pred in (EXPR.expressionObject, EXPR.expressionBody):
        value = graph.value(node, pred)
        if value is not None and not isinstance(value, Literal):
            return value
    return None


def _language_key(name: str) -> str:
    """Normalise a language name: upper case, no -Condition/-Expression."""
    key = name.upper()
    for suffix in ("-CONDITION", "-EXPRESSION", "_CONDITION", "_EXPRESSION"):
        key = key.removesuffix(suffix)
    return "" if key in ("EXPRESSION", "CONDITION") else key


# --------------------------------------------------------------- SWRL ------
def _swrl_atoms(reader: ExpressionReader, node: Node, scope: Scope,
                where: str) -> list[m.Condition]:
    """Read the SWRL atoms of an expression (XMLLiteral bodies were inlined as RDF on loading)."""
    graph = reader.graph
    head = node if (node, RDF.first, None) in graph else swrl_list(graph, node)
    if head is None:
        raise ModelError(where, "SWRL expression has no atom list",
                         hint="give expr:expressionObject (or an XMLLiteral expressionBody)")
    atoms = [_swrl_atom(graph, a, scope, where) for a in read_list(graph, head, where)]
    for atom in atoms:
        _check_known(reader.names, atom, where)
    return atoms


def _check_known(names: Names, atom: m.Condition, where: str) -> None:
    """Reject SWRL atoms over classes or properties that no file declares or uses (typos, missing files)."""
    if not isinstance(atom, m.Atom) or len(atom.args) not in (1, 2):
        return
    if not names.knows(atom.predicate, len(atom.args)):
        kind = "class" if len(atom.args) == 1 else "property"
        raise ModelError(where, f"SWRL atom over unknown {kind} <{atom.predicate}>",
                         hint=f"declare the {kind} in the ontology, load the file that does, or fix the URI")


def _swrl_condition(reader: ExpressionReader, node: Node, scope: Scope, where: str) -> m.Condition:
    return conjoin(_swrl_atoms(reader, node, scope, where))


def _swrl_effects(reader: ExpressionReader, node: Node, scope: Scope,
                  where: str) -> tuple[m.Effect, ...]:
    """Read SWRL atoms as positive effects; comparisons are not effects."""
    atoms = _swrl_atoms(reader, node, scope, where)
    for atom in atoms:
        if not isinstance(atom, m.Atom):
            raise ModelError(where, "a comparison cannot be an effect",
                             hint="effects are class and property atoms")
    return tuple(m.Effect(a) for a in atoms if isinstance(a, m.Atom))


def inline_swrl_literals(graph: Graph) -> None:
    """Parse SWRL RDF/XML held in expressionBody XMLLiterals (OWL-S 1.1 style) into `graph`.

    Each such body becomes an expr:expressionObject pointing at the parsed
    swrl:AtomList, so both OWL-S versions give the same triples.
    """
    for node, body in list(graph.subject_objects(EXPR.expressionBody)):
        if isinstance(body, Literal) and str(body).lstrip().startswith("<") \
                and language_name(graph, node) == "SWRL":
            where = str(node) if isinstance(node, URIRef) else f"expression in {_named_owner(graph, node)}"
            head = _parse_swrl_literal(graph, str(body), where, _named_owner(graph, node))
            graph.remove((node, EXPR.expressionBody, body))
            graph.add((node, EXPR.expressionObject, head))


FRAGMENT_PREFIXES = {"rdf": str(RDF), "rdfs": str(RDFS), "owl": OWL_NS, "xsd": m.XSD,
                     "swrl": str(SWRL), "swrlb": str(SWRLB), "expr": str(EXPR),
                     "process": OWLS_PREFIX + "1.2/Process.owl#"}
"""Prefixes an XMLLiteral SWRL body may use without declaring them."""


def _named_owner(graph: Graph, node: Node) -> str:
    """The nearest named resource above `node` (for messages and relative URIs)."""
    seen, todo = {node}, [node]
    while todo:
        current = todo.pop(0)
        if isinstance(current, URIRef):
            return str(current)
        for parent in graph.subjects(None, current):
            if parent not in seen:
                seen.add(parent)
                todo.append(parent)
    return "an unnamed expression"


def _parse_swrl_literal(graph: Graph, text: str, where: str, owner: str) -> Node:
    """Parse one XMLLiteral SWRL body into `graph`; return the head of its atom list."""
    check_no_entities(where, text)
    prefixes = " ".join(f'xmlns:{k}="{v}"' for k, v in FRAGMENT_PREFIXES.items())
    wrapped = f"<rdf:RDF {prefixes}>{text}</rdf:RDF>"
    sub = parse_text(wrapped, "xml", where, public_id=owner.split("#")[0])
    heads = [s for s in sub.subjects(RDF.first, None) if (None, RDF.rest, s) not in sub
             and (None, SWRL.arguments, s) not in sub]
    if len(heads) != 1:
        raise ModelError(where, f"SWRL body holds {len(heads)} atom lists, expected one")
    graph += sub
    return heads[0]


def _swrl_atom(graph: Graph, atom: Node, scope: Scope, where: str) -> m.Condition:
    """Read one SWRL atom by its rdf:type."""
    kinds = [t for t in graph.objects(atom, RDF.type) if str(t) in SWRL_ATOMS]
    if len(kinds) != 1:
        found = ", ".join(sorted(str(t) for t in graph.objects(atom, RDF.type))) or "none"
        raise UnsupportedError(where, f"SWRL atom of type {found}",
                               hint="use Class, IndividualProperty, DatavaluedProperty, "
                                    "SameIndividual, DifferentIndividuals or Builtin atoms")
    return SWRL_ATOMS[str(kinds[0])](graph, atom, scope, where)


def _arg(graph: Graph, atom: Node, pred: URIRef, scope: Scope, where: str) -> m.Term:
    value = graph.value(atom, pred)
    if value is None:
        raise ModelError(where, f"SWRL atom lacks {local_name(str(pred))}")
    return swrl_term(graph, value, scope, where)


def swrl_term(graph: Graph, node: Node, scope: Scope, where: str) -> m.Term:
    """A parameter URI is its Var, another URI an individual, a literal a data Const."""
    if isinstance(node, Literal):
        return const_of(node, where)
    if isinstance(node, BNode):
        raise ModelError(where, "SWRL argument is a blank node", hint="name variables by URI")
    param = scope.by_uri(str(node))
    if param is not None:
        return param.var
    if (node, RDF.type, SWRL.Variable) in graph:
        raise ModelError(where, f"variable <{node}> is not a parameter of {scope.owner}",
                         hint="declare it with hasInput/hasOutput/hasLocal")
    return m.Const(str(node))


def _class_atom(graph: Graph, atom: Node, scope: Scope, where: str) -> m.Condition:
    pred = graph.value(atom, SWRL.classPredicate)
    return m.Atom(str(pred), (_arg(graph, atom, SWRL.argument1, scope, where),))


def _property_atom(graph: Graph, atom: Node, scope: Scope, where: str) -> m.Condition:
    pred = graph.value(atom, SWRL.propertyPredicate)
    args = tuple(_arg(graph, atom, a, scope, where) for a in (SWRL.argument1, SWRL.argument2))
    return m.Atom(str(pred), args)


def _compare_atom(op: str) -> Callable[[Graph, Node, Scope, str], m.Condition]:
    """Make a reader for Same/DifferentIndividuals atoms."""
    def read(graph: Graph, atom: Node, scope: Scope, where: str) -> m.Condition:
        args = [_arg(graph, atom, a, scope, where) for a in (SWRL.argument1, SWRL.argument2)]
        return m.Compare(op, args[0], args[1])
    return read


def _builtin_atom(graph: Graph, atom: Node, scope: Scope, where: str) -> m.Condition:
    """Read a swrlb comparison builtin as a Compare."""
    builtin = graph.value(atom, SWRL.builtin)
    op = BUILTINS.get(local_name(str(builtin))) if str(builtin).startswith(str(SWRLB)) else None
    if op is None:
        raise UnsupportedError(where, f"SWRL builtin {builtin}",
                               hint="use swrlb:" + ", swrlb:".join(BUILTINS))
    args = [swrl_term(graph, a, scope, where)
            for a in read_list(graph, graph.value(atom, SWRL.arguments) or RDF.nil, where)]
    if len(args) != 2:
        raise ModelError(where, f"swrlb:{local_name(str(builtin))} needs 2 arguments, has {len(args)}")
    return m.Compare(op, args[0], args[1])


SWRL_ATOMS = {
    str(SWRL.ClassAtom): _class_atom,
    str(SWRL.IndividualPropertyAtom): _property_atom,
    str(SWRL.DatavaluedPropertyAtom): _property_atom,
    str(SWRL.SameIndividualAtom): _compare_atom("="),
    str(SWRL.DifferentIndividualsAtom): _compare_atom("!="),
    str(SWRL.BuiltinAtom): _builtin_atom,
}


# --------------------------------------------------------------- PDDL ------
SExpr = str | list  # a token, or a parenthesised list of s-expressions
_TOKEN = re.compile(r'\(|\)|"[^"]*"|[^\s()]+')
MAX_PDDL_DEPTH = 100
NOT_EFFECTS = ("or", "not", "imply", "exists", "forall", "when", "=", "<", "<=", ">", ">=")
COMPARISONS = {"=": "=", "<": "<", "<=": "<=", ">": ">", ">=": ">="}


def parse_sexpr(text: str, where: str) -> list[SExpr]:
    """Parse a PDDL string into top-level s-expressions (';' starts a comment)."""
    tokens = _TOKEN.findall("\n".join(line.split(";", 1)[0] for line in text.splitlines()))
    stack: list[list[SExpr]] = [[]]
    for tok in tokens:
        if tok == "(":
            stack.append([])
            if len(stack) > MAX_PDDL_DEPTH:  # the readers below recurse once per level
                raise ModelError(where, f"PDDL expression nested more than {MAX_PDDL_DEPTH} deep",
                                 hint="simplify the formula")
        elif tok == ")":
            if len(stack) == 1:
                raise ModelError(where, "PDDL expression has an unmatched ')'")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok)
    if len(stack) != 1:
        raise ModelError(where, "PDDL expression has an unclosed '('")
    return stack[0]


def _pddl_body(reader: ExpressionReader, node: Node, where: str) -> SExpr | None:
    """Return the one s-expression of a PDDL expressionBody, None when empty."""
    body = reader.graph.value(node, EXPR.expressionBody)
    exprs = parse_sexpr(str(body or ""), where)
    if len(exprs) > 1:
        raise ModelError(where, "PDDL body holds several expressions", hint="wrap them in (and ...)")
    return exprs[0] if exprs and exprs[0] != [] else None


@dataclass
class _Pddl:
    """Resolve PDDL names against a scope and the graph's names."""

    names: Names
    scope: Scope
    where: str

    def condition(self, e: SExpr) -> m.Condition:
        if not isinstance(e, list) or not e or not isinstance(e[0], str):
            raise ModelError(self.where, f"expected a PDDL formula, found {_show(e)}")
        head, args = e[0].lower(), e[1:]
        if head == "and":
            return conjoin([self.condition(a) for a in args])
        if head == "or":
            parts = [self.condition(a) for a in args]
            return parts[0] if len(parts) == 1 else m.Or(tuple(parts))
        if head == "not" and len(args) == 1:
            return negate(self.condition(args[0]))
        if head in COMPARISONS:
            return self._compare(head, args)
        if head in ("imply", "exists", "forall", "when", "not"):
            raise UnsupportedError(self.where, f"PDDL operator {e[0]} (with {len(args)} arguments)",
                                   hint="use and, or, not, comparisons and atoms")
        return self.atom(e)

    def _compare(self, op: str, args: list[SExpr]) -> m.Condition:
        if len(args) != 2:
            raise ModelError(self.where, f"({op} ...) needs 2 arguments, has {len(args)}")
        return m.Compare(COMPARISONS[op], self.term(args[0]), self.term(args[1]))

    def atom(self, e: SExpr) -> m.Atom:
        """Read `(pred args)` or `(finished Process args)`."""
        if not isinstance(e, list) or not e or not isinstance(e[0], str):
            raise ModelError(self.where, f"expected a PDDL atom, found {_show(e)}")
        if e[0].lower() == "finished":
            return self._finished(e)
        name = e[0]
        uri, arity = _unique(self.where, "predicate", name, self.names.predicates,
                              self.scope.owner)
        args = [self.term(a) for a in e[1:]]
        if len(args) != arity:
            kind = "class" if arity == 1 else "property"
            raise ModelError(self.where, f"{name} is a {kind}: it takes {arity} argument(s), "
                                         f"given {len(args)}")
        return m.Atom(uri, tuple(args))

    def _finished(self, e: list) -> m.Atom:
        """Read `(finished Process args...)` into a FINISHED atom."""
        if len(e) < 2 or not isinstance(e[1], str):
            raise ModelError(self.where, "(finished ...) needs a process name")
        process = _unique(self.where, "process", e[1], self.names.processes, self.scope.owner)
        return m.Atom(m.FINISHED, (m.Const(str(process)),) + tuple(self.term(a) for a in e[2:]))

    def term(self, e: SExpr) -> m.Term:
        """Read `?param`, a number, a "string" or an individual's local name."""
        if isinstance(e, list):
            raise ModelError(self.where, f"expected a term, found {_show(e)}")
        if e.startswith("?"):
            param = self.scope.by_name(e[1:])
            if param is None:
                raise ModelError(self.where, f"{e} is not a parameter of {self.scope.owner}",
                                 hint="name an input, output or local by its local name")
            return param.var
        if e.startswith('"'):
            return m.Const(e.strip('"'), m.XSD + "string")
        number = _number(e)
        if number is not None:
            return number
        return m.Const(str(_unique(self.where, "individual", e, self.names.individuals,
                                         self.scope.owner)))

    def effects(self, e: SExpr | None) -> tuple[m.Effect, ...]:
        """Read a conjunction of literals: atoms and (not atom)."""
        if e is None:
            return ()
        if isinstance(e, list) and e and isinstance(e[0], str) and e[0].lower() == "and":
            return tuple(eff for part in e[1:] for eff in self.effects(part))
        head = e[0].lower() if isinstance(e, list) and e and isinstance(e[0], str) else ""
        if head == "not" and len(e) == 2:
            return (m.Effect(self.atom(e[1]), positive=False),)
        if head in NOT_EFFECTS:
            raise ModelError(self.where, f"not a valid effect: {_show(e)}",
                             hint="effects are conjunctions of atoms and (not atom)")
        return (m.Effect(self.atom(e)),)


def _number(token: str) -> m.Const | None:
    """Read an integer or decimal PDDL constant, else None."""
    for kind, datatype in ((int, "integer"), (float, "decimal")):
        try:
            return m.Const(kind(token), m.XSD + datatype)
        except ValueError:
            continue
    return None


def _show(e: SExpr) -> str:
    return e if isinstance(e, str) else "(" + " ".join(_show(x) for x in e) + ")"


def _pddl_condition(reader: ExpressionReader, node: Node, scope: Scope, where: str) -> m.Condition:
    """Read a PDDL-string condition (empty body: TRUE)."""
    body = _pddl_body(reader, node, where)
    return m.TRUE if body is None else _Pddl(reader.names, scope, where).condition(body)


def _pddl_effects(reader: ExpressionReader, node: Node, scope: Scope,
                  where: str) -> tuple[m.Effect, ...]:
    """Read a PDDL-string effect."""
    return _Pddl(reader.names, scope, where).effects(_pddl_body(reader, node, where))


# ----------------------------------------------------------- registry ------
@dataclass(frozen=True)
class Language:
    """How to read conditions and effects written in one expression language."""

    condition: Callable[[ExpressionReader, Node, Scope, str], m.Condition]
    effects: Callable[[ExpressionReader, Node, Scope, str], tuple[m.Effect, ...]]


LANGUAGES: dict[str, Language] = {
    "SWRL": Language(_swrl_condition, _swrl_effects),
    "PDDL": Language(_pddl_condition, _pddl_effects),
}
