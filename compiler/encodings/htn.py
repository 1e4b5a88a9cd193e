"""htn: a HierarchicalProblem with durative actions (HDDL).

Each composite is a task with one method for its body. Sequence, Split,
Split-Join, Any-Order and Performs are inlined into the enclosing method as a
partial order; Choice, If-Then-Else and the loops get a task of their own
(one method per alternative/case). A composite whose body is such a node
takes the node's methods itself, and composites with static preconditions
are inlined where they are performed (htn_inline.py): fewer levels for
aries. Method names carry the construct and `CompiledProblem.subtask_paths`
maps every subtask back to its constructs.
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Callable
from typing import Any

import unified_planning.shortcuts as ups
from unified_planning.model.htn import HierarchicalProblem, Task

from compiler import model as m
from compiler.encodings.actions import action_spec, durative
from compiler.encodings.base import ActionInfo, CompiledProblem, Encoding
from compiler.encodings.common import Builder
from compiler.encodings.conditions import dnf
from compiler.encodings.depth import min_depth
from compiler.encodings.fastnames import index_names
from compiler.encodings.htn_inline import InlinePolicy
from compiler.encodings.htn_methods import MethodBuilder, VarNames
from compiler.encodings.scan import (
    any_order_owners,
    finished_any_needed,
    goal_process,
    instances,
    interface_vars,
    occurrences,
    output_bindings,
)
from compiler.encodings.scan import reachable as reachable_procs
from compiler.names import NameTable, sanitize

log = logging.getLogger(__name__)
NODE_TASKS = (m.Choice, m.IfThenElse, m.RepeatWhile, m.RepeatUntil)
MAX_LOCKS = 16  # lock objects per Any-Order: at most this many of its instances run at once


class HtnEncoding(Encoding):
    name = "htn"
    file_extension = "hddl"

    def compile(self, model: m.ProcessModel, goal: m.Goal) -> CompiledProblem:
        return _HtnCompiler(model, goal).run()


class _HtnCompiler:
    """One compilation: builds actions, tasks and methods into one problem."""

    def __init__(self, model: m.ProcessModel, goal: m.Goal) -> None:
        self.model, self.goal = model, goal
        self.names = NameTable()
        self.problem = index_names(HierarchicalProblem(sanitize(goal.process)))
        self.b = Builder(model, self.problem, self.names)
        self.cp = CompiledProblem("htn", self.problem, self.names, tick=model.world.tick)
        self.vars = VarNames()
        self.actions: dict[str, Any] = {}  # process URI -> action
        self.tasks: dict[str, Task] = {}  # process or construct URI -> task
        self.specs: dict[str, Any] = {}
        self.lock_type: Any = None  # UP type of Any-Order locks, made on first use

    def run(self) -> CompiledProblem:
        root = goal_process(self.model, self.goal)
        procs = reachable_procs(self.model, root.uri)
        self.runs = instances(self.model, root.uri, MAX_LOCKS)
        self.owners = any_order_owners(self.model)
        finished_any = finished_any_needed(procs)
        for p in procs:
            if isinstance(p, m.AtomicProcess):
                self._add_action(p, finished_any)
        self.policy = InlinePolicy(self.model, self.b, root.uri, self.problem)
        for p in procs:
            if isinstance(p, m.CompositeProcess) and not self.policy.inlines(p):
                self.composite_task(p)
        self._goal_network(root)
        self.b.finalize()
        self.problem.add_quality_metric(ups.MinimizeMakespan())
        return self._finish(procs)

    def _finish(self, procs: list) -> CompiledProblem:
        cp = self.cp
        cp.objective, cp.consts, cp.travel = "makespan", self.b.consts, self.b.travel
        cp.min_depth = min_depth(self.problem)
        cp.stats = {"actions": len(self.problem.actions), "tasks": len(self.problem.tasks),
                    "methods": len(self.problem.methods), "fluents": len(self.problem.fluents),
                    "objects": len(self.problem.all_objects)}
        n_atomic = sum(isinstance(p, m.AtomicProcess) for p in procs)
        log.info("htn: %d atomic processes -> %d actions, %d tasks, %d methods, depth >= %d", n_atomic,
                 cp.stats["actions"], cp.stats["tasks"], cp.stats["methods"], cp.min_depth)
        return cp

    # ------------------------------------------------------------ actions --
    def _add_action(self, proc: m.AtomicProcess, finished_any: set[str]) -> None:
        spec = action_spec(self.b, proc, finished_any)
        name = self.names.fresh(proc.name, "action", proc.uri)
        act = durative(self.b, spec, name)
        self.problem.add_action(act)
        self.actions[proc.uri], self.specs[proc.uri] = act, spec
        self.cp.actions[name] = ActionInfo(proc.uri, tuple(spec.param_uris), spec.robot_index,
                                           spec.ticks, spec.travel)

    def control_action(self, base: str, uri: str, pre: list, start: list, end: list,
                       params: tuple[Any, ...] = ()) -> Any:
        """A zero-duration bookkeeping action (lock acquire/release); decode drops it."""
        name = self.names.fresh(base, "action", uri)
        act = ups.DurativeAction(name, {p.name: p.type for p in params})
        act.set_fixed_duration(0)
        for c in pre:
            act.add_condition(ups.StartTiming(), c)
        for f, v in start:
            act.add_effect(ups.StartTiming(), f, v)
        for f, v in end:
            act.add_effect(ups.EndTiming(), f, v)
        self.problem.add_action(act)
        self.cp.actions[name] = ActionInfo(None)
        return act

    # -------------------------------------------------------------- tasks --
    def new_task(self, base: str, uri: str, params: list[Any]) -> Task:
        name = self.names.fresh(base, "task", uri)
        task = Task(name, params)
        self.problem.add_task(task)
        self.tasks[uri] = task
        return task

    def method(self, base: str, uri: str, task: Task, args: list[Any]) -> MethodBuilder:
        return MethodBuilder(self, self.names.fresh(base, "method", uri), task, args)

    def composite_task(self, proc: m.CompositeProcess) -> Task:
        """The task of a composite, with one method for its body (made once).

        A merged composite instead gets its body node's methods, each with
        the composite's own preconditions (paths then start at the node).
        """
        if proc.uri in self.tasks:
            return self.tasks[proc.uri]
        params = [self.vars.param(self.b, p.var) for p in proc.parameters]
        task = self.new_task(proc.name, proc.uri, params)
        fixed = {p.uri for p in proc.parameters} | {
            t.id for _, t in output_bindings(proc) if isinstance(t, m.Var)}
        ctx = _Context(occurrences(proc.body) if proc.body is not None else Counter(), fixed)
        node = proc.body
        if node is not None and self.policy.merges(proc):
            def make(tag: str) -> MethodBuilder:
                return self.composite_method(proc, task, f"m_{sanitize(node.uri)}_{tag}", node.uri)

            iface = [p.var for p in proc.parameters]
            _NODE_BUILDERS[type(node)](self, node, task, iface, ctx, make, (node.uri,))
            return task
        mb = self.composite_method(proc, task, "m_" + proc.name, proc.uri)
        if node is not None:
            mb.emit(node, set(), (), ctx)
        mb.commit()
        return task

    def composite_method(self, proc: m.CompositeProcess, task: Task, name: str,
                         uri: str) -> MethodBuilder:
        """A method for a composite's task: its class checks, preconditions and output aliases."""
        mb = self.method(name, uri, task, [p.var for p in proc.parameters])
        for p in proc.parameters:
            if self.b.is_narrow(p.type):
                mb.precondition(self.b.class_fluent(p.type)(mb.param_for(p.var)))
        mb.precondition_of(proc.preconditions)
        self._bind_outputs(proc, mb)
        return mb

    def _bind_outputs(self, proc: m.CompositeProcess, mb: MethodBuilder) -> set[str]:
        """withOutput: the inner variable is the output parameter; a constant fixes it."""
        aliased = set()
        for param, term in output_bindings(proc):
            if isinstance(term, m.Var):
                mb.scope[term.id] = mb.param_for(param.var)
                aliased.add(term.id)
            else:
                mb.precondition(ups.Equals(mb.param_for(param.var), self.b.obj(term)))
        return aliased

    # -------------------------------------------------------------- goal ---
    def _goal_network(self, root: m.AtomicProcess | m.CompositeProcess) -> None:
        tn, given = self.problem.task_network, dict(self.goal.inputs)
        if isinstance(root, m.CompositeProcess):
            target, uris = self.composite_task(root), [p.uri for p in root.parameters]
            types = [p.type for p in root.parameters]
        else:
            target = self.actions[root.uri]
            uris, types = list(self.specs[root.uri].param_uris), [None] * len(target.parameters)
        args = []
        for uri, utype, param in zip(uris, types, target.parameters, strict=True):
            if uri in given:
                args.append(self.b.obj(given[uri]))  # type: ignore[arg-type]
            else:
                args.append(tn.add_variable(self.vars.fresh_name(param.name), param.type))
            if uri in given and utype and self.b.is_narrow(utype):
                log.debug("goal input %s is fixed; class not checked", uri)
        tn.add_subtask(target, *args, ident="goal")
        self.cp.subtask_paths[("", "goal")] = ()

    # ------------------------------------------------------ construct tasks --
    def node_task(self, node: m.Construct, ctx: _Context) -> tuple[Task, list[m.Var]]:
        """The task of a Choice/If/loop node, its methods built on first use."""
        iface = interface_vars(node, ctx.total, ctx.fixed)
        if node.uri in self.tasks:
            return self.tasks[node.uri], iface
        base = sanitize(node.uri)
        task = self.new_task("t_" + base, node.uri,
                             [self.vars.param(self.b, v) for v in iface])

        def make(tag: str) -> MethodBuilder:
            return self.method(f"m_{base}_{tag}", node.uri, task, iface)

        _NODE_BUILDERS[type(node)](self, node, task, iface, ctx, make, ())
        return task, iface

    def lock_actions(self, node: m.AnyOrder) -> tuple[Any, Any, Any]:
        """Acquire/release of an Any-Order lock ?l, and the lock type (made once per construct).

        Every instance of the construct (e.g. two Performs of its composite)
        holds a lock of its own: the method inlining it takes ?l as a parameter,
        from a pool of one lock object per instance that may run at once.
        """
        key = node.uri + "#lock"
        if key not in self.actions:
            ltype = self._lock_type()
            for i in range(self.runs.get(self.owners.get(node.uri, ""), 1)):
                name = self.names.fresh(f"lock_{sanitize(node.uri)}_{i}", "object", node.uri)
                self.problem.add_object(name, ltype)
            lock = ups.Parameter("l", ltype)
            busy = self.b.fluent(("lock", node.uri), "busy_" + sanitize(node.uri), node.uri,
                                 (ltype.name,))
            acq = self.control_action("acquire_" + sanitize(node.uri), node.uri,
                                      [ups.Not(busy(lock))], [(busy(lock), ups.TRUE())], [], (lock,))
            rel = self.control_action("release_" + sanitize(node.uri), node.uri, [], [],
                                      [(busy(lock), ups.FALSE())], (lock,))
            self.actions[key] = (acq, rel, ltype)
        return self.actions[key]

    def _lock_type(self) -> Any:
        if self.lock_type is None:
            name = self.names.fresh("lock", "type", "kind:lock")
            self.b.types[name] = self.lock_type = ups.UserType(name)
        return self.lock_type


class _Context:
    """Variable use within one composite body: totals and the composite's own parameters."""

    def __init__(self, total: Counter[m.Var], fixed: set[str]) -> None:
        self.total, self.fixed = total, fixed


MakeMethod = Callable[[str], MethodBuilder]  # method-name tag -> a new method of the node's task


def _case_methods(make: MakeMethod, cond: m.Condition, tag: str) -> list[MethodBuilder]:
    """One method per DNF case of `cond` (an empty case list means no method)."""
    out = []
    for i, case in enumerate(dnf(cond)):
        mb = make(f"{tag}{i}")
        for lit in case:
            mb.precondition_of(lit)
        out.append(mb)
    return out


def _build_choice(hc: _HtnCompiler, node: m.Choice, task: Task, iface: list, ctx: _Context,
                  make: MakeMethod, prefix: tuple[str, ...]) -> None:
    for i, child in enumerate(node.children):
        mb = make(f"c{i}")
        mb.emit(child, set(), prefix, ctx)
        mb.commit()


def _build_if(hc: _HtnCompiler, node: m.IfThenElse, task: Task, iface: list, ctx: _Context,
              make: MakeMethod, prefix: tuple[str, ...]) -> None:
    for cond, branch, tag in ((node.condition, node.then, "then"),
                              (m.Not(node.condition), node.orelse, "else")):
        for mb in _case_methods(make, cond, tag):
            if branch is not None:
                mb.emit(branch, set(), prefix, ctx)
            mb.commit()


def _build_while(hc: _HtnCompiler, node: m.RepeatWhile, task: Task, iface: list, ctx: _Context,
                 make: MakeMethod, prefix: tuple[str, ...]) -> None:
    """[cond] body + the task again (its methods add `prefix` themselves), [not cond] done."""
    for mb in _case_methods(make, node.condition, "loop"):
        lasts = mb.emit(node.body, set(), prefix, ctx) if node.body is not None else set()
        mb.subtask(task, [mb.param_for(v) for v in iface], lasts, ())
        mb.commit()
    for mb in _case_methods(make, m.Not(node.condition), "exit"):
        mb.commit()


def _build_until(hc: _HtnCompiler, node: m.RepeatUntil, task: Task, iface: list, ctx: _Context,
                 make: MakeMethod, prefix: tuple[str, ...]) -> None:
    """Body, then a test task: [cond] done, [not cond] body + test again."""
    test = hc.new_task("t_" + sanitize(node.uri) + "_test", node.uri + "#test",
                       [hc.vars.param(hc.b, v) for v in iface])

    def make_test(tag: str) -> MethodBuilder:
        return hc.method(f"m_{sanitize(node.uri)}_{tag}", node.uri, test, iface)

    first = make("first")
    lasts = first.emit(node.body, set(), prefix, ctx) if node.body is not None else set()
    first.subtask(test, [first.param_for(v) for v in iface], lasts, prefix)
    first.commit()
    for mb in _case_methods(make_test, node.condition, "exit"):
        mb.commit()
    for mb in _case_methods(make_test, m.Not(node.condition), "again"):
        lasts = mb.emit(node.body, set(), (), ctx) if node.body is not None else set()
        mb.subtask(test, [mb.param_for(v) for v in iface], lasts, ())
        mb.commit()


_NODE_BUILDERS = {m.Choice: _build_choice, m.IfThenElse: _build_if,
                  m.RepeatWhile: _build_while, m.RepeatUntil: _build_until}
