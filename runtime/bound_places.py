"""Where the travel target of a step may be, and how early a robot can get there, for the makespan bound.

A target is the location given, or one of its class that a precondition such
as at(?drink, ?loc) can ever pin it to (true at the start, or added by some
effect of the model): PickUp of a full drink goes to the bar or the fridge.
"""

from __future__ import annotations

from compiler import model as m
from compiler.world import AT
from runtime.bound_guards import bind, plain

Capacity = tuple[tuple[str, int], ...] | None  # sorted (place, how often a step may run there); None: any


def conjuncts(c: m.Condition) -> list[m.Atom]:
    """The positive atoms a condition needs in every case (top-level conjunction)."""
    if isinstance(c, m.Atom):
        return [c]
    if isinstance(c, m.And):
        return [a for x in c.args for a in conjuncts(x)]
    return []


def initial_atoms(world: m.World) -> set[m.Atom]:
    """Facts true at the start: the world's, plus where every robot and thing stands."""
    located = [*world.robots.values(), *world.things.values()]
    where = {m.Atom(AT, (m.Const(x.uri), m.Const(x.location))) for x in located if x.location}
    return set(world.facts) | where


class Places:
    """Which locations a travel target can stand for in a legal execution."""

    def __init__(self, model: m.ProcessModel):
        self.world = model.world
        self.possible: dict[str, list[m.Atom]] = {}  # predicate -> atoms true at the start or added
        added = [e.atom for p in model.atomic for r in p.results for e in r.effects if e.positive]
        for atom in [*initial_atoms(model.world), *added]:
            self.possible.setdefault(atom.predicate, []).append(atom)
        self.added_at = [a for a in added if a.predicate == AT and len(a.args) == 2]
        self._members: dict[str, frozenset[str]] = {}
        self._of: dict[tuple, list[str]] = {}  # one party asks the same of every guest's steps
        self._reach: dict[tuple, int] = {}
        self._capacity: dict[tuple, Capacity] = {}
        # values the composite run being walked leaves its variables (runtime.bound_kinds); set by the bound
        self.allowed: dict[m.Var, frozenset[str]] = {}

    def members(self, cls: str) -> frozenset[str]:
        """URIs of the individuals of a class (cached: asked once per atom and step)."""
        if cls not in self._members:
            self._members[cls] = frozenset(i.uri for i in self.world.instances(cls))
        return self._members[cls]

    def _key(self, proc: m.AtomicProcess, args: dict[str, m.Term]) -> tuple:
        """A cache key: the process, its arguments apart from their runs, and what those runs allow."""
        narrowed = frozenset((uri, self.allowed[t]) for uri, t in args.items()
                             if isinstance(t, m.Var) and t in self.allowed)
        return proc.uri, frozenset((uri, plain(t)) for uri, t in args.items()), narrowed

    def of(self, proc: m.AtomicProcess, args: dict[str, m.Term]) -> list[str]:
        """Locations the step's target may be (cached per process and arguments)."""
        key = self._key(proc, args)
        if key not in self._of:
            self._of[key] = self._find(proc, args)
        return self._of[key]

    def capacity(self, proc: m.AtomicProcess, args: dict[str, m.Term]) -> Capacity:
        """How often the step can run at each of its places, when it takes away an object standing
        there (PickUp deletes at(drink, location)) that nothing can bring back: once per object of the
        object's class that stands there at the start (of those the run allows the object: a guest's
        run takes a can of the ordered kind). None when that is not known to be bounded."""
        key = self._key(proc, args)
        if key not in self._capacity:
            self._capacity[key] = self._capacity_of(proc, args)
        return self._capacity[key]

    def _capacity_of(self, proc: m.AtomicProcess, args: dict[str, m.Term]) -> Capacity:
        """`capacity`, uncached."""
        target = proc.duration.travel_to
        deleted = {e.atom for r in proc.results if r.condition == m.TRUE for e in r.effects if not e.positive}
        for atom in conjuncts(proc.preconditions):
            where = atom.args[1] if atom.predicate == AT and len(atom.args) == 2 else None
            if isinstance(where, m.Var) and where.id == target and atom in deleted:
                thing = bind(atom.args[0], args)
                if isinstance(thing, m.Var) and self.members(thing.type):
                    return self._counts(thing, self.of(proc, args))
        return None

    def _counts(self, thing: m.Var, places: list[str]) -> Capacity:
        """Objects `thing` may be standing at each place at the start; None if an effect may put an
        object of its class there."""
        for atom in self.added_at:
            obj, where = atom.args
            if self._unifies(obj, m.Var("", thing.type)) and set(self._values(where) or places) & set(places):
                return None  # an effect may bring an object of the class back to one of the places
        members, counts = self._may_be(thing), dict.fromkeys(places, 0)
        for atom in initial_atoms(self.world):
            if atom.predicate == AT and atom.args[1].value in counts and atom.args[0].value in members:
                counts[str(atom.args[1].value)] += 1
        return tuple(sorted(counts.items()))

    def reach(self, robots: list[m.Robot], places: list[str]) -> int:
        """`release` of a step (cached per robots and places)."""
        key = (tuple(r.uri for r in robots), tuple(places))
        if key not in self._reach:
            self._reach[key] = release(self.world, robots, places)
        return self._reach[key]

    def _find(self, proc: m.AtomicProcess, args: dict[str, m.Term]) -> list[str]:
        """Locations the step's target may be (its class, cut down by pinning preconditions)."""
        target_param = proc.duration.travel_to or ""
        target = args.get(target_param)
        places = set(targets(self.world, target))
        if not isinstance(target, m.Var):
            return sorted(places)
        for atom in conjuncts(proc.preconditions):
            slots = [i for i, a in enumerate(atom.args) if a == m.Var(target_param, a.type)]
            if len(slots) == 1:
                others = tuple(bind(a, args) for a in atom.args)
                pinned = self._pinned(atom.predicate, others, slots[0])
                if pinned is not None:
                    places &= pinned
        return sorted(places)

    def _pinned(self, pred: str, others: tuple[m.Term, ...], slot: int) -> set[str] | None:
        """Values at `slot` that can make pred(others) true; None when anything can."""
        rest = [a for i, a in enumerate(others) if i != slot]
        if pred == m.FINISHED or (pred == AT and any(self._maybe_robot(a) for a in rest)):
            return None  # robots move by travel, not by effects
        out: set[str] = set(self.members(pred)) if len(others) == 1 else set()  # class atoms hold by type
        for atom in self.possible.get(pred, ()):
            if len(atom.args) != len(others):
                continue
            pairs = [(a, b) for i, (a, b) in enumerate(zip(atom.args, others, strict=True)) if i != slot]
            if all(self._unifies(a, b) for a, b in pairs):
                values = self._values(atom.args[slot])
                if values is None:
                    return None
                out |= values
        return out

    def _values(self, t: m.Term) -> set[str] | None:
        """What an effect's argument may be; None when its class names no individual (anything)."""
        if isinstance(t, m.Const):
            return {str(t.value)}
        return set(self.members(t.type)) or None

    def _maybe_robot(self, t: m.Term) -> bool:
        """Whether a term may stand for a robot (robots move by travel, not by effects)."""
        if isinstance(t, m.Const):
            return t.value in self.world.robots
        return any(t.type in r.types for r in self.world.robots.values()) or not self.members(t.type)

    def _unifies(self, fact: m.Term, wanted: m.Term) -> bool:
        """Whether one argument of a possible atom can equal one of the needed atom."""
        if isinstance(fact, m.Var):
            return True
        if isinstance(wanted, m.Const):
            return fact.value == wanted.value
        members = self._may_be(wanted)
        return not members or fact.value in members  # a class with no members: could be anything

    def _may_be(self, var: m.Var) -> frozenset[str]:
        """The individuals a variable may stand for: of its class, and of those its run allows."""
        allowed = self.allowed.get(var)
        return self.members(var.type) if allowed is None else self.members(var.type) & allowed


def targets(world: m.World, target: m.Term | None) -> list[str]:
    """Locations a travel target may stand for: the one given, or every one of its class."""
    if isinstance(target, m.Const):
        return [str(target.value)] if target.value in world.locations else []
    if isinstance(target, m.Var):
        return [loc.uri for loc in world.locations.values() if target.type in loc.types]
    return []


def release(world: m.World, robots: list[m.Robot], places: list[str]) -> int:
    """Earliest end of the drive of a step: the nearest capable robot's travel from its start."""
    if any(r.location not in world.locations for r in robots):
        return 0  # a robot placed nowhere starts where it first drives to
    times = [world.travel_ticks(r.uri, r.location, loc) for loc in places for r in robots]
    return min(times, default=0)
