"""Shared modelling of every encoding: kinds, objects, world fluents, initial state.

Typing is flat (tamer needs it): one UP type per kind of individual (robot,
location, hardware, value, and `thing` for things no class names), plus one
type per family of things (compiler.encodings.families), so that parameter
domains stay small. Class membership is a static unary
fluent `is_<Class>(x)`; properties are binary fluents, overloaded by argument
kinds when one property links different kinds (`at` for robots and things).
Data literals are objects of type `value`; numeric comparisons between them
are static fluents precomputed over all value objects.
"""

from __future__ import annotations

import itertools
import logging
import math
from collections.abc import Callable
from typing import Any

import unified_planning.shortcuts as ups
from unified_planning.model import Fluent, Object, Parameter

from compiler import model as m
from compiler.encodings.families import THING, Families
from compiler.errors import ModelError
from compiler.names import NameTable

log = logging.getLogger(__name__)

OP = "http://owlsplan.org/vocab#"
AT = OP + "at"
OWL_THING = "http://www.w3.org/2002/07/owl#Thing"
KINDS = ("robot", "location", "hardware", "thing", "value")
ROOT_CLASSES = {m.ROBOT_CLASS: "robot", m.LOCATION_CLASS: "location", m.HARDWARE_CLASS: "hardware"}
MAX_INT = 10**6  # aries rejects much larger integer bounds
# beyond this many (robot, from, to) entries, travel is tabled per speed class instead (robots of
# one speed share a row): aries' server refuses problems over 4 MB, and 8 robots x 84 places is 9 MB
TRAVEL_TABLE_LIMIT = 20_000
COMPARE_FLUENTS: dict[str, tuple[str, Callable[[float, float], bool]]] = {
    "<": ("less", lambda a, b: a < b),
    "<=": ("less_eq", lambda a, b: a <= b),
    ">": ("greater", lambda a, b: a > b),
    ">=": ("greater_eq", lambda a, b: a >= b),
}


def literal_key(c: m.Const) -> str:
    """A stable URI-like key for a data literal."""
    return f'"{c.value}"^^{c.datatype}'


class Builder:
    """Owns the UP problem under construction and everything named in it."""

    def __init__(self, model: m.ProcessModel, problem: Any, names: NameTable) -> None:
        self.model, self.world, self.problem, self.names = model, model.world, problem, names
        self.types = {k: ups.UserType(names.add(k, "type", "kind:" + k)) for k in KINDS}
        self.families = Families(model, lambda cls: self._root_kind(cls) is None)
        self.family_kind = {THING: THING}  # family root -> kind (its type's name)
        for root, base in sorted(self.families.names.items(), key=lambda x: x[1]):
            kind = names.fresh(base, "type", "family:" + root)
            self.types[kind], self.family_kind[root] = ups.UserType(kind), kind
        self.objects: dict[str, Object] = {}  # individual URI or literal key -> object
        self.consts: dict[str, m.Const] = {}  # object name -> model constant
        self.fluents: dict[tuple, Fluent] = {}
        self.fluent_kinds: dict[str, tuple[str, ...]] = {}  # fluent name -> argument kinds
        self.travel: dict[tuple[str, str, str], int] = {}  # (robot, from, to) object names
        self._kind_cache: dict[str, str] = {}
        self.resources = True  # busy/free fluents for robots, hardware, locations
        for ind in self.world.individuals():
            self._add_object(ind.uri, ind.name, self.kind_of_individual(ind), m.Const(ind.uri))
        self.speeds = self._speed_classes()

    def _speed_classes(self) -> dict[str, Object] | None:
        """Robot URI -> its speed-class object, when a per-robot travel table would be too large."""
        robots, places = list(self.world.robots.values()), len(self.world.locations)
        distinct = sorted({r.speed for r in robots})
        if len(robots) * places * places <= TRAVEL_TABLE_LIMIT or len(distinct) == len(robots):
            return None
        self.types["speed"] = ups.UserType(self.names.add("speed", "type", "kind:speed"))
        objs = {}
        for i, v in enumerate(distinct):  # a string label, never a number: no comparison fluents
            label = m.Const(f"{v} m/s", m.XSD + "string")
            objs[v] = self._add_object(f"speed:{v}", f"speed_{i}", "speed", label)
        return {r.uri: objs[r.speed] for r in robots}

    # ------------------------------------------------------------ kinds --
    def kind_of_individual(self, ind: m.Individual) -> str:
        """Robot, hardware, location, or the family of a thing, by the model class of `ind`."""
        kinds = {m.Robot: "robot", m.Hardware: "hardware", m.Location: "location"}
        return kinds.get(type(ind)) or self.family_kind[self.families.of_thing(ind.uri)]

    def kind_of_class(self, cls: str) -> str:
        """The kind whose objects a parameter typed by `cls` ranges over."""
        if cls not in self._kind_cache:
            self._kind_cache[cls] = self._infer_kind(cls)
        return self._kind_cache[cls]

    def _root_kind(self, cls: str) -> str | None:
        """value, robot, location or hardware when `cls` is one of those; None for thing classes."""
        if cls.startswith(m.XSD):
            return "value"
        for root, kind in ROOT_CLASSES.items():
            if self.world.is_subclass(cls, root):
                return kind
        members = [i for i in self.world.instances(cls) if not isinstance(i, m.Thing)]
        return self.kind_of_individual(members[0]) if members else None

    def _infer_kind(self, cls: str) -> str:
        return self._root_kind(cls) or self.family_kind[self.families.of_class(cls)]

    def kind_of_term(self, term: m.Term) -> str:
        if isinstance(term, m.Var):
            return self.kind_of_class(term.type)
        if not term.is_individual:
            return "value"
        try:
            return self.kind_of_individual(self.world.individual(str(term.value)))
        except KeyError:
            return self.family_kind[self.families.of_thing(str(term.value))]

    def utype(self, kind: str) -> Any:
        return self.types[kind]

    def is_narrow(self, cls: str) -> bool:
        """Whether a parameter of class `cls` needs a class precondition beyond its kind."""
        return not (cls.startswith(m.XSD) or cls in ROOT_CLASSES or cls == OWL_THING)

    # ---------------------------------------------------------- objects --
    def _add_object(self, key: str, base: str, kind: str, const: m.Const) -> Object:
        name = self.names.fresh(base, "object", key)
        obj = self.problem.add_object(name, self.types[kind])
        self.objects[key], self.consts[name] = obj, const
        return obj

    def obj(self, const: m.Const) -> Object:
        """The UP object of an individual or literal (literals become `value` objects)."""
        key = str(const.value) if const.is_individual else literal_key(const)
        if key in self.objects:
            return self.objects[key]
        if const.is_individual:
            log.warning("%s is no individual of the world: added as a thing", key)
            kind = self.family_kind[self.families.of_thing(key)]
            return self._add_object(key, key, kind, const)
        return self._add_object(key, "v_" + str(const.value), "value", const)

    # ---------------------------------------------------------- fluents --
    def fluent(self, key: tuple, base: str, uri: str, kinds: tuple[str, ...],
               numeric: bool = False) -> Fluent:
        """Get or create the fluent for `key` with arguments of `kinds`."""
        if key in self.fluents:
            return self.fluents[key]
        name = self.names.fresh(base, "fluent", uri)
        params = {f"a{i}": self.types[k] for i, k in enumerate(kinds)}
        ftype = ups.IntType(0, MAX_INT) if numeric else ups.BoolType()
        default = 0 if numeric else False
        fl = self.problem.add_fluent(name, ftype, default_initial_value=default, **params)
        self.fluents[key], self.fluent_kinds[name] = fl, kinds
        return fl

    def class_fluent(self, cls: str) -> Fluent:
        local = cls.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
        return self.fluent(("class", cls), "is_" + local, cls, (self.kind_of_class(cls),))

    def property_fluent(self, prop: str, kinds: tuple[str, ...]) -> Fluent:
        """The fluent of `prop` for argument `kinds`; overloads get a kind suffix."""
        local = prop.rsplit("#", 1)[-1].rsplit("/", 1)[-1]
        taken = any(k[0] == "prop" and k[1] == prop for k in self.fluents)
        base = local + "_" + "_".join(kinds) if taken and ("prop", prop, kinds) not in self.fluents \
            else local
        return self.fluent(("prop", prop, kinds), base, prop, kinds)

    def finished_fluent(self, proc: m.AtomicProcess) -> Fluent:
        kinds = tuple(self.kind_of_class(p.type) for p in proc.inputs)
        return self.fluent(("finished", proc.uri), "finished_" + proc.name, proc.uri, kinds)

    def finished_any_fluent(self, proc_uri: str) -> Fluent:
        name = self.model.process(proc_uri).name
        return self.fluent(("finished_any", proc_uri), "finished_any_" + name, proc_uri, ())

    def mounted(self) -> Fluent:
        return self.fluent(("mounted",), "mounted", OP + "hasHardware", ("robot", "hardware"))

    def free(self, kind: str) -> Fluent:
        """Resource fluent: true while no action uses the robot/hardware/location."""
        short = {"robot": "robot", "hardware": "hw", "location": "loc"}[kind]
        return self.fluent(("free", kind), "free_" + short, "resource:" + kind, (kind,))

    def travel_fluent(self, offset: int = 0) -> Fluent:
        """Static ticks to drive (robot or speed class, from, to), plus `offset` (FD wants one cost term)."""
        base = "travel" if offset == 0 else f"travel_plus_{offset}"
        who = "robot" if self.speeds is None else "speed"
        return self.fluent(("travel", offset), base, f"ticks:travel+{offset}",
                           (who, "location", "location"), numeric=True)

    def capable_fluent(self, proc: m.AtomicProcess) -> Fluent:
        """Static: the robot carries distinct items for all of `proc`'s requirements."""
        return self.fluent(("capable", proc.uri), "can_" + proc.name, proc.uri, ("robot",))

    def speed_fluent(self) -> Fluent:
        """Static: the speed class of a robot (only when travel is tabled per class)."""
        return self.fluent(("speed",), "has_speed", OP + "speed", ("robot", "speed"))

    def compare_fluent(self, op: str) -> Fluent:
        base, _ = COMPARE_FLUENTS[op]
        return self.fluent(("compare", op), base, "compare:" + op, ("value", "value"))

    # ------------------------------------------------------ initial state --
    def finalize(self) -> None:
        """Set every initial value now that all fluents and objects exist."""
        for fl, args in self._true_atoms():
            self.problem.set_initial_value(fl(*args), True)
        self._init_resources()
        self._init_capable()
        self._init_travel()
        self._init_compare()

    def _true_atoms(self) -> list[tuple[Fluent, tuple[Object, ...]]]:
        out = []
        for key, fl in self.fluents.items():
            if key[0] == "class":
                out += [(fl, (self.objects[i.uri],)) for i in self.world.instances(key[1])
                        if self.kind_of_individual(i) == self.fluent_kinds[fl.name][0]]
        for atom in self._world_atoms():
            hit = self._fact_fluent(atom)
            if hit is not None:
                out.append(hit)
        return out

    def _world_atoms(self) -> list[m.Atom]:
        atoms = sorted(self.world.facts, key=repr)  # stable files for stable inputs
        for r in self.world.robots.values():
            if r.location:
                atoms.append(m.Atom(AT, (m.Const(r.uri), m.Const(r.location))))
            atoms += [m.Atom("mounted", (m.Const(r.uri), m.Const(h.uri))) for h in r.hardware]
        for t in self.world.things.values():
            if t.location:
                atoms.append(m.Atom(AT, (m.Const(t.uri), m.Const(t.location))))
        return atoms

    def _fact_fluent(self, atom: m.Atom) -> tuple[Fluent, tuple[Object, ...]] | None:
        """The fluent and objects of a ground world atom, if that fluent is used."""
        kinds = tuple(self.kind_of_term(a) for a in atom.args)
        if atom.predicate == "mounted":
            key: tuple = ("mounted",)
        elif atom.predicate == m.FINISHED:
            return self._finished_fact(atom)
        elif len(atom.args) == 1:
            key = ("class", atom.predicate)
        else:
            key = ("prop", atom.predicate, kinds)
        fl = self.fluents.get(key)
        if fl is None or self.fluent_kinds[fl.name] != kinds:
            return None
        return fl, tuple(self.obj(a) for a in atom.args)  # type: ignore[arg-type]

    def _finished_fact(self, atom: m.Atom) -> tuple[Fluent, tuple[Object, ...]] | None:
        proc = str(atom.args[0].value)  # type: ignore[union-attr]
        rest = atom.args[1:]
        fl = self.fluents.get(("finished", proc) if rest else ("finished_any", proc))
        return None if fl is None else (fl, tuple(self.obj(a) for a in rest))  # type: ignore

    def _init_resources(self) -> None:
        pools = {"robot": self.world.robots.values(), "location": self.world.locations.values(),
                 "hardware": [h for r in self.world.robots.values() for h in r.hardware]}
        for kind, members in pools.items():
            fl = self.fluents.get(("free", kind))
            for ind in members if fl is not None else ():
                self.problem.set_initial_value(fl(self.objects[ind.uri]), True)

    def _init_capable(self) -> None:
        for key, fl in self.fluents.items():
            if key[0] != "capable":
                continue
            needs = self.model.process(key[1]).requires
            for r in self.world.robots.values():
                if _serves(r.hardware, needs):
                    self.problem.set_initial_value(fl(self.objects[r.uri]), True)

    def _init_travel(self) -> None:
        """Precompute travel ticks per (robot or speed class, from, to): ceil(distance / speed / tick)."""
        offsets = {k[1]: fl for k, fl in self.fluents.items() if k[0] == "travel"}
        locs = list(self.world.locations.values())
        tabled: set[tuple[Object, ...]] = set()
        for r, a, b in itertools.product(self.world.robots.values(), locs, locs) if offsets else ():
            ticks = travel_ticks(a, b, r.speed, self.world.tick)
            if ticks + max(offsets) > MAX_INT:
                raise ModelError(b.uri, f"travel from {a.uri} takes {ticks} ticks, over {MAX_INT}",
                                 "use a longer op:tickSeconds")
            who = self.objects[r.uri] if self.speeds is None else self.speeds[r.uri]
            key = (who, self.objects[a.uri], self.objects[b.uri])
            if key not in tabled:
                tabled.add(key)
                for offset, fl in offsets.items():
                    self.problem.set_initial_value(fl(*key), ticks + offset)
            self.travel[(self.objects[r.uri].name, key[1].name, key[2].name)] = ticks
        for robot, speed in (self.speeds or {}).items() if offsets else ():
            self.problem.set_initial_value(self.speed_fluent()(self.objects[robot], speed), True)

    def _init_compare(self) -> None:
        values = [(o, float(self.consts[o.name].value)) for k, o in self.objects.items()
                  if not self.consts[o.name].is_individual and _numeric(self.consts[o.name])]
        for op, (_, test) in COMPARE_FLUENTS.items():
            fl = self.fluents.get(("compare", op))
            for (oa, va), (ob, vb) in itertools.product(values, values) if fl else ():
                if test(va, vb):
                    self.problem.set_initial_value(fl(oa, ob), True)


def travel_ticks(a: m.Location, b: m.Location, speed: float, tick: float) -> int:
    """Ticks to drive from `a` to `b`; missing coordinates count as 0."""
    if len(a.coords) != len(b.coords):
        raise ModelError(b.uri, f"has {len(b.coords)} coordinates but {a.uri} has {len(a.coords)}",
                         "give every location the same number of coordinates")
    if speed <= 0:
        raise ModelError(a.uri, f"robot speed {speed} is not positive", "set op:speed > 0")
    dist = math.dist(a.coords, b.coords) if a.coords else 0.0
    # round away float noise first so 3 m at 1 m/s with 0.1 s ticks is 30, not 31
    return math.ceil(round(dist / speed / tick, 6))


def _serves(items: tuple[m.Hardware, ...], needs: tuple[str, ...]) -> bool:
    """Whether distinct items cover every needed class (one item per need)."""
    if not needs:
        return True
    return any(_serves(items[:i] + items[i + 1:], needs[1:])
               for i, h in enumerate(items) if needs[0] in h.types)


def _numeric(c: m.Const) -> bool:
    return isinstance(c.value, (int, float)) and not isinstance(c.value, bool)


def new_param(name: str, utype: Any) -> Parameter:
    return Parameter(name, utype)
