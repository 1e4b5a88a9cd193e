"""The largest still-feasible part of a remaining program once broken robots make the whole impossible.

When a robot breaks down, parts of the remaining program may need a
capability no working robot has, or a robot an executed step bound and that
broke. The executive then plans and executes what is still feasible and
ends the run with the reasons. What is dropped (runtime.feasibility's cheap
checks against the world without the broken robots decide):
- a Perform that can never run; a composite Perform is opened up first, so
  ServeGuest keeps its TakeOrder when only its ServeDrink needs an arm;
- in a Sequence, the first step not wholly kept and every step after it
  (they may need its effects);
- in Split, Split-Join and Any-Order, the branches that can never run;
- a Choice keeps the alternatives that can run whole, and is dropped when
  none can (half an alternative serves nobody);
- If-Then-Else keeps what is left of each branch; a loop whose body is not
  wholly kept is dropped.
A variable an executed step bound to a broken robot is never rebound: OWL-S
variable sharing means "the same robot" (TakeOrder's AskOrder must be asked
by the robot facing the guest), so such steps are dropped with "robot X
needed by P broke down". Unbound robot variables are re-chosen by the
planner among the working robots, as in any replan.

Each reason names the outermost dropped Perform's process ("no robot left
with capability Arm needed by CleanupDrink"), the DESIGN.md templates with
"left"/"broke down" wording for what only broken robots had.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Collection
from dataclasses import dataclass, replace
from typing import Any

from compiler import model as m
from runtime import program as pg
from runtime.feasibility import construct_reason
from runtime.residual import VAR_MARK, Residual, fresh_uris

log = logging.getLogger(__name__)

EXPANDED_MARK = "-d"  # constructs of an opened-up composite: "<uri>-d<k>.<n>" (unique per opening)

# the cheap checks' wording -> what it means when only broken robots had what is needed
LEFT_WORDING = (
    ("no robot has capabilit", "no robot left with capabilit"),
    ("no robots in the world", "no robots left (the others broke down)"),
    ("is not in the world", "broke down"),
)

Outcome = tuple[m.Construct | None, tuple[str, ...]]  # what is kept, why the rest was dropped


@dataclass(frozen=True)
class Degraded:
    """The feasible part of a residual (same goal URI) and why the rest was dropped."""

    residual: Residual
    reasons: tuple[str, ...]  # one per kind of dropped part, program order, no repeats

    @property
    def outline(self) -> str:
        return outline(self.residual.remaining)


# ------------------------------------------------------------- worlds ----
def without_robots(model: m.ProcessModel, broken: Collection[str]) -> m.ProcessModel:
    """The model with broken robots (their hardware and facts naming them) removed from the world."""
    if not broken:
        return model
    w = model.world
    gone = set(broken) | {h.uri for r in broken if r in w.robots for h in w.robots[r].hardware}
    robots = {u: r for u, r in w.robots.items() if u not in broken}
    facts = {f for f in w.facts if not any(isinstance(a, m.Const) and a.value in gone for a in f.args)}
    return replace(model, world=replace(w, robots=robots, facts=facts))


def left_wording(reason: str) -> str:
    """A cheap check's reason reworded for what only broken robots had ("no robot left with ...")."""
    for plain, left in LEFT_WORDING:
        reason = reason.replace(plain, left)
    return reason


def named(reason: str, process: str) -> str:
    """The reason with `process` as the one that needs it ("... needed by <process>[ broke down]")."""
    head, sep, tail = reason.rpartition(" needed by ")
    if not sep:
        return reason
    rest = tail.split(" ", 1)
    return f"{head}{sep}{process}" + (f" {rest[1]}" if len(rest) > 1 else "")


# ------------------------------------------------------------ pruning ----
class _Pruner:
    """Keep the feasible part of a construct tree (rules in the module docstring)."""

    def __init__(self, usable: m.ProcessModel, full: m.ProcessModel):
        self.usable, self.full = usable, full
        self.openings = 0
        self.stack: list[str] = []  # composites being opened (recursion guard)

    def prune(self, c: m.Construct | None) -> Outcome:
        if c is None:
            return None, ()
        return _PRUNE[type(c)](self, c)

    def reason(self, p: m.Perform) -> str:
        """Why `p` cannot run with the working robots ('' if it can), worded for the breakdown."""
        why = construct_reason(self.usable, p)
        return left_wording(why) if why and not construct_reason(self.full, p) else why

    def perform(self, p: m.Perform) -> Outcome:
        why = self.reason(p)
        if not why:
            return p, ()
        proc = self.usable.process(p.process)
        if not isinstance(proc, m.CompositeProcess) or proc.body is None or proc.uri in self.stack:
            return None, (why,)
        self.stack.append(proc.uri)
        try:
            kept, reasons = self.prune(self.opened(p, proc))
        finally:
            self.stack.pop()
        return (kept, reasons) if kept is not None else (None, (named(why, proc.name),))

    def opened(self, p: m.Perform, proc: m.CompositeProcess) -> m.Construct | None:
        """The composite's body for this Perform: its arguments in, own variables and URIs fresh."""
        self.openings += 1
        k = self.openings
        bound = {param.var: p.arg(param.uri) for param in proc.parameters if param.uri in dict(p.args)}
        alias = pg.output_aliases(proc)

        def f(v: m.Var) -> m.Term:
            v = alias.get(v, v)
            return bound.get(v, m.Var(f"{v.id}{VAR_MARK}d{k}", v.type))

        body = pg.subst_construct(proc.body, f)
        if proc.preconditions != m.TRUE:  # as the residual does with an entered composite's guard
            body = m.IfThenElse(proc.uri, pg.subst_condition(proc.preconditions, f), body, None)
        return fresh_uris(body, f"{EXPANDED_MARK}{k}.")

    def sequence(self, c: m.Sequence) -> Outcome:
        kept: list[m.Construct] = []
        for child in c.children:
            part, why = self.prune(child)
            if part is not None:
                kept.append(part)
            if why:  # the rest may need what this step would have done
                return _group(m.Sequence, c.uri, kept), why
        return _group(m.Sequence, c.uri, kept), ()

    def parallel(self, c: m.Split | m.SplitJoin | m.AnyOrder) -> Outcome:
        outcomes = [self.prune(x) for x in c.children]
        kept = [part for part, _ in outcomes if part is not None]
        return _group(type(c), c.uri, kept), tuple(r for _, why in outcomes for r in why)

    def choice(self, c: m.Choice) -> Outcome:
        outcomes = [self.prune(x) for x in c.children]
        whole = [part for part, why in outcomes if part is not None and not why]
        if whole:
            return _group(m.Choice, c.uri, whole), ()
        return None, next((why for _, why in outcomes if why), ())

    def branch(self, c: m.IfThenElse) -> Outcome:
        (then, why1), (orelse, why2) = self.prune(c.then), self.prune(c.orelse)
        kept = None if then is None and orelse is None else replace(c, then=then, orelse=orelse)
        return kept, why1 + why2

    def loop(self, c: m.RepeatWhile | m.RepeatUntil) -> Outcome:
        _, why = self.prune(c.body)
        return (None, why) if why else (c, ())


def _group(kind: type, uri: str, parts: list[m.Construct]) -> m.Construct | None:
    """`kind(parts)`; one part stands for itself, none is nothing."""
    if len(parts) <= 1:
        return parts[0] if parts else None
    return kind(uri, tuple(parts))


_PRUNE: dict[type, Callable[[Any, Any], Outcome]] = {
    m.Perform: _Pruner.perform, m.Sequence: _Pruner.sequence, m.Split: _Pruner.parallel,
    m.SplitJoin: _Pruner.parallel, m.AnyOrder: _Pruner.parallel, m.Choice: _Pruner.choice,
    m.IfThenElse: _Pruner.branch, m.RepeatWhile: _Pruner.loop, m.RepeatUntil: _Pruner.loop,
}


def degrade(res: Residual, broken: Collection[str]) -> Degraded:
    """The part of the residual the working robots can still do (nothing dropped: the same program)."""
    kept, reasons = _Pruner(without_robots(res.model, broken), res.model).prune(res.remaining)
    unique = tuple(dict.fromkeys(reasons))
    log.info("degraded goal (%s): %s", "; ".join(unique) or "nothing dropped", outline(kept))
    return Degraded(with_body(res, kept), unique)


def with_body(res: Residual, body: m.Construct | None) -> Residual:
    """The residual with another remaining program (same goal URI); done recomputed."""
    proc = replace(res.model.process(res.goal.process), body=body)
    model = replace(res.model, processes={**res.model.processes, proc.uri: proc})
    done = pg.final(pg.initial_program(model, res.goal))
    return replace(res, model=model, done=done, remaining=body)


def opened(model: m.ProcessModel, c: m.Construct | None) -> m.Construct | None:
    """A composite Perform's body (arguments in, own variables fresh); anything else as it is."""
    if isinstance(c, m.Perform):
        proc = model.process(c.process)
        if isinstance(proc, m.CompositeProcess) and proc.body is not None:
            return _Pruner(model, model).opened(c, proc)
    return c


# ------------------------------------------------------------ outline ----
def outline(c: m.Construct | None) -> str:
    """A construct tree in one line for journals: ServeGuest(guest_1, ...), Split-Join[...]."""
    if c is None:
        return "nothing"
    if isinstance(c, m.Perform):
        args = [str(t) for _, t in c.args if isinstance(t, m.Const) and t.is_individual]
        return f"{pg.local(c.process)}({', '.join(args)})"
    kind = pg.KIND_NAMES[type(c)]
    parts = [outline(x) for x in m.children(c)]
    if isinstance(c, m.IfThenElse):
        parts = [outline(c.then), outline(c.orelse)]
    return f"{kind}[{', '.join(parts)}]"
