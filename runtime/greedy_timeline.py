"""Timelines that grow by one step, and the interpreter's progress on them.

The constructive planner adds one step at a time, each starting no earlier
than the ones before, so the world before the new step's start is unchanged:
`GrowingTimeline.extend` keeps those states and replays only the events from
the new start on (the plain runtime.timeline.Timeline replays every step, and
the interpreter asks it for the same states again and again, so both caches
matter on long plans). `advance` is runtime.program.progress for one step on
such a timeline; the validator still checks the finished plan the plain way.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field, replace

from compiler import model as m
from compiler.world import AT
from runtime.plan import PlanStep

# progress's own loop, for one step on a given timeline: the interpreter keeps these private
from runtime.program import Ctx, Program, _trans
from runtime.timeline import State, Timeline, few_differ


@dataclass(frozen=True)
class IndexedState(State):
    """A State whose facts are looked up by predicate and first argument, not scanned."""

    classes: dict[str, tuple[m.Atom, ...]] = field(default_factory=dict, compare=False, hash=False)
    index: dict[tuple, list[m.Atom]] = field(default_factory=dict, compare=False, hash=False)

    def candidates(self, atom: m.Atom) -> Iterator[m.Atom]:
        """As State.candidates: facts of the predicate, robot positions, class instances."""
        first = atom.args[0] if atom.args else None
        individual = isinstance(first, m.Const) and first.is_individual
        for fact in self.index.get((atom.predicate, first) if individual else (atom.predicate,), ()):
            if not self._moved(fact):
                yield fact
        if atom.predicate == AT:
            yield from self.positions or ()
        if len(atom.args) == 1:
            yield from self.classes.get(atom.predicate, ())


def _keys(fact: m.Atom) -> Iterator[tuple]:
    """The keys of `fact_index` under which the fact is listed."""
    yield (fact.predicate,)
    first = fact.args[0] if fact.args else None
    if isinstance(first, m.Const) and first.is_individual:
        yield (fact.predicate, first)


def fact_index(facts: frozenset[m.Atom]) -> dict[tuple, list[m.Atom]]:
    """Facts by predicate, and by predicate and first argument when that is an individual."""
    index: dict[tuple, list[m.Atom]] = {}
    for fact in facts:
        for key in _keys(fact):
            index.setdefault(key, []).append(fact)
    return index


class FactIndexes:
    """`fact_index` per fact set of a search, each patched from the last one made when few facts differ
    (a state's neighbours differ by one step's effects; indexing every fact anew was a twentieth of a
    step at 8x30). The lists are shared between indexes: never change one."""

    def __init__(self) -> None:
        self.made: dict[frozenset[m.Atom], dict[tuple, list[m.Atom]]] = {}
        self.last: tuple[frozenset[m.Atom], dict[tuple, list[m.Atom]]] | None = None

    def of(self, facts: frozenset[m.Atom]) -> dict[tuple, list[m.Atom]]:
        """The index of `facts`."""
        index = self.made.get(facts)
        if index is None:
            if len(self.made) >= MAX_INDEXES:
                self.made.clear()
            last = self.last
            patch = last is not None and few_differ(last[0], facts)
            index = self.made[facts] = _patched(*last, facts) if patch else fact_index(facts)  # type: ignore
            self.last = (facts, index)
        return index


def _patched(old: frozenset[m.Atom], index: dict[tuple, list[m.Atom]],
             facts: frozenset[m.Atom]) -> dict[tuple, list[m.Atom]]:
    """`index` of `old` changed into that of `facts` (the lists of changed keys made anew)."""
    gone, came = old - facts, facts - old
    added: dict[tuple, list[m.Atom]] = {}
    for fact in came:
        for key in _keys(fact):
            added.setdefault(key, []).append(fact)
    out = dict(index)
    for key in {k for fact in gone for k in _keys(fact)} | added.keys():
        kept = [f for f in index.get(key, ()) if f not in gone] + added.get(key, [])
        if kept:
            out[key] = kept
        else:
            del out[key]
    return out


def class_atoms(world: m.World) -> dict[str, tuple[m.Atom, ...]]:
    """Class -> the unary atoms its instances make true (what State.candidates derives each time)."""
    out: dict[str, list[m.Atom]] = {}
    for ind in world.individuals():
        for cls in ind.types:
            out.setdefault(cls, []).append(m.Atom(cls, (m.Const(ind.uri),)))
    return {cls: tuple(atoms) for cls, atoms in out.items()}


MAX_INDEXES = 256  # fact sets indexed per search before the index cache starts afresh
MAX_INTERNED = 4096  # fact and position sets kept unique per search before that table starts afresh


def _intern(table: dict[frozenset, frozenset], atoms: frozenset) -> frozenset:
    """The one object of `table` equal to `atoms` (added if new).

    An extension replays every state from the new step's start on, and most
    of them equal states of the timeline it extends (a drive changes no facts
    until it ends): one object per content lets the caches keyed on a state's
    identity (Grounder.candidates, Twins, the dead-end tests) hit across nodes.
    """
    return table.setdefault(atoms, atoms)


class GrowingTimeline(Timeline):
    """A Timeline that remembers states and locations and can be extended by a later-starting step."""

    def __init__(self, model: m.ProcessModel, steps: Iterable[PlanStep]):
        super().__init__(model, steps)
        self.model = model
        self.classes = class_atoms(model.world)
        self.indexes = FactIndexes()  # shared by extensions
        self.interned: dict[frozenset, frozenset] = {}  # shared by extensions (see _intern)
        self._seen_states: dict[float, State] = {}
        self._seen_where: dict[tuple[str, float], str | None] = {}

    def state_at(self, t: float) -> State:
        if t not in self._seen_states:
            plain = super().state_at(t)
            positions = _intern(self.interned, plain.positions) if plain.positions is not None else None
            self._seen_states[t] = IndexedState(plain.facts, plain.world, positions, self.classes,
                                                self.indexes.of(plain.facts))
        return self._seen_states[t]

    def location_at(self, robot: str, t: float) -> str | None:
        key = (robot, t)
        if key not in self._seen_where:
            self._seen_where[key] = super().location_at(robot, t)
        return self._seen_where[key]

    def extend(self, step: PlanStep) -> GrowingTimeline:
        """This timeline plus `step`, which starts no earlier than any step here."""
        new = object.__new__(GrowingTimeline)
        new.model, new.world, new._initial, new.classes = self.model, self.world, self._initial, self.classes
        new._model = self.model
        new.indexes = self.indexes
        new.interned = self.interned if len(self.interned) < MAX_INTERNED else {}
        new.steps = sorted([*self.steps, step], key=lambda s: (s.end, s.start, s.process))
        new._travel = {**self._travel, step: self.model.processes.get(step.process)}
        new._seen_states, new._seen_where = {}, {}
        split = (step.start, 0 if step.duration == 0 else 1)  # the new step's first event
        keep = bisect_left(self._times, split)
        new._times, new._states = self._times[:keep], self._states[:keep]
        facts = set(self._states[keep - 1] if keep else self._initial)
        new._replay(facts, [e for e in new._events() if e[:2] >= split])
        new._states[keep:] = [_intern(new.interned, s) for s in new._states[keep:]]
        self._pass_index(new, [step])
        return new


def advance(program: Program, step: PlanStep, timeline: Timeline) -> Program | None:
    """The program after `step` (runtime.program.progress for one step); None if it does not fit.

    `timeline` must hold the program's steps and `step`.
    """
    ctx = Ctx(program.static, timeline, consumed=len(program.steps), now=step.start)
    following = dict.fromkeys(c for node, env in program.configs for c in _trans(node, env, step, ctx))
    if not following:
        return None
    return replace(program, configs=tuple(following), steps=program.steps + (step,))
