"""Interchangeable individuals: the constructive planner offers one step per class of twins.

On a big party a PickUp is offered for every drink in storage, although the
colas standing at one table are alike: same types, same facts but for their
own names. Two such individuals are twins in a state when swapping them maps
its facts onto themselves, so a step on one and the same step on the other
lead to states that differ only by the swap; the planner (runtime.greedy_steps)
keeps one of them per class. An individual is never a twin when something
names it: a robot or a location (positions and travel live outside the facts),
a constant of a process or of the goal, a value a configuration has bound, or an
argument of a step still running (its effects are still to come).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Iterator

from compiler import model as m
from runtime.timeline import few_differ

MAX_STATES = 256  # states whose signatures are kept before the cache starts afresh
Signature = tuple  # an individual's types and its facts with its own name blanked
Classer = Callable[[m.Const], object]  # a value -> its twin class (itself when it has none)


def _constants(value: object) -> Iterator[m.Const]:
    """Every constant inside a model object (conditions, constructs, processes), recursively."""
    if isinstance(value, m.Const):
        yield value
    elif isinstance(value, (tuple, list, frozenset, set)):
        for item in value:
            yield from _constants(item)
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            yield from _constants(getattr(value, f.name))


def named(model: m.ProcessModel) -> frozenset[str]:
    """Individuals the model itself names: robots, locations, constants of processes."""
    out = set(model.world.robots) | set(model.world.locations)
    for proc in model.processes.values():
        out |= {str(c.value) for c in _constants(proc) if c.is_individual}
    return frozenset(out)


class Twins:
    """Signatures of the individuals of states, remembered per fact set."""

    def __init__(self, model: m.ProcessModel):
        self.types = {i.uri: i.types for i in model.world.individuals()}
        self.named = named(model)
        self.memo: dict[int, tuple[frozenset[m.Atom], dict[str, Signature]]] = {}
        self.last: tuple[frozenset[m.Atom], dict[str, Signature]] | None = None  # a patch's base

    def signatures(self, facts: frozenset[m.Atom]) -> dict[str, Signature]:
        """Individual URI -> its types and its facts with its own name blanked.

        Worked out from the last fact set asked about when the two differ by a
        few facts (neighbouring states of a search differ by one step's
        effects), else in one pass over `facts`.
        """
        hit = self.memo.get(id(facts))
        if hit is not None and hit[0] is facts:
            return hit[1]
        if len(self.memo) > MAX_STATES:
            self.memo.clear()
        last = self.last
        if last is not None and few_differ(last[0], facts):
            sigs = self._patched(last[0], last[1], facts)
        else:
            sigs = self._fresh(facts)
        self.memo[id(facts)] = self.last = (facts, sigs)
        return sigs

    def _fresh(self, facts: frozenset[m.Atom]) -> dict[str, Signature]:
        found: dict[str, list] = {}
        for fact in facts:
            for uri, entry in _entries(fact):
                found.setdefault(uri, []).append(entry)
        return {uri: (self.types.get(uri), frozenset(entries)) for uri, entries in found.items()}

    def _patched(self, old: frozenset[m.Atom], sigs: dict[str, Signature],
                 facts: frozenset[m.Atom]) -> dict[str, Signature]:
        """`sigs` of `old` changed into those of `facts` (only the individuals of changed facts)."""
        gone: dict[str, set] = {}
        came: dict[str, set] = {}
        for changes, fs in ((gone, old - facts), (came, facts - old)):
            for fact in fs:
                for uri, entry in _entries(fact):
                    changes.setdefault(uri, set()).add(entry)
        out = dict(sigs)
        for uri in gone.keys() | came.keys():
            before = sigs[uri][1] if uri in sigs else frozenset()
            entries = (before - gone.get(uri, set())) | came.get(uri, set())
            if entries:
                out[uri] = (self.types.get(uri), frozenset(entries))
            else:
                out.pop(uri, None)
        return out

    def classer(self, facts: frozenset[m.Atom], pinned: frozenset[str]) -> Classer:
        """A function giving a value's twin class in `facts` (the value itself when it has none)."""
        sigs = self.signatures(facts)

        def cls(value: m.Const) -> object:
            uri = str(value.value)
            if not value.is_individual or uri in pinned or uri in self.named:
                return value
            return sigs.get(uri, (self.types.get(uri), frozenset()))

        return cls


def _entries(fact: m.Atom) -> Iterator[tuple[str, tuple]]:
    """(individual URI, the fact with that place blanked) for each individual argument of the fact."""
    args = fact.args
    for i, a in enumerate(args):
        if isinstance(a, m.Const) and a.is_individual:
            yield str(a.value), (fact.predicate, tuple(None if j == i else x for j, x in enumerate(args)))


def goal_named(goal: m.Goal) -> frozenset[str]:
    """Individuals the goal's inputs name."""
    return frozenset(str(c.value) for c in _constants(goal.inputs) if c.is_individual)


def pins(configs: Iterable[tuple[object, frozenset]], running: Iterable,
         also: frozenset[str]) -> frozenset[str]:
    """Individuals a configuration has bound, a running step names, or `also` holds (never twins)."""
    out = {str(c.value) for _, env in configs for _, c in env if c.is_individual} | also
    out |= {str(v.value) for step in running for _, v in step.args if v.is_individual}
    return frozenset(out)
