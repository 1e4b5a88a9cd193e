"""The atomic Performs a configuration must still execute, for the constructive planner's tests.

As runtime.baseline_prune.must_performs (entered parts, and the parts of
Sequences, Splits, Split-Joins and Any-Orders not entered yet), plus the
insides of composite Performs not entered yet (a Round's second Deliver), and
the branch of an If-Then-Else whose condition is already decided: every atom
bound and of a predicate no step changes (a controlled medicine is handed to a
nurse, so the robot that loaded it needs a camera, known as soon as it loads).
Choices and loops not entered yet are skipped, so nothing here is optional.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

from compiler import model as m
from compiler.world import AT
from runtime import program as pg
from runtime.deadends import positive_conjuncts
from runtime.timeline import State

Env = dict[m.Var, m.Const]
LISTS = (m.Sequence, m.SplitJoin, m.Split, m.AnyOrder)
MAX_DEPTH = 8  # composites expanded inside one another (recursive processes stop here)
MAX_ATOMS = 100_000  # Performs' needs remembered (`Musts.atoms`) before that table starts afresh


def perform_atoms(proc: m.AtomicProcess, p: m.Perform, env: Env) -> list[m.Atom]:
    """The positive preconditions of a Perform, its terms (and their known values) substituted."""
    sub: dict[m.Var, m.Term] = {}
    for uri, term in p.args:
        value = env.get(term) if isinstance(term, m.Var) else term
        sub[proc.parameter(uri).var] = value if value is not None else term
    return [m.Atom(a.predicate, tuple(sub.get(t, t) if isinstance(t, m.Var) else t for t in a.args))
            for a in positive_conjuncts(proc.preconditions)]


@dataclass
class Musts:
    """Must-run Performs of one model's configurations."""

    model: m.ProcessModel
    changed: frozenset[str] = field(init=False)  # predicates some step's effect changes
    start: State = field(init=False)
    bodies: dict[m.Perform, m.Construct | None] = field(default_factory=dict)
    needs: dict[tuple, list[m.Atom]] = field(default_factory=dict)  # see `atoms`

    def __post_init__(self) -> None:
        self.changed = frozenset({e.atom.predicate for p in self.model.atomic for r in p.results
                                  for e in r.effects} | {AT, m.FINISHED})
        self.start = State(frozenset(self.model.world.facts), self.model.world)

    def of(self, node: pg.Node, env: Env) -> Iterator[m.Perform]:
        """Atomic Performs the configuration's node must still execute."""
        if isinstance(node, pg.Waiting):
            yield node.perform
        elif isinstance(node, pg.Pending):
            yield from self.static(node.construct, env)
        elif isinstance(node, pg.Seq):
            for part in (node.current, *node.detached):
                yield from self.of(part, env)
            for construct, _ in node.rest:
                yield from self.static(construct, env)
        elif isinstance(node, pg.Par):
            for branch in node.branches:
                yield from self.of(branch, env)
        elif isinstance(node, pg.AnyOrd):
            if node.current is not None:
                yield from self.of(node.current, env)
            for construct in node.pending:
                yield from self.static(construct, env)
        elif isinstance(node, pg.Guard):
            yield from self.of(node.body, env)

    def atoms(self, proc: m.AtomicProcess, p: m.Perform, env: Env) -> list[m.Atom]:
        """perform_atoms, remembered per Perform and the values `env` gives its terms (the dead-end
        tests ask for every must-run Perform at every node; the list is shared: do not change it)."""
        key = (p, tuple(env.get(t) if isinstance(t, m.Var) else None for _, t in p.args))
        hit = self.needs.get(key)
        if hit is None:
            if len(self.needs) > MAX_ATOMS:
                self.needs.clear()
            hit = self.needs[key] = perform_atoms(proc, p, env)
        return hit

    def static(self, c: m.Construct | None, env: Env, depth: int = 0) -> Iterator[m.Perform]:
        """Atomic Performs a construct not entered yet runs whatever it chooses (a safe subset)."""
        if isinstance(c, m.Perform):
            proc = self.model.processes.get(c.process)
            if isinstance(proc, m.AtomicProcess):
                yield c
            elif isinstance(proc, m.CompositeProcess) and depth < MAX_DEPTH:
                yield from self.static(self.body(c, proc), env, depth + 1)
        elif isinstance(c, LISTS):
            for child in c.children:
                yield from self.static(child, env, depth)
        elif isinstance(c, m.IfThenElse):
            decided = self.decided(c.condition, env)
            if decided is not None:
                yield from self.static(c.then if decided else c.orelse, env, depth)

    def body(self, p: m.Perform, proc: m.CompositeProcess) -> m.Construct | None:
        """The composite's body with the Perform's terms for its parameters (computed once).

        The body's own variables get names of their own, unbound, as in the entered program
        (two unentered instances must not share a variable).
        """
        if p not in self.bodies:
            args = {proc.parameter(uri).var: term for uri, term in p.args}
            fresh = pg.renamer(f"greedy-musts.{len(self.bodies)}")
            self.bodies[p] = pg.subst_construct(proc.body, lambda v: args.get(v) or fresh(v))
        return self.bodies[p]

    def decided(self, cond: m.Condition, env: Env) -> bool | None:
        """The condition's value if it is ground under `env` and no step can change it, else None."""
        ground = pg.subst_condition(cond, lambda v: env.get(v, v))
        if any(a.predicate in self.changed or any(isinstance(t, m.Var) for t in a.args)
               for a in m.atoms(ground)):
            return None
        if _has_open_compare(ground):
            return None
        return self.start.holds(ground, {})


def _has_open_compare(c: m.Condition) -> bool:
    """Whether a comparison still has a variable (its value is not known yet)."""
    if isinstance(c, m.Compare):
        return isinstance(c.left, m.Var) or isinstance(c.right, m.Var)
    if isinstance(c, m.Not):
        return _has_open_compare(c.arg)
    if isinstance(c, (m.And, m.Or)):
        return any(_has_open_compare(a) for a in c.args)
    return False
