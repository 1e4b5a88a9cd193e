"""Program-counter encodings (flat, classical): node flags, control actions, one action per Perform.

Per node, 0-ary fluents say where the program is (`enabled_<n>`, `pending_<n>`,
`done_<n>`). Entering a node and finishing it are static effect sets
(`enable`, `cont`): a Sequence child's completion directly enables the next
child, so only Choice, branch/loop tests, Any-Order and joins need control
actions. Shared variables: a variable used by two or more steps (or a goal
input) gets `bound_<v>(?o)` and `set_<v>`; an instantaneous `bind_<v>(?o)`
fixes it once, and every step using it requires `bound_<v>(?param)`.
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections import Counter
from functools import cache
from typing import Any

import unified_planning.shortcuts as ups

from compiler import model as m
from compiler.encodings.actions import ActionSpec, Assign, action_spec
from compiler.encodings.base import ActionInfo, CompiledProblem
from compiler.encodings.common import Builder
from compiler.encodings.conditions import condition_expr, condition_vars, dnf, term_expr
from compiler.encodings.fastnames import index_names
from compiler.encodings.program import Expander, Node
from compiler.encodings.scan import finished_any_needed, goal_process, reachable
from compiler.names import NameTable, sanitize

log = logging.getLogger(__name__)
T, F = ups.TRUE, ups.FALSE


class PcCompiler(ABC):
    """One compilation of the goal program into a program-counter Problem."""

    def __init__(self, encoding: str, model: m.ProcessModel, goal: m.Goal) -> None:
        self.encoding, self.model, self.goal = encoding, model, goal
        self.names = NameTable()
        self.problem = index_names(ups.Problem(sanitize(goal.process)))
        self.b = Builder(model, self.problem, self.names)
        self.cp = CompiledProblem(encoding, self.problem, self.names, tick=model.world.tick)
        self.specs: dict[str, ActionSpec] = {}
        self.shared: dict[str, m.Var] = {}  # var id -> var with bound_/set_ fluents
        self.enable, self.cont = cache(self._enable), cache(self._cont)

    # ------------------------------------- hooks of the flat and classical encodings --
    @abstractmethod
    def perform_action(self, n: Node, spec: ActionSpec, pre: list[Any], start: list[Assign],
                       end: list[Assign]) -> None:
        raise NotImplementedError

    @abstractmethod
    def set_objective(self) -> None:
        raise NotImplementedError

    # ---------------------------------------------------------------- run --
    def run(self) -> CompiledProblem:
        root_proc = goal_process(self.model, self.goal)
        procs = reachable(self.model, root_proc.uri)
        self.finished_any = finished_any_needed(procs)
        expander = Expander(self.model)
        self.root = expander.expand_goal(self.goal)
        self._find_shared(expander.nodes, root_proc)
        for n in expander.nodes:
            _NODE_ACTIONS[n.kind](self, n)
        self._bindings()
        self._init_and_goal(expander.nodes)
        self.b.finalize()
        self.set_objective()
        return self._finish(procs, len(expander.nodes))

    def _finish(self, procs: list, n_nodes: int) -> CompiledProblem:
        cp, p = self.cp, self.problem
        cp.consts, cp.travel = self.b.consts, self.b.travel
        cp.stats = {"actions": len(p.actions), "tasks": 0, "methods": 0, "nodes": n_nodes,
                    "fluents": len(p.fluents), "objects": len(p.all_objects)}
        atomic = sum(isinstance(x, m.AtomicProcess) for x in procs)
        log.info("%s: %d atomic processes -> %d actions, %d program nodes", self.encoding,
                 atomic, cp.stats["actions"], n_nodes)
        return cp

    # -------------------------------------------------------------- flags --
    def flag(self, n: Node, what: str) -> Any:
        return self.b.fluent(("pc", n.id, what), f"{what}_{n.tag}", n.construct.uri, ())()

    def _enable(self, n: Node) -> tuple[Assign, ...]:
        """Effects that start node `n`."""
        kids = n.children
        if n.kind == "sequence":
            return self.enable(kids[0]) if kids else self.cont(n)
        if n.kind in ("splitjoin", "split"):
            started = tuple(a for k in kids for a in self.enable(k))
            pend = tuple(a for k in kids
                         for a in ((self.flag(k, "pending"), T()), (self.flag(k, "clear"), F())))
            rest = self.cont(n) if n.kind == "split" or not kids else ()
            return started + pend + rest
        if n.kind == "anyorder":
            return tuple((self.flag(k, "pending"), T()) for k in kids) or self.cont(n)
        if n.kind == "until":
            return self.enable(kids[0]) if kids else ((self.flag(n, "test"), T()),)
        return ((self.flag(n, "enabled"), T()),)

    def _cont(self, n: Node) -> tuple[Assign, ...]:
        """Effects when node `n` completes (what its parent does next)."""
        parent = n.parent
        if parent is None:
            return ((self.flag(n, "done"), T()),)
        if parent.kind == "sequence":
            i = parent.children.index(n)
            nxt = parent.children[i + 1] if i + 1 < len(parent.children) else None
            return self.enable(nxt) if nxt is not None else self.cont(parent)
        if parent.kind in ("splitjoin", "split"):
            return ((self.flag(n, "pending"), F()), (self.flag(n, "clear"), T()), (self.flag(n, "done"), T()))
        if parent.kind == "anyorder":
            return ((self.flag(parent, "busy"), F()), (self.flag(n, "done"), T()))
        if parent.kind == "while":
            return ((self.flag(parent, "enabled"), T()),)
        if parent.kind == "until":
            return ((self.flag(parent, "test"), T()),)
        return self.cont(parent)  # choice, if

    # ---------------------------------------------------------- variables --
    def _find_shared(self, nodes: list[Node], root: m.Process) -> None:
        """Variables used in two or more places, or goal parameters, need binding fluents."""
        counts: Counter[m.Var] = Counter()
        for n in nodes:
            counts.update(t for t in n.args.values() if isinstance(t, m.Var))
            counts.update(condition_vars(n.condition))
        goal_ids = {p.uri for p in root.parameters}
        for v, k in counts.items():
            if k >= 2 or v.id in goal_ids:
                self.shared[v.id] = v

    def bound(self, v: m.Var) -> Any:
        kind = self.b.kind_of_class(v.type)
        return self.b.fluent(("bound", v.id), "bound_" + v.id.replace("/", "_"), v.id, (kind,))

    def is_set(self, v: m.Var) -> Any:
        return self.b.fluent(("set", v.id), "set_" + v.id.replace("/", "_"), v.id, ())()

    def term_pre(self, term: m.Term, param: Any) -> Any:
        """Precondition tying an action parameter to the program term it stands for."""
        if isinstance(term, m.Const):
            return ups.Equals(param, self.b.obj(term))
        if term.id in self.shared:
            return self.bound(term)(param)
        return ups.TRUE()

    def _bindings(self) -> None:
        given = dict(self.goal.inputs)
        for v in self.shared.values():
            if v.id in given:
                continue
            o = ups.Parameter("o", self.b.utype(self.b.kind_of_class(v.type)))
            pre = [ups.Not(self.is_set(v))]
            if self.b.is_narrow(v.type):
                pre.append(self.b.class_fluent(v.type)(o))
            self.control("bind_" + v.id.replace("/", "_"), v.id, pre,
                         [(self.is_set(v), T()), (self.bound(v)(o), T())], [o])

    def _init_and_goal(self, nodes: list[Node]) -> None:
        given = dict(self.goal.inputs)
        for v in self.shared.values():
            if v.id in given:
                self.problem.set_initial_value(self.is_set(v), True)
                self.problem.set_initial_value(self.bound(v)(term_expr(self.b, given[v.id], {})),
                                               True)
        # a Split child ends clear (never started, or finished): a positive goal, since fast-downward
        # multiplies a negative goal out over its mutex group (2^17 goal copies for the party: 34 s)
        split_kids = [n for n in nodes if n.parent is not None and n.parent.kind in ("split", "splitjoin")]
        for n in split_kids:
            self.problem.set_initial_value(self.flag(n, "clear"), True)
        for f, val in self.enable(self.root):
            self.problem.set_initial_value(f, val.is_true())
        self.problem.add_goal(self.flag(self.root, "done"))
        for n in split_kids:
            self.problem.add_goal(self.flag(n, "clear"))

    # ---------------------------------------------------- control actions --
    def control(self, base: str, uri: str, pre: list[Any], effects: list[Assign],
                params: list[Any] | None = None) -> Any:
        """An instantaneous control action (cost 0); decode drops it."""
        name = self.names.fresh(base, "action", uri)
        act = ups.InstantaneousAction(name, {p.name: p.type for p in params or []})
        for c in pre:
            if not c.is_true():
                act.add_precondition(c)
        for f, v in _dedupe(effects):
            act.add_effect(f, v)
        self.problem.add_action(act)
        self.cp.actions[name] = ActionInfo(None)
        return act

    def case_action(self, n: Node, what: str, case: list[m.Condition], effects: list[Assign],
                    pre: list[Any]) -> None:
        """A control action testing one DNF case; condition variables become parameters."""
        vars_ = list(dict.fromkeys(v for c in case for v in condition_vars(c)))
        params = [ups.Parameter(f"v{i}", self.b.utype(self.b.kind_of_class(v.type)))
                  for i, v in enumerate(vars_)]
        scope = {v.id: p for v, p in zip(vars_, params, strict=True)}
        tests = [condition_expr(self.b, c, scope) for c in case]
        ties = [self.term_pre(v, p) for v, p in zip(vars_, params, strict=True)]
        self.control(f"{what}_{n.tag}", n.construct.uri, pre + tests + ties, effects, params)


def _dedupe(effects: list[Assign]) -> list[Assign]:
    """Keep the last assignment per fluent expression (later effects win)."""
    out: dict[Any, Any] = {}
    for f, v in effects:
        out.pop(f, None)
        out[f] = v
    return list(out.items())


# ------------------------------------------------------------ node kinds --
def _perform(pc: PcCompiler, n: Node) -> None:
    proc = n.process
    if proc is None:  # perform nodes always carry their process
        return
    if proc.uri not in pc.specs:
        pc.specs[proc.uri] = action_spec(pc.b, proc, pc.finished_any)
    spec = pc.specs[proc.uri]
    enabled = pc.flag(n, "enabled")
    ties = [pc.term_pre(n.args[u], p) for p, u in zip(spec.params, spec.param_uris, strict=True)
            if u is not None and u in n.args]
    pc.perform_action(n, spec, [enabled] + ties, [(enabled, F())], list(pc.cont(n)))


def _join(pc: PcCompiler, n: Node) -> None:
    """Split-Join barrier: all children done -> continue."""
    if not n.children:
        return
    dones = [pc.flag(k, "done") for k in n.children]
    pc.control(f"join_{n.tag}", n.construct.uri, dones,
               [(d, F()) for d in dones] + list(pc.cont(n)))


def _choice(pc: PcCompiler, n: Node) -> None:
    enabled = pc.flag(n, "enabled")
    for i, k in enumerate(n.children):
        pc.control(f"choose{i}_{n.tag}", n.construct.uri, [enabled],
                   [(enabled, F())] + list(pc.enable(k)))


def _any_order(pc: PcCompiler, n: Node) -> None:
    busy = pc.flag(n, "busy")
    for i, k in enumerate(n.children):
        pending = pc.flag(k, "pending")
        pc.control(f"start{i}_{n.tag}", n.construct.uri, [pending, ups.Not(busy)],
                   [(pending, F()), (busy, T())] + list(pc.enable(k)))
    _join(pc, n)


def _if(pc: PcCompiler, n: Node) -> None:
    enabled = pc.flag(n, "enabled")
    then = list(pc.enable(n.children[0])) if n.children and n.construct.then else list(pc.cont(n))
    orelse = list(pc.enable(n.children[-1])) if n.has_else else list(pc.cont(n))
    for i, case in enumerate(dnf(n.condition)):
        pc.case_action(n, f"then{i}", case, [(enabled, F())] + then, [enabled])
    for i, case in enumerate(dnf(m.Not(n.condition))):
        pc.case_action(n, f"else{i}", case, [(enabled, F())] + orelse, [enabled])


def _while(pc: PcCompiler, n: Node) -> None:
    enabled = pc.flag(n, "enabled")
    body = list(pc.enable(n.children[0])) if n.children else [(enabled, T())]
    for i, case in enumerate(dnf(n.condition)):
        pc.case_action(n, f"loop{i}", case, [(enabled, F())] + body, [enabled])
    for i, case in enumerate(dnf(m.Not(n.condition))):
        pc.case_action(n, f"exit{i}", case, [(enabled, F())] + list(pc.cont(n)), [enabled])


def _until(pc: PcCompiler, n: Node) -> None:
    test = pc.flag(n, "test")
    body = list(pc.enable(n.children[0])) if n.children else [(test, T())]
    for i, case in enumerate(dnf(n.condition)):
        pc.case_action(n, f"exit{i}", case, [(test, F())] + list(pc.cont(n)), [test])
    for i, case in enumerate(dnf(m.Not(n.condition))):
        pc.case_action(n, f"again{i}", case, [(test, F())] + body, [test])


def _nothing(pc: PcCompiler, n: Node) -> None:
    """Sequence and Split need no action: their effects are static."""


_NODE_ACTIONS = {"perform": _perform, "sequence": _nothing, "split": _nothing,
                 "splitjoin": _join, "choice": _choice, "anyorder": _any_order, "if": _if,
                 "while": _while, "until": _until}
