"""Which values a composite run's variables can take, by the fixed facts its sure steps need.

A run of ServeByTray ends with Deliver, which needs ofKind(?drink, ?kind), and
the guest's order is planned as cola (AskOrder's op:assumedValue). No effect
changes ofKind, so the run's PickUp takes one of the cola cans, and a storage
supplies the runs no more often than it holds cola (runtime.bound_places
capacity): with four storages of three colas each, twelve guests need all four,
where counting every full drink (5 + 5 + 4 + 4) three would do.

Only the steps every complete run makes count (not those under a Choice,
If-Then-Else or Repeat-While), and only facts no effect of the model changes
that relate two or more things (class atoms are left to the variables' types).
The values hold inside that run: the bound applies them to the steps walked in
it, so a variable handed in from a Choice branch is not narrowed in the other.
"""

from __future__ import annotations

from collections.abc import Iterator

from compiler import model as m
from compiler.world import AT
from runtime.bound_guards import bind, scoped

Allowed = dict[m.Var, frozenset[str]]  # variable -> the values it may take; absent: any of its type
SURE = (m.Sequence, m.SplitJoin, m.Split, m.AnyOrder)  # every child runs
ONCE = (m.RepeatUntil,)  # the body runs at least once


def fixed_predicates(model: m.ProcessModel) -> frozenset[str]:
    """Predicates of the world's facts that no effect adds or deletes (robots' places move by travel)."""
    changed = {e.atom.predicate for p in model.atomic for r in p.results for e in r.effects}
    return frozenset(a.predicate for a in model.world.facts) - changed - {AT, m.FINISHED}


class Kinds:
    """Narrows a composite run's variables to the values its sure steps' fixed facts admit."""

    def __init__(self, model: m.ProcessModel):
        self.model = model
        fixed = fixed_predicates(model)
        self.facts: dict[str, list[m.Atom]] = {}
        for atom in model.world.facts:
            if atom.predicate in fixed:
                self.facts.setdefault(atom.predicate, []).append(atom)

    def allowed(self, body: m.Construct | None, env: dict[str, m.Term], scope: str,
                known: dict[m.Term, m.Const]) -> Allowed:
        """Values of the variables the run's sure steps constrain; `known` gives planned values
        (assumed outputs) of variables that are already filled."""
        out: Allowed = {}
        for proc, args in self._sure(body, env, scope, ()):
            for atom in m.conjuncts(proc.preconditions):
                if not isinstance(atom, m.Atom) or len(atom.args) < 2 or atom.predicate not in self.facts:
                    continue  # class atoms: the variable's type says as much
                terms = tuple(_known(bind(a, args), known) for a in atom.args)
                free = {t for t in terms if isinstance(t, m.Var)}
                if len(free) != 1:
                    continue
                var = free.pop()
                values = frozenset(self._values(atom.predicate, terms, var))
                out[var] = out[var] & values if var in out else values
        return out

    def _values(self, pred: str, terms: tuple[m.Term, ...], var: m.Var) -> Iterator[str]:
        """Values of `var` that make pred(terms) one of the world's facts."""
        for fact in self.facts[pred]:
            if len(fact.args) != len(terms):
                continue
            value = {str(f.value) for f, t in zip(fact.args, terms, strict=True) if t == var}
            if len(value) == 1 and all(t == var or f == t for f, t in zip(fact.args, terms, strict=True)):
                yield value.pop()

    def _sure(self, c: m.Construct | None, env: dict[str, m.Term], scope: str,
              stack: tuple[str, ...]) -> Iterator[tuple[m.AtomicProcess, dict[str, m.Term]]]:
        """The atomic steps every complete run of `c` makes, with their arguments named as the bound's
        walk names them (a nested run's own variables get a name of their own: they are not asked)."""
        if isinstance(c, m.Perform):
            proc = self.model.process(c.process)
            args = {uri: scoped(t, env, scope) for uri, t in c.args}
            if isinstance(proc, m.AtomicProcess):
                yield proc, args
            elif isinstance(proc, m.CompositeProcess) and proc.uri not in stack:
                yield from self._sure(proc.body, args, f"{scope}/{c.uri}", stack + (proc.uri,))
        elif isinstance(c, SURE):
            for child in c.children:
                yield from self._sure(child, env, scope, stack)
        elif isinstance(c, ONCE):
            yield from self._sure(c.body, env, scope, stack)


def _known(t: m.Term, known: dict[m.Term, m.Const]) -> m.Term:
    """A term with a planned value filled in."""
    return known.get(t, t) if isinstance(t, m.Var) else t
