"""Which branches and loop exits of a goal program can never be taken, for the makespan bound.

A guard tested at the start of an If-Then-Else or Repeat-While needs some
literals. One that is false at the start can only have been made true by a
step that ran before the test, that is by a perform outside the construct
(its own branches and body run after the test). So if no perform outside the
construct can make it true, that branch (or leaving the loop without a run)
is impossible. FindEmptyDrink = Repeat-While (not SpottedDrink ?d) DetectDrink:
nothing but the loop's own DetectDrink spots ?d, so the loop runs at least once.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from compiler import model as m
from compiler.world import AT
from runtime.timeline import State

Path = tuple[str, ...]  # construct URIs from the goal's body down to a construct


@dataclass(frozen=True)
class Occurrence:
    """One perform of an atomic process in the unfolded goal program."""

    path: Path
    process: m.AtomicProcess
    args: dict[str, m.Term]


def bind(t: m.Term, env: dict[str, m.Term]) -> m.Term:
    """A term with the enclosing composite's arguments filled in."""
    return env.get(t.id, t) if isinstance(t, m.Var) else t


SCOPE = "\u241f"  # joins a variable's URI and the composite run it belongs to


def scoped(t: m.Term, env: dict[str, m.Term], scope: str) -> m.Term:
    """`bind`, and a variable of this composite run (not an argument) named apart from other runs'."""
    if isinstance(t, m.Var) and t.id not in env:
        return m.Var(t.id + SCOPE + scope, t.type)
    return bind(t, env)


def plain(t: m.Term) -> m.Term:
    """A term without the run it belongs to (for caches that only look at types)."""
    return m.Var(t.id.split(SCOPE, 1)[0], t.type) if isinstance(t, m.Var) else t


def occurrences(model: m.ProcessModel, c: m.Construct | None, env: dict[str, m.Term],
                path: Path = (), stack: tuple[str, ...] = ()) -> Iterator[Occurrence]:
    """Every atomic perform under `c`, composites unfolded once (recursion cut as the bound does)."""
    if c is None:
        return
    here = path + (c.uri,)
    if isinstance(c, m.Perform):
        proc = model.process(c.process)
        args = {uri: bind(t, env) for uri, t in c.args}
        if isinstance(proc, m.AtomicProcess):
            yield Occurrence(here, proc, args)
        elif proc.uri not in stack:
            yield from occurrences(model, proc.body, args, here, stack + (proc.uri,))
        return
    for child in m.children(c):
        yield from occurrences(model, child, env, here, stack)


def literals(c: m.Condition) -> list[m.Atom | m.Not]:
    """Literals every way of making `c` true needs (atoms and negated atoms of its conjunction)."""
    if isinstance(c, m.Atom):
        return [c]
    if isinstance(c, m.And):
        return [x for a in c.args for x in literals(a)]
    if isinstance(c, m.Not):
        inner = c.arg
        if isinstance(inner, m.Atom):
            return [c]
        if isinstance(inner, m.Not):
            return literals(inner.arg)
        if isinstance(inner, m.Or):
            return [x for a in inner.args for x in literals(m.Not(a))]
    return []  # disjunctions and comparisons: no literal is needed in every case


def _fits(effect: m.Term, wanted: m.Term) -> bool:
    """Whether a perform's effect argument may equal the literal's argument."""
    if isinstance(effect, m.Var) or isinstance(wanted, m.Var):
        return True
    return effect.value == wanted.value


class Guards:
    """Answers whether a construct's guard can hold when it is tested."""

    def __init__(self, model: m.ProcessModel, found: list[Occurrence], initial: frozenset[m.Atom]):
        self.model = model
        self.state = State(initial, model.world)
        self._initially: dict[m.Atom | m.Not, bool] = {}  # every guest asks the same guard
        self.changing: dict[str, list[Occurrence]] = {}  # predicate (or finished process) -> performs
        for o in found:
            keys = {e.atom.predicate for r in o.process.results for e in r.effects} | {o.process.uri}
            for key in keys:
                self.changing.setdefault(key, []).append(o)

    def impossible(self, needed: m.Condition, path: Path, env: dict[str, m.Term]) -> bool:
        """Whether `needed` has a literal false at the start that no perform outside `path` makes true."""
        for lit in literals(needed):
            ground = m.map_terms(lit, lambda t: bind(t, env))
            atom, positive = (ground.arg, False) if isinstance(ground, m.Not) else (ground, True)
            if not self._by_effects(atom, positive) or self._holds(ground):
                continue
            outside = (o for o in self._candidates(atom) if o.path[:len(path)] != path)
            if not any(self._makes(o, atom, positive) for o in outside):
                return True
        return False

    def _holds(self, literal: m.Atom | m.Not) -> bool:
        """Whether a ground literal holds at the start (cached)."""
        if literal not in self._initially:
            self._initially[literal] = self.state.holds(literal, {})
        return self._initially[literal]

    def _by_effects(self, atom: m.Atom, positive: bool) -> bool:
        """Whether only the effects of steps change the literal (so its producers can be listed)."""
        # not where robots stand (travel moves them), not a retraction of finished (the executive's),
        # not finished of a composite (no step adds it: left undecided rather than called impossible)
        if atom.predicate == AT:
            return False
        if atom.predicate == m.FINISHED:
            target = self.model.processes.get(str(atom.args[0].value)) if atom.args else None
            return positive and isinstance(target, m.AtomicProcess)
        return True

    def _candidates(self, atom: m.Atom) -> list[Occurrence]:
        """Performs with an effect on the atom's predicate or a related class (or of finished's process)."""
        if atom.predicate == m.FINISHED:
            return self.changing.get(str(atom.args[0].value), [])
        world = self.model.world
        return [o for pred, found in self.changing.items() if pred == atom.predicate
                or world.is_subclass(pred, atom.predicate) or world.is_subclass(atom.predicate, pred)
                for o in found]

    def _makes(self, o: Occurrence, atom: m.Atom, positive: bool) -> bool:
        """Whether performing `o` may add (positive) or delete `atom`."""
        if atom.predicate == m.FINISHED:
            return bool(atom.args) and o.process.uri == atom.args[0].value
        for r in o.process.results:
            for e in r.effects:
                if e.positive == positive and self._same(e.atom, atom, o.args):
                    return True
        return False

    def _same(self, effect: m.Atom, atom: m.Atom, args: dict[str, m.Term]) -> bool:
        """Whether a perform's effect may make the literal's atom (related predicate, arguments fit)."""
        world = self.model.world
        related = effect.predicate == atom.predicate or world.is_subclass(effect.predicate, atom.predicate) \
            or world.is_subclass(atom.predicate, effect.predicate)
        return related and len(effect.args) == len(atom.args) and all(
            _fits(bind(a, args), b) for a, b in zip(effect.args, atom.args, strict=True))
