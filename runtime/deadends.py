"""Remaining programs that can never run: a step they must take needs facts nothing can bring about.

The residual's interpreter may read executed steps several ways (a PickUp of
an empty can as fetching it for a guest; a HandOver as the arm path of a
guest whose drink "was already held", which leaves the PickUp that fetched
it to a path that now needs a can the robot gave away). Readings that leave
a step no planner can ever start are dead ends.

The test is delete-relaxed reachability over ground atoms: from the facts
now, every step the remaining program may take (all branches, composites
entered) adds its positive effects, and a travelling step puts its robot at
the target, as soon as its positive preconditions can hold together; an
unchosen robot is any robot with the step's capabilities. A must-run step
whose preconditions never can hold makes the reading dead. Deletes, order,
negations and finished atoms are ignored, so a reading found dead is really
dead; when grounding would get large the check gives up and says "live".
Robots' positions must be among the facts.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass
from itertools import product

from compiler import model as m
from compiler.world import AT
from runtime import program as pg
from runtime.timeline import State, solutions

log = logging.getLogger(__name__)

MAX_ATOMS = 20_000  # reachable atoms before the check gives up (then: not a dead end)
MAX_GROUNDINGS = 2_000  # groundings of one step's effects per pass


class _TooLarge(Exception):
    """Grounding got too large: the check does not know."""


@dataclass(frozen=True)
class Step:
    """One step the remaining program may take: what it needs and what it may bring about."""

    needs: tuple[m.Atom, ...]
    gives: tuple[m.Atom, ...]
    domains: tuple[tuple[m.Var, tuple[m.Const, ...]], ...]  # values for variables the needs leave open


def positive_conjuncts(cond: m.Condition) -> list[m.Atom]:
    """The positive atoms `cond` needs, finished atoms aside (conjunctions only)."""
    return [c for c in m.conjuncts(cond) if isinstance(c, m.Atom) and c.predicate != m.FINISHED]


def _bind(proc: m.Process, p: m.Perform) -> dict[m.Var, m.Term]:
    """The Perform's arguments as a substitution of the process's parameter variables."""
    known = {q.uri: q for q in proc.parameters}
    return {known[u].var: t for u, t in p.args if u in known}


def _robot(proc: m.AtomicProcess, args: dict[m.Var, m.Term]) -> m.Term | None:
    """The acting robot's term (its parameter variable when unbound)."""
    return args.get(proc.parameter(proc.agent).var, proc.parameter(proc.agent).var) if proc.agent else None


def _gives(proc: m.AtomicProcess, args: dict[m.Var, m.Term], robot: m.Term | None) -> Iterator[m.Atom]:
    for result in proc.results:
        for e in result.effects:
            if e.positive:
                yield pg.subst_condition(e.atom, lambda v: args.get(v, v))  # type: ignore[misc]
    if proc.duration.travel_to is not None and robot is not None:
        target = proc.parameter(proc.duration.travel_to).var
        yield m.Atom(AT, (robot, args.get(target, target)))


def _domain(model: m.ProcessModel, proc: m.AtomicProcess, v: m.Var, robot: m.Term | None) -> tuple:
    """The values an open variable may take (the acting robot: only capable ones)."""
    if v.type.startswith(m.XSD):
        raise _TooLarge(v.id)
    found = model.world.instances(v.type) if v.type else model.world.individuals()
    if v == robot:
        found = [r for r in found if r.uri in model.world.robots and
                 all(model.world.robots[r.uri].has_capability(c) for c in proc.requires)]
    return tuple(m.Const(i.uri) for i in found)


def make_step(model: m.ProcessModel, p: m.Perform) -> Step | None:
    """The Step of an atomic Perform (None for a composite)."""
    proc = model.process(p.process)
    if not isinstance(proc, m.AtomicProcess):
        return None
    args = _bind(proc, p)
    robot = _robot(proc, args)
    needs = tuple(positive_conjuncts(pg.subst_condition(proc.preconditions, lambda v: args.get(v, v))))
    gives = tuple(_gives(proc, args, robot))
    needed = {a for atom in needs for a in atom.args if isinstance(a, m.Var)}
    open_vars = sorted({a for atom in gives for a in atom.args if isinstance(a, m.Var)} - needed,
                       key=lambda v: v.id)
    return Step(needs, gives, tuple((v, _domain(model, proc, v, robot)) for v in open_vars))


def steps_of(model: m.ProcessModel, c: m.Construct | None, stack: tuple[str, ...] = ()) -> Iterator[Step]:
    """Every step `c` may take: all branches, composites entered with their arguments."""
    for x in m.walk(c) if c is not None else ():
        if not isinstance(x, m.Perform) or x.process in stack:
            continue
        proc = model.process(x.process)
        if isinstance(proc, m.CompositeProcess):
            args = _bind(proc, x)
            body = pg.subst_construct(proc.body, lambda v, a=args: a.get(v, v))
            yield from steps_of(model, body, stack + (proc.uri,))
        else:
            yield make_step(model, x)  # type: ignore[misc]


# ------------------------------------------------------------ reachability ---
@dataclass(frozen=True)
class Situation:
    """What the check starts from: the model and the ground facts now."""

    model: m.ProcessModel
    facts: frozenset[m.Atom]


def situation(model: m.ProcessModel, facts: frozenset[m.Atom] | None = None) -> Situation:
    """The check's start for `model` with `facts` holding now (default: the world's)."""
    return Situation(model, frozenset(model.world.facts) if facts is None else facts)


def _ground(atom: m.Atom, env: dict) -> m.Atom:
    return m.Atom(atom.predicate, tuple(env.get(a, a) if isinstance(a, m.Var) else a for a in atom.args))


def _groundings(step: Step, state: State) -> Iterator[m.Atom]:
    """The ground atoms `step` may add in `state` (every way its needs can hold, open values too)."""
    names = [v for v, _ in step.domains]
    count = 0
    for env in solutions(m.And(step.needs), state, {}):
        for combo in product(*(values for _, values in step.domains)):
            count += 1
            if count > MAX_GROUNDINGS:
                raise _TooLarge("groundings")
            full = {**env, **dict(zip(names, combo, strict=True))}
            yield from (_ground(a, full) for a in step.gives)


def reachable(sit: Situation, steps: list[Step]) -> State:
    """The delete-relaxed closure of the facts under `steps` (raises _TooLarge past MAX_ATOMS)."""
    atoms = set(sit.facts)
    while True:
        state = State(frozenset(atoms), sit.model.world)
        for step in steps:
            atoms.update(_groundings(step, state))
        if len(atoms) > MAX_ATOMS:
            raise _TooLarge("atoms")
        if len(atoms) == len(state.facts):
            return state


def _dead(model: m.ProcessModel, c: m.Construct | None, reach: State) -> bool:
    if c is None:
        return False
    if isinstance(c, m.Perform):
        step = make_step(model, c)
        return step is not None and not reach.holds(m.And(step.needs), {})
    if isinstance(c, (m.Sequence, m.Split, m.SplitJoin, m.AnyOrder)):
        return any(_dead(model, x, reach) for x in c.children)
    if isinstance(c, m.Choice):
        return bool(c.children) and all(_dead(model, x, reach) for x in c.children)
    if isinstance(c, m.IfThenElse):
        return _dead(model, c.then, reach) and _dead(model, c.orelse, reach)
    if isinstance(c, m.RepeatUntil):
        return _dead(model, c.body, reach)
    return False  # Repeat-While may run zero times


def dead_end(sit: Situation, c: m.Construct | None) -> bool:
    """Whether remaining program `c` (its bindings applied) must take a step that can never start."""
    if c is None:
        return False
    try:
        reach = reachable(sit, [s for s in steps_of(sit.model, c) if s is not None])
    except _TooLarge as why:
        log.debug("dead-end check gave up (%s too many)", why)
        return False
    return _dead(sit.model, c, reach)
