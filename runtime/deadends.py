"""Remaining programs that can never run: a step they must take needs a fact nothing can bring about.

The residual's interpreter may read executed steps several ways (a PickUp of
an empty can as fetching it for a guest; a HandOver as the arm path of a
guest whose drink "was already held", which leaves the PickUp that fetched
it to a tray path whose PlaceOnTray now needs a can the robot gave away).
Readings that leave a step whose precondition neither holds now nor is an
effect of any step still to come are dead ends no planner can finish. The
check is a relaxation, so a reading found dead is really dead: conjuncts
one by one, unbound variables match anything, a robot may reach the target
of any travelling step still to come that is its own or whose robot is
unchosen and it has the capabilities, finished atoms are always possible,
static predicates are checked jointly. Robots' positions must be among the
facts.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from compiler import model as m
from compiler.world import AT
from runtime import program as pg
from runtime.timeline import State, same_value


@dataclass(frozen=True)
class Situation:
    """What the check reads: the model, the facts now, the predicates some effect changes."""

    model: m.ProcessModel
    state: State
    changing: frozenset[str]


def situation(model: m.ProcessModel, facts: frozenset[m.Atom] | None = None) -> Situation:
    """The check's inputs for `model` with `facts` holding now (default: the world's)."""
    preds = {m.FINISHED}
    for proc in model.atomic:
        for result in proc.results:
            preds |= {e.atom.predicate for e in result.effects}
    now = frozenset(model.world.facts) if facts is None else facts
    return Situation(model, State(now, model.world), frozenset(preds))


def _conjuncts(cond: m.Condition) -> Iterator[m.Atom]:
    """The positive atoms `cond` needs (conjunctions only; anything else needs nothing here)."""
    if isinstance(cond, m.Atom):
        yield cond
    elif isinstance(cond, m.And):
        for arg in cond.args:
            yield from _conjuncts(arg)


def _bind(proc: m.Process, p: m.Perform) -> dict[m.Var, m.Term]:
    """The Perform's arguments as a substitution of the process's parameter variables."""
    known = {q.uri: q for q in proc.parameters}
    return {known[u].var: t for u, t in p.args if u in known}


def _effects(sit: Situation, c: m.Construct | None, stack: tuple[str, ...] = ()) -> Iterator[m.Atom]:
    """Positive effect atoms of every step `c` may take (all branches, composites entered)."""
    for x in m.walk(c) if c is not None else ():
        if not isinstance(x, m.Perform) or x.process in stack:
            continue
        proc = sit.model.process(x.process)
        args = _bind(proc, x)
        if isinstance(proc, m.CompositeProcess):
            body = pg.subst_construct(proc.body, lambda v, a=args: a.get(v, v))
            yield from _effects(sit, body, stack + (proc.uri,))
            continue
        yield from _arrivals(sit, proc, args)
        for result in proc.results:
            for e in result.effects:
                if e.positive:
                    yield pg.subst_condition(e.atom, lambda v, a=args: a.get(v, v))  # type: ignore[misc]


def _arrivals(sit: Situation, proc: m.AtomicProcess, args: dict[m.Var, m.Term]) -> Iterator[m.Atom]:
    """at(robot, target) for a travelling step; an unchosen robot: each one with the capabilities."""
    if proc.duration.travel_to is None:
        return
    target = args.get(proc.parameter(proc.duration.travel_to).var) or m.Var("target", "")
    robot = args.get(proc.parameter(proc.agent).var) if proc.agent else None
    if isinstance(robot, m.Const):
        yield m.Atom(AT, (robot, target))
        return
    for r in sit.model.world.robots.values():
        if all(r.has_capability(c) for c in proc.requires):
            yield m.Atom(AT, (m.Const(r.uri), target))


def _matches(need: m.Atom, have: m.Atom) -> bool:
    """Whether the atoms may be the same (a variable on either side matches anything)."""
    return need.predicate == have.predicate and len(need.args) == len(have.args) and all(
        isinstance(a, m.Var) or isinstance(b, m.Var) or same_value(a, b)
        for a, b in zip(need.args, have.args, strict=True))


def _perform_dead(sit: Situation, p: m.Perform, effects: tuple[m.Atom, ...]) -> bool:
    """Whether an atomic Perform needs a fact that neither holds now nor any later step makes."""
    proc = sit.model.process(p.process)
    if not isinstance(proc, m.AtomicProcess):
        return False  # a composite not yet entered: its steps are the planner's choice
    args = _bind(proc, p)
    needs = list(_conjuncts(pg.subst_condition(proc.preconditions, lambda v: args.get(v, v))))
    static = tuple(a for a in needs if a.predicate not in sit.changing)
    if static and not sit.state.holds(m.And(static), {}):
        return True
    return any(not _possible(sit, a, effects) for a in needs if a.predicate in sit.changing)


def _possible(sit: Situation, atom: m.Atom, effects: tuple[m.Atom, ...]) -> bool:
    """Whether `atom` holds now, or some later step may make it (or drive a robot there)."""
    if atom.predicate == m.FINISHED:
        return True
    return sit.state.holds(atom, {}) or any(_matches(atom, e) for e in effects)


def _dead(sit: Situation, c: m.Construct | None, effects: tuple[m.Atom, ...]) -> bool:
    if c is None:
        return False
    if isinstance(c, m.Perform):
        return _perform_dead(sit, c, effects)
    if isinstance(c, (m.Sequence, m.Split, m.SplitJoin, m.AnyOrder)):
        return any(_dead(sit, x, effects) for x in c.children)
    if isinstance(c, m.Choice):
        return bool(c.children) and all(_dead(sit, x, effects) for x in c.children)
    if isinstance(c, m.IfThenElse):
        return _dead(sit, c.then, effects) and _dead(sit, c.orelse, effects)
    if isinstance(c, m.RepeatUntil):
        return _dead(sit, c.body, effects)
    return False  # Repeat-While may run zero times


def dead_end(sit: Situation, c: m.Construct | None) -> bool:
    """Whether ground-ish remaining program `c` must take a step whose precondition can never hold."""
    return _dead(sit, c, tuple(_effects(sit, c)))
