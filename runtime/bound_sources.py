"""Where a robot must have been before it uses up a fact: at the step that made the fact true.

HandOver uses up holding(robot, drink), which holds at no start; only PickUp
adds holding, for its own robot, after driving it to where the drink
stands. So before any HandOver its robot stood at a place where a drink of
the HandOver's type can stand, whichever PickUp that was: a visit, before
the HandOver's own drive (runtime.bound_order), even when the program's own
PickUp is skipped (ServeByArm picks up only when not holding the drink).
"""

from __future__ import annotations

from compiler import model as m
from runtime.bound_guards import bind
from runtime.bound_places import Capacity, Places, conjuncts
from runtime.bound_supply import Supply

SOURCE = "source"  # the last element of a source visit's path


def source_places(model: m.ProcessModel, places: Places, supplies: dict[str, Supply], proc: m.AtomicProcess,
                  args: dict[str, m.Term]) -> list[tuple[frozenset[str], Capacity]]:
    """For each fact the step uses up on its own robot, the places one of its makers drove that robot to,
    and how often a maker can run at each (runtime.bound_places; None: not known)."""
    deleted = {e.atom for r in proc.results if r.condition == m.TRUE for e in r.effects if not e.positive}
    out = []
    for atom in conjuncts(proc.preconditions):
        sup = supplies.get(atom.predicate)
        if sup is None or sup.initial or atom not in deleted or not _on_agent(atom, proc):
            continue
        found, capacity = _maker_places(model, places, atom.predicate, [bind(a, args) for a in atom.args])
        if found:
            out.append((found, capacity))
    return out


def _on_agent(atom: m.Atom, proc: m.AtomicProcess) -> bool:
    """Whether the atom's first argument is the process's own robot."""
    return bool(atom.args) and isinstance(atom.args[0], m.Var) and atom.args[0].id == proc.agent


def _maker_places(model: m.ProcessModel, places: Places, pred: str,
                  wanted: list[m.Term]) -> tuple[frozenset[str], Capacity]:
    """Places the makers of pred(wanted...) drive their own robot to (empty: not known they all do), and
    the capacity of those places when one maker alone can make it."""
    found: set[str] = set()
    capacity: list[Capacity] = []
    for maker in model.atomic:
        for effect in (e.atom for r in maker.results for e in r.effects if e.positive):
            if effect.predicate != pred:
                continue
            if not (maker.duration.travel_to and _on_agent(effect, maker)) or len(effect.args) != len(wanted):
                return frozenset(), None  # a maker that may not move its own robot there
            mapped = {p.uri: p.var for p in maker.parameters}
            mapped.update((a.id, w) for a, w in zip(effect.args, wanted, strict=True) if isinstance(a, m.Var))
            found |= set(places.of(maker, mapped))
            capacity.append(places.capacity(maker, mapped))
    return frozenset(found), capacity[0] if len(capacity) == 1 else None
