"""Expand the goal program into a tree of node instances (composites inlined).

Shared by the flat and classical encodings. Every composite Perform gets its
own copy of the composite's variables (renamed with an instance prefix); a
composite that performs itself cannot be inlined.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from compiler import model as m
from compiler.encodings.scan import output_bindings
from compiler.errors import UnsupportedError
from compiler.names import sanitize

Subst = dict[str, m.Term]  # var id -> term in the expanded program


@dataclass(eq=False)  # identity: nodes are keys of memo tables
class Node:
    """One construct instance of the expanded program."""

    id: int
    kind: str  # perform, sequence, split, splitjoin, choice, anyorder, if, while, until
    construct: m.Construct
    path: tuple[str, ...]  # construct URIs from the goal down to this node
    children: list[Node] = field(default_factory=list)
    parent: Node | None = None
    process: m.AtomicProcess | None = None  # perform nodes
    args: dict[str, m.Term] = field(default_factory=dict)  # perform: parameter URI -> term
    condition: m.Condition = m.TRUE  # if / while / until
    has_else: bool = False

    @property
    def tag(self) -> str:
        return f"n{self.id}_{sanitize(self.construct.uri)}"[:60]


KINDS = {m.Sequence: "sequence", m.Split: "split", m.SplitJoin: "splitjoin", m.Choice: "choice",
         m.AnyOrder: "anyorder", m.IfThenElse: "if", m.RepeatWhile: "while",
         m.RepeatUntil: "until"}


class Expander:
    """Builds the node tree; `root` is the expanded goal."""

    def __init__(self, model: m.ProcessModel) -> None:
        self.model = model
        self.nodes: list[Node] = []
        self._stack: list[str] = []
        self._instances = 0

    def expand_goal(self, goal: m.Goal) -> Node:
        proc = self.model.process(goal.process)
        subst: Subst = {p.uri: p.var for p in proc.parameters}
        if isinstance(proc, m.AtomicProcess):
            perform = m.Perform(proc.uri + "#goal", proc.uri, tuple(subst.items()))
            return self._node(perform, (), subst, None)
        return self._composite(proc, subst, (), None)

    def _composite(self, proc: m.CompositeProcess, subst: Subst, path: tuple[str, ...],
                   parent: Node | None) -> Node:
        if proc.uri in self._stack:
            raise UnsupportedError(proc.uri, "recursive composite in a flat encoding",
                                   "use --encoding htn")
        self._stack.append(proc.uri)
        for param, term in output_bindings(proc):  # withOutput: inner variable = the output
            if isinstance(term, m.Var):
                subst[term.id] = subst.get(param.uri, param.var)
        body = proc.body if proc.body is not None else m.Sequence(proc.uri + "#empty")
        node = self._node(body, path, subst, parent)
        self._stack.pop()
        return node

    def _node(self, c: m.Construct, path: tuple[str, ...], subst: Subst,
              parent: Node | None) -> Node:
        if isinstance(c, m.Perform):
            proc = self.model.process(c.process)
            if isinstance(proc, m.CompositeProcess):
                return self._composite(proc, self._bind(proc, c, subst), path + (c.uri,), parent)
        node = Node(len(self.nodes), KINDS.get(type(c), "perform"), c, path + (c.uri,),
                    parent=parent)
        self.nodes.append(node)
        if isinstance(c, m.Perform):
            node.process = self.model.process(c.process)  # type: ignore[assignment]
            node.args = {u: substitute(t, subst) for u, t in c.args}
        if isinstance(c, (m.IfThenElse, m.RepeatWhile, m.RepeatUntil)):
            node.condition = substitute_cond(c.condition, subst)
            node.has_else = isinstance(c, m.IfThenElse) and c.orelse is not None
        node.children = [self._node(x, node.path, subst, node) for x in m.children(c)]
        return node

    def _bind(self, proc: m.CompositeProcess, perform: m.Perform, outer: Subst) -> Subst:
        """Fresh instance variables for the composite, bound to the Perform's terms."""
        self._instances += 1
        prefix = f"i{self._instances}:"
        inner: Subst = _Fresh(prefix)
        for p in proc.parameters:
            term = dict(perform.args).get(p.uri)
            inner[p.uri] = substitute(term, outer) if term is not None else \
                m.Var(prefix + p.uri, p.type)
        return inner


class _Fresh(dict):
    """A substitution that renames unknown variables with the instance prefix."""

    def __init__(self, prefix: str) -> None:
        super().__init__()
        self.prefix = prefix


def substitute(term: m.Term, subst: Subst) -> m.Term:
    if isinstance(term, m.Const):
        return term
    if term.id in subst:
        return subst[term.id]
    prefix = getattr(subst, "prefix", "")
    return m.Var(prefix + term.id, term.type)


def substitute_cond(cond: m.Condition, subst: Subst) -> m.Condition:
    return m.map_terms(cond, lambda t: substitute(t, subst))
