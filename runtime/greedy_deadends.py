"""Cheap dead-end tests for the constructive planner: needs that nothing can ever bring about.

A configuration is dead when a step it must still take (runtime.baseline_prune's
must-run Performs, with the bindings made so far) needs a positive fact that
holds in no state from now on and that no effect of any process (nor a robot's
drive) can ever add. Variables count with their types, so a tray robot sent to
a side table for a guest's drink is dead at once: no full drink stands there
and nothing puts one there (Dispose only puts cans in a bin). The baseline
finds this about fifteen steps later, after trying every ordering in between.
The test is sound (a relaxation: it ignores deletes and order), so it never
drops a configuration that could finish.

`clobbers` is the matching heuristic test: a step that destroys a fact a
must-run step of its configuration counts on right now (a carrier leaving the
storage place where it waits to be loaded).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from compiler.world import AT
from runtime import program as pg
from runtime.baseline_prune import Pruner
from runtime.deadends import positive_conjuncts
from runtime.greedy_musts import Musts, perform_atoms
from runtime.greedy_steps import THING, Grounder
from runtime.timeline import State

Env = dict[m.Var, m.Const]
MAX_REMEMBERED = 100_000  # answers kept before a cache starts afresh
CANONICAL = "urn:owlsplan:greedy:open"  # names of a remembered reading's open variables
Pattern = tuple[str, tuple[m.Term, ...]]  # a predicate and the terms an effect gives it


def _effect_patterns(model: m.ProcessModel) -> Iterator[tuple[str, tuple[m.Term, ...]]]:
    """What any step may make true: positive effects (any condition) and robots at travel targets."""
    for proc in model.atomic:
        for result in proc.results:
            for e in result.effects:
                if e.positive and e.atom.predicate != m.FINISHED:
                    yield e.atom.predicate, e.atom.args
        if proc.duration.travel_to is not None:
            robot = m.Var("urn:owlsplan:greedy:robot", m.ROBOT_CLASS)
            yield AT, (robot, proc.parameter(proc.duration.travel_to).var)


@dataclass
class DeadEnds:
    """The dead-end test of one model (effect patterns and type overlaps computed once)."""

    model: m.ProcessModel
    grounder: Grounder
    pruner: Pruner = field(init=False)
    musts: Musts = field(init=False)
    adds: dict[tuple[str, int], list[tuple[m.Term, ...]]] = field(default_factory=dict)
    overlap: dict[tuple[str, str], bool] = field(default_factory=dict)
    uses: dict[str, set[tuple[str, int]]] = field(default_factory=dict)
    made: dict[m.Atom, bool] = field(default_factory=dict)
    parts: dict[int, tuple[pg.Node, dict[m.Var, list[m.Perform]]]] = field(default_factory=dict)
    seen: dict[tuple, bool] = field(default_factory=dict)
    readings: dict[tuple, tuple[bool, list[m.Atom]]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.pruner = Pruner(self.model)
        self.musts = Musts(self.model)
        for pred, args in _effect_patterns(self.model):
            self.adds.setdefault((pred, len(args)), []).append(args)

    def _types_meet(self, a: str, b: str) -> bool:
        """Whether some value may have both types."""
        if a == THING or b == THING or a == b:
            return True
        if a.startswith(m.XSD) or b.startswith(m.XSD):
            return a.startswith(m.XSD) and b.startswith(m.XSD)
        if (a, b) not in self.overlap:
            self.overlap[(a, b)] = any(a in t and b in t for t in self.grounder.types.values())
        return self.overlap[(a, b)]

    def _term_meets(self, need: m.Term, gives: m.Term) -> bool:
        if isinstance(need, m.Const) and isinstance(gives, m.Const):
            return need.value == gives.value
        if isinstance(need, m.Const):
            return self.grounder.is_a(gives.type, need)  # type: ignore[union-attr]
        if isinstance(gives, m.Const):
            return self.grounder.is_a(need.type, gives)
        return self._types_meet(need.type, gives.type)

    def producible(self, atom: m.Atom) -> bool:
        """Whether some step's effect could make (an instance of) `atom` true (remembered)."""
        if atom not in self.made:
            if len(self.made) > MAX_REMEMBERED:
                self.made.clear()
            self.made[atom] = self._producible(atom)
        return self.made[atom]

    def _producible(self, atom: m.Atom) -> bool:
        return any(all(self._term_meets(n, g) for n, g in zip(atom.args, gives, strict=True))
                   for gives in self.adds.get((atom.predicate, len(atom.args)), ()))

    def available(self, atom: m.Atom, states: list[State]) -> bool:
        """Whether an instance of `atom` (its variables typed) holds in one of `states` (remembered)."""
        if _plain(atom):
            return any(_member(atom, s) for s in states)
        key = (atom, tuple(id(s.facts) for s in states))
        if key not in self.seen:
            if len(self.seen) > MAX_REMEMBERED:
                self.seen.clear()
            typed = [m.Atom(a.type, (a,)) for a in atom.args
                     if isinstance(a, m.Var) and not a.type.startswith(m.XSD) and a.type != THING]
            cond = m.And((atom, *typed))
            self.seen[key] = any(s.holds(cond, {}) for s in states)
        return self.seen[key]

    def reading(self, p: m.Perform, env: Env) -> tuple[bool, list[m.Atom]]:
        """Whether the Perform can never start under `env` (runtime.baseline_prune), and its rigid needs.

        Rigid needs are the positive preconditions no step can make true (they must
        hold already).

        Both depend only on the process, the values `env` gives the Perform's terms
        and the types of the open ones, so they are remembered across search nodes
        under a canonical form (the frontier names an entered part's variables anew
        at every node; the static-fact test solving over the whole world was most
        of a step's cost on big parties). The needs' open variables are canonical:
        only their types and sharing within the Perform mean anything.
        """
        args = _canonical_args(p, env)
        key = (p.process, args)
        if key not in self.readings:
            if len(self.readings) > MAX_REMEMBERED:
                self.readings.clear()
            proc = self.model.processes[p.process]
            canon = replace(p, args=args)
            atoms = perform_atoms(proc, canon, {}) if isinstance(proc, m.AtomicProcess) else []
            rigid = [a for a in atoms if not self.producible(a)]
            self.readings[key] = (self.pruner.dead(canon, {}), rigid)
        return self.readings[key]

    def dead(self, node: pg.Node, env: Env, states: list[State]) -> bool:
        """Whether a must-run step of the configuration needs a fact that can never hold."""
        needs: list[tuple[m.AtomicProcess, list[m.Atom]]] = []
        for p in self.musts.of(node, env):
            if self.reading(p, env)[0]:
                return True
            proc = self.model.processes[p.process]
            if not isinstance(proc, m.AtomicProcess):
                continue
            atoms = self.musts.atoms(proc, p, env)  # the real variables: the matching below shares them
            if any(not self.producible(a) and not self.available(a, states) for a in atoms):
                return True
            needs.append((proc, atoms))
        return not self._matched(needs, states)

    def outlook(self, node: pg.Node, env: Env) -> dict[m.Var, list[m.Perform]]:
        """The configuration's must-run Performs by the variables they name (for `doomed`)."""
        index: dict[m.Var, list[m.Perform]] = {}
        for p in self.musts.of(node, env):
            for _, t in p.args:
                if isinstance(t, m.Var) and t not in env:
                    index.setdefault(t, []).append(p)
        return index

    def inside(self, node: pg.Node, env: Env) -> dict[m.Var, list[m.Perform]]:
        """An entered part's must-run Performs by the variables they name.

        Remembered until `forget`: many options of one node share parts.
        """
        if id(node) not in self.parts:
            index: dict[m.Var, list[m.Perform]] = {}
            for p in self.musts.of(node, env):
                for v in {t for _, t in p.args if isinstance(t, m.Var)}:
                    index.setdefault(v, []).append(p)
            self.parts[id(node)] = (node, index)
        return self.parts[id(node)][1]

    def forget(self) -> None:
        """Drop the remembered parts (they belong to one search node)."""
        self.parts.clear()

    def doomed(self, outlook: dict[m.Var, list[m.Perform]], env: Env, entered: tuple[pg.Node, ...],
               new: Env, states: list[State]) -> bool:
        """Whether an option's values `new` kill a must-run step that uses one of them.

        The cheap test before the interpreter reads an option: only Performs naming
        a newly bound variable are checked (a carrier without a tray, a drink of the
        wrong kind), with the facts of now: the configuration's (`outlook`) and those
        of the parts the frontier entered to reach the option (`entered`: the
        ServeByTray a PickUp starts holds the Deliver that must match the order).
        """
        fresh = {v: c for v, c in new.items() if v not in env}
        if not fresh:
            return False
        touched = {id(p): p for v in fresh for p in outlook.get(v, ())}
        for node in entered:
            index = self.inside(node, env)
            touched.update({id(p): p for v in fresh for p in index.get(v, ())})
        for p in touched.values():
            dead, rigid = self.reading(p, _own_values(p, env, fresh))
            if dead or any(not self.available(a, states) for a in rigid):
                return True
        return False

    def _matched(self, needs: list[tuple[m.AtomicProcess, list[m.Atom]]], states: list[State]) -> bool:
        """Whether every must-run step can get its own instance of the facts it uses up.

        A fact a step deletes at its start that nothing can make again serves one
        step only: three guests served from a fridge with two colas left cannot all be.
        """
        rigid = [a for _, atoms in needs for a in atoms if not self.producible(a)]
        wants = []
        for proc, atoms in needs:
            for a in atoms:
                if _key(a) in self.used_up(proc) and not self.producible(a):
                    facts = self._instances(a, rigid, states)
                    if facts is not None:
                        wants.append(facts)
        return _matching(wants)

    def used_up(self, proc: m.AtomicProcess) -> set[tuple[str, int]]:
        """Predicates (with arity) of the preconditions the process deletes unconditionally."""
        if proc.uri not in self.uses:
            deleted = {(e.atom.predicate, e.atom.args) for r in proc.results if r.condition == m.TRUE
                       for e in r.effects if not e.positive}
            self.uses[proc.uri] = {_key(a) for a in positive_conjuncts(proc.preconditions)
                                   if (a.predicate, a.args) in deleted}
        return self.uses[proc.uri]

    def _instances(self, atom: m.Atom, rigid: list[m.Atom], states: list[State]) -> list[m.Atom] | None:
        """The ground facts that may serve `atom` (one open variable at most; else None: unknown)."""
        open_vars = {a for a in atom.args if isinstance(a, m.Var)}
        if not open_vars:
            return [atom]
        if len(open_vars) > 1:
            return None
        (v,) = open_vars
        on_v = [a for a in rigid if v in a.args and len({x for x in a.args if isinstance(x, m.Var)}) == 1]
        out = []
        for c in self.values(v):
            ground = [_put(a, v, c) for a in on_v]
            if all(self.producible(g) or self.available(g, states) for g in ground):
                out.append(_put(atom, v, c))
        return out

    def values(self, v: m.Var) -> list[m.Const]:
        """Individuals of a variable's type."""
        return [m.Const(uri) for uri, types in self.grounder.types.items()
                if v.type == THING or v.type in types]


def _own_values(p: m.Perform, env: Env, fresh: Env) -> Env:
    """The values `env` and then `fresh` give the Perform's variables (what `reading` reads of
    both; a configuration binds hundreds of variables on a big party, too many to copy per option)."""
    out: Env = {}
    for _, t in p.args:
        if isinstance(t, m.Var):
            value = fresh.get(t)
            if value is None:
                value = env.get(t)
            if value is not None:
                out[t] = value
    return out


def _canonical_args(p: m.Perform, env: Env) -> tuple[tuple[str, m.Term], ...]:
    """The Perform's arguments with known values put in and open variables renamed by first use."""
    names: dict[m.Var, m.Var] = {}
    out = []
    for uri, t in p.args:
        if isinstance(t, m.Var):
            value = env.get(t)
            if value is None:
                value = names.setdefault(t, m.Var(f"{CANONICAL}{len(names)}", t.type))
            t = value
        out.append((uri, t))
    return tuple(out)


def _plain(atom: m.Atom) -> bool:
    """Whether the atom's truth in a state is a membership test (`_member`).

    So for a ground atom on individuals (their values match by equality), of two
    arguments or more (no class membership) and not a finished atom (it matches
    longer facts): the test that replaces solving it, which the dead-end tests
    ask for every drink in every future state.
    """
    return len(atom.args) > 1 and atom.predicate != m.FINISHED and \
        all(isinstance(a, m.Const) and a.datatype is None for a in atom.args)


def _member(atom: m.Atom, state: State) -> bool:
    """Whether a `_plain` atom holds in `state`: a robot's place is among the positions when the state
    has them (State.candidates drops the world's), anything else among the facts."""
    if atom.predicate == AT and state.positions is not None and str(atom.args[0].value) in state.world.robots:
        return atom in state.positions
    return atom in state.facts


def _holds(atom: m.Atom, state: State) -> bool:
    """Whether a ground atom holds in `state` (State.holds; by membership when `_plain`)."""
    return _member(atom, state) if _plain(atom) else state.holds(atom, {})


def _key(atom: m.Atom) -> tuple[str, int]:
    return atom.predicate, len(atom.args)


def _put(atom: m.Atom, v: m.Var, c: m.Const) -> m.Atom:
    return m.Atom(atom.predicate, tuple(c if a == v else a for a in atom.args))


def _matching(wants: list[list[m.Atom]]) -> bool:
    """Whether each want gets a different fact of its list (augmenting paths; lists are short)."""
    owner: dict[m.Atom, int] = {}

    def place(i: int, seen: set[m.Atom]) -> bool:
        for fact in wants[i]:
            if fact not in seen:
                seen.add(fact)
                if fact not in owner or place(owner[fact], seen):
                    owner[fact] = i
                    return True
        return False

    return all(place(i, set()) for i in range(len(wants)))


def _deletes(proc: m.AtomicProcess, env: Env) -> set[m.Atom]:
    """Ground facts a step makes false: unconditional deletes (its own uses aside)."""
    out = set()
    for r in proc.results:
        for e in r.effects if r.condition == m.TRUE else ():
            args = tuple(env.get(a) if isinstance(a, m.Var) else a for a in e.atom.args)
            if not e.positive and all(a is not None for a in args):
                out.add(m.Atom(e.atom.predicate, args))  # type: ignore[arg-type]
    return out


def _target(proc: m.AtomicProcess, env: Env) -> m.Const | None:
    """Where a travelling step drives to (None when it does not drive)."""
    return env.get(proc.parameter(proc.duration.travel_to).var) if proc.duration.travel_to else None


def needed_now(musts: Musts, node: pg.Node, env: Env, now: State) -> list[tuple[m.Perform, m.Atom]]:
    """The ground facts that hold now and that a must-run step of the configuration needs."""
    model, out = musts.model, []
    for p in musts.of(node, env):
        proc = model.processes[p.process]
        if isinstance(proc, m.AtomicProcess):
            out += [(p, a) for a in musts.atoms(proc, p, env)
                    if not any(isinstance(x, m.Var) for x in a.args) and _holds(a, now)]
    return out


def clobbers(step_proc: m.AtomicProcess, step_env: Env, robot: str | None, own: m.Perform,
             needed: list[tuple[m.Perform, m.Atom]]) -> bool:
    """Whether the step destroys a fact (from `needed_now`) that another must-run step needs."""
    gone = _deletes(step_proc, step_env)
    target = _target(step_proc, step_env) if robot is not None else None
    mover = m.Const(robot) if target is not None else None
    for p, atom in needed:  # the Performs compared last: equal ones compare every argument
        if (atom in gone or (mover is not None and atom.predicate == AT and atom.args[0] == mover and
                             atom.args[1] != target)) and p != own:
            return True
    return False
