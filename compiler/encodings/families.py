"""Families: the world's things split into disjoint groups, one flat UP type each.

With one `thing` type for every guest, can and drink kind, a planner's
parameter domains are products over all things: aries gives up on a
HandOver(drink, guest, kind, ...) over 15 things (15^3 combinations) while
it plans at once with drink, guest and kind types of 8, 4 and 3 objects.
Typing stays flat (tamer needs it): a family is a set of things that some
class, class atom or binding of the model connects, so every parameter,
class fluent and argument of one family ranges over exactly that type.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterator

from compiler import model as m

THING = "thing"  # the type of things no class of the model names


class _UnionFind:
    def __init__(self) -> None:
        self.parent: dict[str, str] = {}

    def find(self, x: str) -> str:
        self.parent.setdefault(x, x)
        while self.parent[x] != x:
            self.parent[x] = self.parent[self.parent[x]]
            x = self.parent[x]
        return x

    def union(self, a: str, b: str) -> None:
        ra, rb = self.find(a), self.find(b)
        if ra != rb:
            self.parent[max(ra, rb)] = min(ra, rb)


def _class_node(cls: str) -> str:
    return "class:" + cls


def _term_node(term: m.Term) -> str | None:
    """The node of a term: its class for a variable, itself for an individual, none for data."""
    if isinstance(term, m.Var):
        return None if term.type.startswith(m.XSD) else _class_node(term.type)
    return str(term.value) if term.is_individual else None


class Families:
    """Which family (type name) a thing-class or a thing belongs to."""

    def __init__(self, model: m.ProcessModel, is_thing_class: Callable[[str], bool]) -> None:
        self._uf = _UnionFind()
        robots = {r.uri for r in model.world.robots.values()}
        others = robots | set(model.world.locations) | {h.uri for r in model.world.robots.values()
                                                         for h in r.hardware}
        for thing in model.world.things.values():
            for cls in thing.types:
                self._uf.union(_class_node(cls), thing.uri)

        def linkable(node: str) -> bool:
            if node.startswith("class:"):
                return is_thing_class(node[len("class:"):])
            return node not in others

        for a, b in _links(model):
            if a is not None and b is not None and linkable(a) and linkable(b):
                self._uf.union(a, b)
        self.names = self._name_families(model.world)

    def _name_families(self, world: m.World) -> dict[str, str]:
        """Root -> a readable base name: the class with the most members in the family."""
        members: Counter[tuple[str, str]] = Counter()
        for thing in world.things.values():
            for cls in thing.types:
                members[(self._uf.find(thing.uri), cls)] += 1
        best: dict[str, tuple[int, str]] = {}
        for (root, cls), n in members.items():
            if root not in best or (-n, cls) < (-best[root][0], best[root][1]):
                best[root] = (n, cls)
        return {root: _local(cls) for root, (_, cls) in best.items()}

    def of_thing(self, uri: str) -> str:
        """The family root of a thing (of the world or named in a binding); THING if none."""
        root = self._uf.find(uri) if uri in self._uf.parent else THING
        return root if root in self.names else THING

    def of_class(self, cls: str) -> str:
        """The family root of a class; THING when no thing of the world is in its family."""
        root = self._uf.find(_class_node(cls))
        return root if root in self.names else THING


def _local(uri: str) -> str:
    return uri.rsplit("#", 1)[-1].rsplit("/", 1)[-1].lower()


def _links(model: m.ProcessModel) -> Iterator[tuple[str | None, str | None]]:
    """Pairs of nodes the model says range over the same objects."""
    for proc in model.processes.values():
        for atom in _atoms(proc):
            if len(atom.args) == 1 and atom.predicate != m.FINISHED:
                yield _class_node(atom.predicate), _term_node(atom.args[0])
        if isinstance(proc, m.CompositeProcess) and proc.body is not None:
            yield from _binding_links(model, proc.body)
        if isinstance(proc, m.AtomicProcess):
            for uri, term in proc.assumed:
                yield _class_node(proc.parameter(uri).type), _term_node(term)


def _binding_links(model: m.ProcessModel, body: m.Construct) -> Iterator[tuple[str | None, str | None]]:
    for c in m.walk(body):
        target = model.processes.get(c.process) if isinstance(c, m.Perform) else None
        for uri, term in c.args if target is not None else ():
            try:
                param = target.parameter(uri)
            except KeyError:
                continue
            if not param.is_data:
                yield _class_node(param.type), _term_node(term)


def _atoms(proc: m.Process) -> Iterator[m.Atom]:
    conds: list[m.Condition] = [proc.preconditions] + [r.condition for r in proc.results]
    if isinstance(proc, m.CompositeProcess) and proc.body is not None:
        conds += [getattr(c, "condition", m.TRUE) for c in m.walk(proc.body)]
    for cond in conds:
        yield from m.atoms(cond)
    for r in proc.results:
        yield from (e.atom for e in r.effects)

