"""Where each atomic Perform sits in the program: the composite runs and Choice branches around it.

Ruin-and-recreate moves (runtime.improve_ruin) remove the steps of one
scope instance and let the replay rebuild them. A scope is a composite
process's run (its body's atomic Performs, nested composites included) or
one child of a Choice. `scopes_of(model)` lists, for every atomic Perform
URI, its scopes innermost first, through the Performs that perform each
composite (the first performer when several do: scopes above a shared
process are then a guess the replay judges). The goal process is no scope:
ruining it all is planning again.
"""

from __future__ import annotations

from dataclasses import dataclass

from compiler import model as m
from runtime.memo import per_model


@dataclass(frozen=True)
class Scope:
    """A composite's run (`branch` -1) or the `branch`-th child of Choice `uri`; the atomic Performs in it."""

    uri: str
    branch: int
    performs: frozenset[str]
    others: frozenset[str] = frozenset()  # atomic Performs of the Choice's other children

    @property
    def is_branch(self) -> bool:
        return self.branch >= 0

    @property
    def forbid(self) -> frozenset[str]:
        """What a rebuild may not match to take another branch: this child's own Performs."""
        return self.performs - self.others if self.is_branch else frozenset()


Table = dict[str, tuple[Scope, ...]]


@per_model
def scopes_of(model: m.ProcessModel, goal: str) -> Table:
    """Atomic Perform URI -> its scopes, innermost first (cached per model and goal process)."""
    return _Index(model, goal).table()


class _Index:
    """Builds the scope table: performers of each composite, atomic Performs under each construct."""

    def __init__(self, model: m.ProcessModel, goal: str) -> None:
        self.model, self.goal = model, goal
        self.performers: dict[str, list[m.Perform]] = {}
        self.home: dict[str, str] = {}  # Perform URI -> the process whose body holds it
        self.atomic: set[str] = set()  # URIs of the Performs of atomic processes
        self.chains: dict[str, list[tuple[m.Choice, int]]] = {}  # Perform URI -> Choices above it there
        self._under: dict[str, frozenset[str]] = {}
        for proc in model.composite:
            if proc.body is not None:
                self._walk(proc.uri, proc.body, [])

    def _walk(self, home: str, c: m.Construct, above: list[tuple[m.Choice, int]]) -> None:
        if isinstance(c, m.Perform):
            self.home[c.uri], self.chains[c.uri] = home, list(reversed(above))
            proc = self.model.processes.get(c.process)
            if isinstance(proc, m.CompositeProcess):
                self.performers.setdefault(c.process, []).append(c)
            elif isinstance(proc, m.AtomicProcess):
                self.atomic.add(c.uri)
            return
        for k, child in enumerate(m.children(c)):
            self._walk(home, child, above + [(c, k)] if isinstance(c, m.Choice) else above)

    def under(self, c: m.Construct | None, seen: frozenset[str] = frozenset()) -> frozenset[str]:
        """Atomic Perform URIs in `c`, through composite Performs (a recursive process counted once)."""
        if c is None:
            return frozenset()
        out: set[str] = set()
        for x in m.walk(c):
            if not isinstance(x, m.Perform):
                continue
            proc = self.model.processes.get(x.process)
            if isinstance(proc, m.AtomicProcess):
                out.add(x.uri)
            elif isinstance(proc, m.CompositeProcess) and proc.uri not in seen:
                out |= self.under(proc.body, seen | {proc.uri})
        return frozenset(out)

    def run(self, process: str) -> Scope:
        if process not in self._under:
            self._under[process] = self.under(self.model.processes[process].body)  # type: ignore
        return Scope(process, -1, self._under[process])

    def branch(self, choice: m.Choice, k: int) -> Scope:
        mine = self.under(choice.children[k])
        others = frozenset().union(*(self.under(x) for j, x in enumerate(choice.children) if j != k))
        return Scope(choice.uri, k, mine, others)

    def chain(self, perform: str) -> list[Scope]:
        """The scopes around a Perform, innermost first, up to (not including) the goal's run."""
        out: list[Scope] = []
        seen: set[str] = set()
        while perform in self.home and perform not in seen:
            seen.add(perform)
            out += [self.branch(choice, k) for choice, k in self.chains[perform]]
            home = self.home[perform]
            if home == self.goal:
                break
            out.append(self.run(home))
            performers = self.performers.get(home)
            if not performers:
                break
            perform = performers[0].uri
        return out

    def table(self) -> Table:
        return {uri: tuple(self.chain(uri)) for uri in sorted(self.atomic)}
