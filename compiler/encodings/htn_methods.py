"""Building one HTN method: parameters from variables, subtasks, and the partial order.

`MethodBuilder.emit` inlines a construct into the method and returns the
subtasks its successors must wait for (the Split rule: a Split's children do
not delay its successors, so it returns its own predecessors).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from unified_planning.model import Parameter
from unified_planning.model.htn import Method

from compiler import model as m
from compiler.encodings.conditions import condition_expr, condition_vars
from compiler.encodings.htn_inline import rename_construct
from compiler.encodings.scan import occurrences
from compiler.names import sanitize

if TYPE_CHECKING:
    from compiler.encodings.common import Builder
    from compiler.encodings.htn import _Context, _HtnCompiler

Idents = set[str]


class VarNames:
    """One parameter name per model variable, unique in the whole problem."""

    def __init__(self) -> None:
        self._names: dict[str, str] = {}
        self._taken: set[str] = set()

    def fresh_name(self, base: str) -> str:
        stem = sanitize(base.replace("/", "_"))
        name, n = stem, 1
        while name in self._taken:
            n += 1
            name = f"{stem}_{n}"
        self._taken.add(name)
        return name

    def name(self, var: m.Var) -> str:
        if var.id not in self._names:
            self._names[var.id] = self.fresh_name(var.id)
        return self._names[var.id]

    def param(self, b: Builder, var: m.Var) -> Parameter:
        return Parameter(self.name(var), b.utype(b.kind_of_class(var.type)))


class MethodBuilder:
    """Collects one method's parameters, preconditions and subtasks; `commit` adds it."""

    def __init__(self, hc: _HtnCompiler, name: str, task: Any, task_vars: list[m.Var]) -> None:
        self.hc, self.b, self.name, self.task = hc, hc.b, name, task
        self.params: dict[str, Parameter] = {}  # parameter name -> parameter
        self.scope: dict[str, Parameter] = {}  # var id -> parameter
        self.task_args = [self.param_for(v) for v in task_vars]
        self.pre: list[Any] = []
        self.subtasks: list[tuple[str, Any, list[Any]]] = []
        self.order: list[tuple[str, str]] = []

    def param_for(self, var: m.Var) -> Parameter:
        if var.id not in self.scope:
            p = self.hc.vars.param(self.b, var)
            self.scope[var.id] = self.params[p.name] = p
        return self.scope[var.id]

    def fresh_param(self, base: str, utype: Any) -> Parameter:
        p = Parameter(self.hc.vars.fresh_name(base), utype)
        self.params[p.name] = p
        return p

    def precondition(self, expr: Any) -> None:
        if not expr.is_true():
            self.pre.append(expr)

    def precondition_of(self, cond: m.Condition) -> None:
        for v in condition_vars(cond):
            self.param_for(v)
        self.precondition(condition_expr(self.b, cond, self.scope))

    def subtask(self, target: Any, args: list[Any], preds: Idents, path: tuple[str, ...]) -> str:
        """Add a subtask ordered after `preds`; `path` is recorded for decoding."""
        ident = f"s{len(self.subtasks)}"
        self.subtasks.append((ident, target, args))
        self.order += [(p, ident) for p in sorted(preds)]
        self.hc.cp.subtask_paths[(self.name, ident)] = path
        return ident

    def commit(self) -> None:
        method = Method(self.name, list(self.params.values()))
        method.set_task(self.task, *self.task_args)
        for c in self.pre:
            method.add_precondition(c)
        made = {i: method.add_subtask(t, *a, ident=i) for i, t, a in self.subtasks}
        for a, b in self.order:
            method.set_ordered(made[a], made[b])
        self.hc.problem.add_method(method)

    # ------------------------------------------------------------ emitting --
    def emit(self, c: m.Construct, preds: Idents, path: tuple[str, ...], ctx: _Context) -> Idents:
        """Inline `c` after `preds`; return what successors wait for."""
        here = path + (c.uri,)
        if isinstance(c, m.Perform):
            return self._perform(c, preds, here)
        if isinstance(c, m.Sequence):
            for child in c.children:
                preds = self.emit(child, preds, here, ctx)
            return preds
        if isinstance(c, m.SplitJoin):
            return set().union(preds if not c.children else set(),
                               *(self.emit(x, preds, here, ctx) for x in c.children))
        if isinstance(c, m.Split):
            for child in c.children:
                self.emit(child, preds, here, ctx)
            return preds
        if isinstance(c, m.AnyOrder):
            return self._any_order(c, preds, here, ctx)
        task, iface = self.hc.node_task(c, ctx)
        return {self.subtask(task, [self.param_for(v) for v in iface], preds, here)}

    def _perform(self, c: m.Perform, preds: Idents, path: tuple[str, ...]) -> Idents:
        proc = self.hc.model.process(c.process)
        if isinstance(proc, m.CompositeProcess) and self.hc.policy.inlines(proc):
            return self._inline(c, proc, preds, path)
        if isinstance(proc, m.CompositeProcess):
            target = self.hc.composite_task(proc)
            uris: list[str | None] = [p.uri for p in proc.parameters]
        else:
            target = self.hc.actions[proc.uri]
            uris = list(self.hc.specs[proc.uri].param_uris)
        bound = dict(c.args)
        pairs = zip(uris, target.parameters, strict=True)
        args = [self._arg(bound.get(u) if u else None, p) for u, p in pairs]
        return {self.subtask(target, args, preds, path)}

    def _inline(self, c: m.Perform, proc: m.CompositeProcess, preds: Idents,
                path: tuple[str, ...]) -> Idents:
        """The composite's body in this method, over a fresh copy of its variables.

        Its (static) class checks and preconditions become this method's.
        """
        from compiler.encodings.htn import _Context

        rename, fixed = self.hc.policy.renaming(c, proc)
        for p in proc.parameters:
            if self.b.is_narrow(p.type):
                self.precondition(self.b.class_fluent(p.type)(self._term(rename(p.var))))
        self.precondition_of(m.map_terms(proc.preconditions,
                                         lambda t: rename(t) if isinstance(t, m.Var) else t))
        body = rename_construct(proc.body, rename)  # type: ignore[arg-type]
        return self.emit(body, preds, path, _Context(occurrences(body), fixed))

    def _term(self, term: m.Term) -> Any:
        return self.param_for(term) if isinstance(term, m.Var) else self.b.obj(term)

    def _arg(self, term: m.Term | None, param: Any) -> Any:
        if isinstance(term, m.Var):
            return self.param_for(term)
        if isinstance(term, m.Const):
            return self.b.obj(term)
        return self.fresh_param(param.name, param.type)

    def _any_order(self, c: m.AnyOrder, preds: Idents, path: tuple[str, ...],
                   ctx: _Context) -> Idents:
        """Each child between acquire and release of this instance's lock ?l."""
        acquire, release, ltype = self.hc.lock_actions(c)
        lock = self.fresh_param("lock", ltype) if c.children else None
        lasts: Idents = set()
        for child in c.children:
            acq = self.subtask(acquire, [lock], preds, path)
            done = self.emit(child, {acq}, path, ctx)
            lasts.add(self.subtask(release, [lock], done, path))
        return lasts or preds
