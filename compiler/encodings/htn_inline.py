"""Which composites the HTN encoding flattens, and the renaming that inlines one.

Fewer task levels make aries' encoding smaller and its first plan come
sooner. Two rewrites, both meaning-preserving:
- merge: a composite whose body is a Choice, If-Then-Else or loop gets that
  node's methods as its own (no task in between). The composite's
  preconditions then hold when the node starts, which is when the composite
  starts; a loop re-tests them every round, so they must be static there.
- inline: a Perform of a composite with one method puts that method's
  subtasks into the caller's method. Its preconditions move to the caller's
  start, so only composites whose preconditions are static (no action
  changes their fluents) are inlined; recursive ones, ones with a Split
  (whose successors would stop waiting), ones fixing an output to a
  constant and ones holding a Choice, If-Then-Else or loop never are (that
  node's task is made once, over the first copy's interface, and a second
  copy bound differently would call it with the wrong variables: the
  hospital round then had no plan).
Every inlined copy gets variables of its own (`renaming`), so one composite
performed twice in one body inlines twice.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import unified_planning.shortcuts as ups

from compiler import model as m
from compiler.encodings.common import Builder
from compiler.encodings.conditions import condition_expr, condition_vars
from compiler.encodings.scan import output_bindings, performed, reachable

MERGED = (m.Choice, m.IfThenElse, m.RepeatWhile, m.RepeatUntil)
LOOPS = (m.RepeatWhile, m.RepeatUntil)
Renaming = Callable[[m.Var], m.Term]


class InlinePolicy:
    """Decides merge/inline per composite (once); build after every action exists."""

    def __init__(self, model: m.ProcessModel, b: Builder, root: str, problem: Any) -> None:
        self.model, self.b, self.root = model, b, root
        self.modified = _modified_fluents(problem)
        self._merges: dict[str, bool] = {}
        self._inlines: dict[str, bool] = {}
        self._copies = itertools.count()

    def merges(self, proc: m.CompositeProcess) -> bool:
        """Whether the composite takes its body node's methods as its own."""
        if proc.uri not in self._merges:
            node = proc.body
            self._merges[proc.uri] = isinstance(node, MERGED) and (
                not isinstance(node, LOOPS) or self.static_preconditions(proc))
        return self._merges[proc.uri]

    def inlines(self, proc: m.CompositeProcess) -> bool:
        """Whether Performs of the composite are inlined into their caller's method."""
        if proc.uri not in self._inlines:
            self._inlines[proc.uri] = (
                proc.uri != self.root and proc.body is not None and not self.merges(proc)
                and not any(isinstance(c, (m.Split, *MERGED)) for c in m.walk(proc.body))
                and all(isinstance(t, m.Var) for _, t in output_bindings(proc))
                and not self._recursive(proc) and self.static_preconditions(proc))
        return self._inlines[proc.uri]

    def static_preconditions(self, proc: m.CompositeProcess) -> bool:
        """Whether no action changes what the composite's preconditions (and classes) test."""
        classes = [self.b.class_fluent(p.type).name for p in proc.parameters if self.b.is_narrow(p.type)]
        return not (set(classes) & self.modified) and not (self._fluents(proc.preconditions) & self.modified)

    def _fluents(self, cond: m.Condition) -> set[str]:
        """Names of the fluents a condition reads (built over placeholder parameters)."""
        scope = {v.id: ups.Parameter(f"x{i}", self.b.utype(self.b.kind_of_class(v.type)))
                 for i, v in enumerate(condition_vars(cond))}
        expr = condition_expr(self.b, cond, scope)
        env = expr.environment
        return {f.fluent().name for f in env.free_vars_extractor.get(expr)}

    def _recursive(self, proc: m.CompositeProcess) -> bool:
        return any(proc.uri in {p.uri for p in reachable(self.model, c)} for c in performed(proc))

    def renaming(self, perform: m.Perform, proc: m.CompositeProcess) -> tuple[Renaming, set[str]]:
        """Variables of one inlined copy: parameters become the Perform's terms, the rest fresh.

        Also returns the ids of the caller's variables the copy is bound to
        (they are fixed from outside for the copy's own choice/loop tasks).
        """
        tag = f"@{next(self._copies)}"
        bound = dict(perform.args)
        params = {p.var: bound.get(p.uri, m.Var(p.uri + tag, p.type)) for p in proc.parameters}
        alias = {t: proc.parameter(u).var for r in proc.results if r.condition == m.TRUE
                 for u, t in r.outputs if isinstance(t, m.Var)}

        def rename(v: m.Var) -> m.Term:
            v = alias.get(v, v)
            return params[v] if v in params else m.Var(v.id + tag, v.type)

        return rename, {t.id for t in params.values() if isinstance(t, m.Var)}


def _modified_fluents(problem: Any) -> set[str]:
    """Fluents some action's effect (conditional ones included) may change."""
    return {e.fluent.fluent().name for a in problem.actions
            for effs in _effect_lists(a) for e in effs}


def _effect_lists(action: Any) -> list[list[Any]]:
    if hasattr(action, "effects") and isinstance(action.effects, dict):
        return list(action.effects.values())  # durative: timing -> effects
    return [action.effects]


def rename_construct(c: m.Construct, f: Renaming) -> m.Construct:
    """The same construct tree (same URIs) with every variable replaced by `f(var)`."""
    sub = _term(f)
    if isinstance(c, m.Perform):
        return m.Perform(c.uri, c.process, tuple((u, sub(t)) for u, t in c.args))
    if isinstance(c, m.LIST_CONSTRUCTS):
        return type(c)(c.uri, tuple(rename_construct(x, f) for x in c.children))
    if isinstance(c, m.IfThenElse):
        return m.IfThenElse(c.uri, m.map_terms(c.condition, sub), _opt(c.then, f), _opt(c.orelse, f))
    if isinstance(c, LOOPS):
        return type(c)(c.uri, m.map_terms(c.condition, sub), _opt(c.body, f))
    return c


def _opt(c: m.Construct | None, f: Renaming) -> m.Construct | None:
    return None if c is None else rename_construct(c, f)


def _term(f: Renaming) -> Callable[[m.Term], m.Term]:
    return lambda t: f(t) if isinstance(t, m.Var) else t
