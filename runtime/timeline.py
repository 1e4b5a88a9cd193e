"""The world over time as executed steps make it: facts, condition evaluation, robot locations.

A fact is a ground `Atom`. A step's effects happen at its end: the results
whose condition holds in the state just before (deletes before adds, as in
PDDL), plus the implicit finished(process, inputs) atom; except that a
precondition the step deletes unconditionally is consumed when it starts
(as in the encodings), so no overlapping step can use it too. Class atoms also
hold for individuals whose (inferred) types include the class, and `op:at`
atoms for where robots stand (nowhere while they drive, as in the encodings).
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from itertools import groupby

from compiler import model as m
from compiler.world import AT
from runtime.memo import by_identity
from runtime.plan import PlanStep


def same_value(a: m.Const, b: m.Const) -> bool:
    """Whether two constants denote the same individual or data value."""
    individual = a.datatype is None  # is_individual, read directly: this runs millions of times
    if individual or b.datatype is None:
        return individual and b.datatype is None and a.value == b.value
    return a.value == b.value or str(a.value) == str(b.value)


@dataclass(frozen=True)
class State:
    """Ground facts at one moment, plus the world's static class memberships."""

    facts: frozenset[m.Atom]
    world: m.World
    positions: frozenset[m.Atom] | None = None  # at(robot, location): replaces the world's

    def candidates(self, atom: m.Atom) -> Iterator[m.Atom]:
        """Facts that may match `atom`: same predicate, robot positions, or class instances."""
        facts = by_predicate(self.facts).get(atom.predicate, ())
        if atom.predicate != AT:  # only a robot's placement can be moved
            yield from facts
        else:
            yield from (fact for fact in facts if not self._moved(fact))
            yield from self.positions or ()
        if len(atom.args) == 1:
            for ind in self.world.instances(atom.predicate):
                yield m.Atom(atom.predicate, (m.Const(ind.uri),))

    def _moved(self, fact: m.Atom) -> bool:
        """A world fact placing a robot, when the timeline knows where robots are instead."""
        return self.positions is not None and fact.predicate == AT and \
            str(fact.args[0].value) in self.world.robots  # type: ignore[union-attr]

    def holds(self, cond: m.Condition, env: dict[m.Var, m.Const]) -> bool:
        """Whether `cond` holds; unbound variables are read existentially."""
        return next(solutions(cond, self, env), None) is not None


def by_predicate(facts: frozenset[m.Atom]) -> dict[str, tuple[m.Atom, ...]]:
    """The facts grouped by predicate, in the set's own order (matching scans every fact otherwise).

    Remembered per set object, not per value: timelines rebuild equal sets as
    they grow, and a cache keyed by value compares every fact of two such sets
    on each hit (a big party's replays ran five times slower once the cache held
    the sets of an earlier replay).
    """
    return by_identity(_GROUPED, id(facts), facts, lambda: _grouped(facts), MAX_GROUPED)


def _grouped(facts: frozenset[m.Atom]) -> dict[str, tuple[m.Atom, ...]]:
    out: dict[str, list[m.Atom]] = {}
    for fact in facts:
        out.setdefault(fact.predicate, []).append(fact)
    return {p: tuple(fs) for p, fs in out.items()}


MAX_GROUPED = 1024
_GROUPED: dict[int, tuple[frozenset[m.Atom], dict[str, tuple[m.Atom, ...]]]] = {}


PATCH_SHARE = 4  # what is derived from one fact set is patched for the next when under 1/4 of it differs


def few_differ(old: frozenset[m.Atom], new: frozenset[m.Atom]) -> bool:
    """Whether `new` differs from `old` in so few facts that patching what was derived from `old`
    beats deriving it afresh (neighbouring states of a search differ by one step's effects)."""
    return len(old ^ new) * PATCH_SHARE < len(new)


def _solve_atom(atom: m.Atom, state: State, env: dict) -> Iterator[dict]:
    """`env` extended by each fact that matches the atom, in the state's order.

    Constants and bound variables are compared first, and `env` is copied once
    per match (not once per argument it binds).
    """
    prefix = atom.predicate == m.FINISHED  # finished(P) means "some run of P finished"
    n = len(atom.args)
    fixed: list[tuple[int, m.Const]] = []
    free: list[tuple[int, m.Var]] = []
    for k, term in enumerate(atom.args):
        value = term if isinstance(term, m.Const) else env.get(term)
        (fixed.append((k, value)) if value is not None else free.append((k, term)))  # type: ignore
    for fact in state.candidates(_looked_up(atom, fixed)):
        args = fact.args
        if len(args) != n and not (prefix and len(args) > n):
            continue
        if all(same_value(v, args[k]) for k, v in fixed):
            e = _bind_free(free, args, env)
            if e is not None:
                yield e


def _looked_up(atom: m.Atom, fixed: list[tuple[int, m.Const]]) -> m.Atom:
    """The atom with a bound first variable filled in, so an indexed state can look its facts up."""
    if fixed and fixed[0][0] == 0 and isinstance(atom.args[0], m.Var):
        return m.Atom(atom.predicate, (fixed[0][1], *atom.args[1:]))
    return atom


def _bind_free(free: list[tuple[int, m.Var]], args: tuple, env: dict) -> dict | None:
    """`env` plus the free variables bound to the fact's arguments (a repeated one must agree)."""
    if not free:
        return env
    e = dict(env)
    for k, var in free:
        old = e.get(var)
        if old is None:
            e[var] = args[k]
        elif not same_value(old, args[k]):
            return None
    return e


def _compare(op: str, a: m.Const, b: m.Const) -> bool:
    if op in ("=", "!="):
        return same_value(a, b) == (op == "=")
    x, y = float(a.value), float(b.value)
    return {"<": x < y, "<=": x <= y, ">": x > y, ">=": x >= y}[op]


def _solve_compare(c: m.Compare, state: State, env: dict) -> Iterator[dict]:
    left, right = (env.get(t) if isinstance(t, m.Var) else t for t in (c.left, c.right))
    if left is not None and right is not None and _compare(c.op, left, right):
        yield env


def _solve_and(c: m.And, state: State, env: dict) -> Iterator[dict]:
    return _solve_from(c.args, 0, state, env)


def _solve_from(args: tuple[m.Condition, ...], i: int, state: State, env: dict) -> Iterator[dict]:
    """Solutions of the conjunction of args[i:], left to right."""
    if i == len(args):
        yield env
        return
    for e in solutions(args[i], state, env):
        yield from _solve_from(args, i + 1, state, e)


def _solve_or(c: m.Or, state: State, env: dict) -> Iterator[dict]:
    for arg in c.args:
        yield from solutions(arg, state, env)


def _solve_not(c: m.Not, state: State, env: dict) -> Iterator[dict]:
    if next(solutions(c.arg, state, env), None) is None:
        yield env


_SOLVERS: dict[type, Callable[..., Iterator[dict]]] = {
    m.Atom: _solve_atom, m.Compare: _solve_compare, m.And: _solve_and,
    m.Or: _solve_or, m.Not: _solve_not,
}


def solutions(cond: m.Condition, state: State, env: dict) -> Iterator[dict]:
    """Every extension of `env` under which `cond` holds in `state`."""
    return _SOLVERS[type(cond)](cond, state, env)


def step_env(process: m.Process, step: PlanStep) -> dict[m.Var, m.Const]:
    """Bind the process's parameter variables to the step's arguments."""
    values = dict(step.args)
    return {p.var: values[p.uri] for p in process.parameters if p.uri in values}


def _ground(atom: m.Atom, env: dict) -> m.Atom | None:
    args = tuple(env.get(a) if isinstance(a, m.Var) else a for a in atom.args)
    return None if any(a is None for a in args) else m.Atom(atom.predicate, args)



def consumed(process: m.AtomicProcess, step: PlanStep) -> frozenset[m.Atom]:
    """Ground preconditions the step deletes unconditionally: gone from its start on."""
    env = step_env(process, step)
    needed = {_ground(c, env) for c in m.conjuncts(process.preconditions) if isinstance(c, m.Atom)}
    deleted = {_ground(e.atom, env) for r in process.results if r.condition == m.TRUE
               for e in r.effects if not e.positive}
    return frozenset(a for a in needed & deleted if a is not None)


def apply_step(facts: set[m.Atom], process: m.AtomicProcess, step: PlanStep, world: m.World) -> None:
    """Apply the step's end effects (results whose condition holds, plus finished)."""
    env, gone = step_env(process, step), consumed(process, step)
    state = State(frozenset(facts), world)
    effects = [e for r in process.results if state.holds(r.condition, env) for e in r.effects]
    effects.append(process.finished_effect)
    for positive in (False, True):  # deletes first, as in PDDL
        for eff in effects:
            atom = _ground(eff.atom, env)
            if eff.positive is positive and atom is not None and atom not in gone:
                (facts.add if positive else facts.discard)(atom)


Mark = tuple[int, bool]  # a step's end (False: the state at it differs) or start (True: the one after it)
Key = tuple[str, tuple]  # a fact whose arguments are all individuals: predicate and their URIs


def _exact(atom: m.Atom) -> Key | None:
    """The key of a ground atom over individuals; None if a variable or a literal is left."""
    if any(not isinstance(a, m.Const) or a.datatype is not None for a in atom.args):
        return None
    return atom.predicate, tuple(a.value for a in atom.args)


@dataclass(frozen=True)
class ChangeIndex:
    """When facts may change and which: every step's effect atoms (the facts it consumes are among
    them) grounded by its inputs, marked at its end and its start. Extensions add their new steps."""

    exact: dict[Key, tuple[Mark, ...]]  # effect atoms ground over individuals
    loose: dict[str, tuple[Mark, ...]]  # per predicate, effect atoms not so ground (they match any fact)
    any_of: dict[str, tuple[Mark, ...]]  # per predicate, all of them

    def plus(self, steps: Iterable[PlanStep], processes: dict[PlanStep, m.Process | None]) -> ChangeIndex:
        exact, loose, any_of = dict(self.exact), dict(self.loose), dict(self.any_of)
        for s in steps:
            proc = processes[s]
            if not isinstance(proc, m.AtomicProcess):
                continue
            env, marks = step_env(proc, s), ((s.end, False), (s.start, True))
            for eff in (*(e for r in proc.results for e in r.effects), proc.finished_effect):
                ground = _ground(eff.atom, env)
                key = _exact(ground) if ground is not None else None
                pred = eff.atom.predicate
                if key is None:
                    loose[pred] = loose.get(pred, ()) + marks
                else:
                    exact[key] = exact.get(key, ()) + marks
                any_of[pred] = any_of.get(pred, ()) + marks
        return ChangeIndex(exact, loose, any_of)

    def marks(self, atom: m.Atom) -> tuple[Mark, ...]:
        """The marks of the steps that may add or delete a fact matching `atom` (variables match any
        value; `finished(P)` matches any run of P, so it takes every mark of `finished`)."""
        key = None if atom.predicate == m.FINISHED else _exact(atom)
        if key is None:
            return self.any_of.get(atom.predicate, ())
        return self.exact.get(key, ()) + self.loose.get(atom.predicate, ())


NO_CHANGES = ChangeIndex({}, {}, {})
Event = tuple[int, int, PlanStep]  # time, 0 for an end and 1 for a start, the step
Drives = tuple[list[int], list[str | None]]  # one robot's travel ends (in step order) and targets


def _end_order(s: PlanStep) -> tuple[int, int, str]:
    return s.end, s.start, s.process


class Timeline:
    """The world over time implied by executed steps: facts and robot locations.

    A timeline never changes once built: `extended` makes a new one that keeps
    the states before the new steps, and states, positions and change times are
    derived once (the interpreter asks for the same ones again and again).
    """

    def __init__(self, model: m.ProcessModel, steps: Iterable[PlanStep]):
        self.world = model.world
        self._model = model
        self.steps = sorted(steps, key=_end_order)
        self._travel = {s: model.processes.get(s.process) for s in self.steps}
        self._times: list[tuple[int, int]] = []
        self._states: list[frozenset[m.Atom]] = []
        self._initial = frozenset(self.world.facts)
        self._replay(set(self.world.facts), self._events())

    def _replay(self, facts: set[m.Atom], events: list[Event]) -> None:
        """Apply `events` (sorted) to `facts`, recording the state after each moment."""
        for when, group in groupby(events, key=lambda e: e[:2]):
            for _, start, s in group:
                proc = self._travel[s]
                if isinstance(proc, m.AtomicProcess):
                    if start:
                        facts -= consumed(proc, s)
                    else:
                        apply_step(facts, proc, s, self.world)
            state = frozenset(facts)
            if self._states and state == self._states[-1]:
                state = self._states[-1]  # one object per fact set: caches keyed on it hit at once
            self._times.append(when)
            self._states.append(state)

    def extended(self, steps: Iterable[PlanStep]) -> Timeline:
        """This timeline plus `steps`: the states before their first start are kept, the rest replayed."""
        added = list(steps)
        new = object.__new__(Timeline)
        new.world, new._model, new._initial = self.world, self._model, self._initial
        new.steps = sorted([*self.steps, *added], key=_end_order)
        new._travel = {**self._travel, **{s: self._model.processes.get(s.process) for s in added}}
        split = (min((s.start for s in added), default=float("inf")), 0)  # no event before it changes
        keep = bisect_left(self._times, split)
        new._times, new._states = self._times[:keep], self._states[:keep]
        new._replay(set(self._states[keep - 1] if keep else self._initial),
                    [e for e in new._events() if e[:2] >= split])
        new._state_memo = {t: s for t, s in self._memo().items() if t < split[0]}
        self._pass_index(new, added)
        return new

    def _events(self) -> list[Event]:
        ends = [(s.end, 0, s) for s in self.steps]
        starts = [(s.start, 1, s) for s in self.steps]
        return sorted(ends + starts, key=lambda e: (e[0], e[1], e[2].start, e[2].process))

    def _memo(self) -> dict[float, State]:
        """States already built, by time (made lazily: subclasses build timelines their own way)."""
        if "_state_memo" not in self.__dict__:
            self._state_memo: dict[float, State] = {}
        return self._state_memo

    def state_at(self, t: float) -> State:
        """The state when steps start at `t`: ends up to `t`, starts before it; robot positions."""
        memo = self._memo()
        state = memo.get(t)
        if state is None:
            i = bisect_right(self._times, (t, 0))
            state = memo[t] = State(self._states[i - 1] if i else self._initial, self.world,
                                    self._positions(t))
        return state

    def changes(self, after: float, until: float) -> list[float]:
        """Times in (after, until] at which the state may change (step starts and ends)."""
        if "_change_memo" not in self.__dict__:
            self._change_memo = sorted({t for t, _ in self._times})
        times = self._change_memo
        return times[bisect_right(times, after):bisect_right(times, until)]

    def changes_touching(self, after: float, until: float, atoms: frozenset[m.Atom]) -> list[float]:
        """The times of `changes(after, until)` after which a fact matching one of `atoms` may differ:
        a condition over those atoms alone is decided at `after` and at these. Robot positions move
        with any drive, so an `at` atom keeps every change."""
        if any(a.predicate == AT for a in atoms):
            return self.changes(after, until)
        memo = self.__dict__.setdefault("_touch_memo", {})
        times = memo.get(atoms)
        if times is None:
            times = memo[atoms] = self._sampled({k for a in atoms for k in self.change_index().marks(a)})
        return times[bisect_right(times, after):bisect_right(times, until)]

    def _sampled(self, marks: set[Mark]) -> list[float]:
        """The change times at which marked events show: an end at its time; a start at the next
        change (state_at(t) sees the starts before t only)."""
        every = self.changes(-math.inf, math.inf)
        out = set()
        for t, at_start in marks:
            if not at_start:
                out.add(t)
                continue
            i = bisect_right(every, t)
            if i < len(every):
                out.add(every[i])
        return sorted(out)

    def change_index(self) -> ChangeIndex:
        """Which steps may change which facts (built once; an extension adds to its base's, if built)."""
        if "_change_index" not in self.__dict__:
            self._change_index = NO_CHANGES.plus(self.steps, self._travel)
        return self._change_index

    def _pass_index(self, new: Timeline, added: list[PlanStep]) -> None:
        """Give an extension this timeline's change index plus its new steps (if this one has one)."""
        if "_change_index" in self.__dict__:
            new._change_index = self._change_index.plus(added, new._travel)

    def _positions(self, t: float) -> frozenset[m.Atom]:
        moving = {r for r, start, end in self._drive_spans() if start < t < end}
        out = set()
        for robot in self.world.robots:
            where = None if robot in moving else self.location_at(robot, t)
            if where is not None:
                out.add(m.Atom(AT, (m.Const(robot), m.Const(where))))
        return frozenset(out)

    def _drives(self, step: PlanStep) -> bool:
        proc = self._travel[step]
        return isinstance(proc, m.AtomicProcess) and proc.duration.travel_to is not None

    def _drive_spans(self) -> list[tuple[str | None, int, int]]:
        """(robot, start, end) of every travel step, derived once."""
        if "_span_memo" not in self.__dict__:
            self._span_memo = [(s.robot, s.start, s.end) for s in self.steps if self._drives(s)]
        return self._span_memo

    def _drive_index(self) -> dict[str | None, Drives]:
        """Per robot: the ends of its travel steps in step order and where each went, derived once."""
        if "_drive_memo" not in self.__dict__:
            index: dict[str | None, Drives] = {}
            for s in self.steps:
                if self._drives(s):
                    target = m.drive_target(self._travel[s], s.args)
                    ends, targets = index.setdefault(s.robot, ([], []))
                    ends.append(s.end)
                    targets.append(str(target.value) if target is not None else None)
            self._drive_memo = index
        return self._drive_memo

    def location_at(self, robot: str, t: float) -> str | None:
        """Where `robot` stands at `t`: the target of its last travel ended by then."""
        where = self.world.robots[robot].location if robot in self.world.robots else None
        ends, targets = self._drive_index().get(robot, ([], []))
        for target in reversed(targets[:bisect_right(ends, t)]):
            if target is not None:
                return target
        return where
