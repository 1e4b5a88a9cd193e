"""Hypothesis strategies: random valid construct trees over a small robot world, as intermediate models.

A drawn `Instance` holds a `ProcessModel` and its `Goal`. The world has 1-3
robots with mixed kits and 2-3 locations; the program is a tree of every
OWL-S construct (nested composites included) over a handful of atomic
processes with capabilities and durations. Loops always test `finished` of
a process their body performs, so every loop can end; instances stay small
so a planner answers in about a second.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import count

from builders import EX, HARDWARE_SUPERS, OP, action, composite, location, robot
from hypothesis import strategies as st

from compiler import model as m

KITS = {
    "arms": [("left_arm", "Arm"), ("right_arm", "Arm"), ("kinect", "Kinect"), ("base", "Base")],
    "tray": [("tray", "Tray"), ("kinect", "Kinect"), ("base", "Base")],
    "laser": [("laser", "Laser"), ("base", "Base")],
}
ROBOT_NAMES = ("R0", "R1", "R2")
CAPABILITIES = ("Arm", "Tray", "Camera", "Laser")
DOOR, OPEN = EX + "door", EX + "Open"
LIST_KINDS = (m.Sequence, m.Split, m.SplitJoin, m.Choice, m.AnyOrder)
MAX_PERFORMS = 5  # atomic steps per tree before loops unroll: planners answer in about a second


@dataclass
class Instance:
    """A drawn model and goal, plus a readable summary for shrunk counterexamples."""

    model: m.ProcessModel
    goal: m.Goal
    summary: str = ""

    def __repr__(self) -> str:
        return f"Instance({self.summary})"

    def _repr_pretty_(self, printer, cycle: bool) -> None:
        """Hypothesis prints a counterexample this way: the summary, not every field."""
        printer.text(repr(self))


@dataclass
class _Builder:
    """Mutable state while drawing one tree: fresh URIs, the action pool, composites made."""

    draw: st.DrawFn
    actions: list[m.AtomicProcess]
    ids: count = field(default_factory=count)
    performs: int = 0
    composites: list[m.CompositeProcess] = field(default_factory=list)
    shared: list[m.Var] = field(default_factory=list)

    def uri(self, kind: str) -> str:
        return f"{EX}{kind}{next(self.ids)}"


def hardware_superclasses() -> dict[str, frozenset[str]]:
    """Superclasses of every hardware class, inner ones too (Camera: Sensor, Hardware), as loaded."""
    table: dict[str, frozenset[str]] = {}
    for cls, supers in HARDWARE_SUPERS.items():
        for i, c in enumerate((cls,) + supers):
            table[c] = frozenset(supers[i:]) if i else frozenset(supers)
    return table


@st.composite
def worlds(draw: st.DrawFn) -> m.World:
    """1-3 robots with kits drawn from KITS, at a start location, and 1-2 more locations."""
    world = m.World(superclasses=hardware_superclasses())
    kits = draw(st.lists(st.sampled_from(sorted(KITS)), min_size=1, max_size=3))
    for name, kit in zip(ROBOT_NAMES, kits, strict=False):
        speed = draw(st.sampled_from((0.5, 1.0, 2.0)))
        r = robot(name, KITS[kit], speed=speed)
        world.robots[r.uri] = r
    places = [("start", 0, 0), ("near", 2, 0), ("far", 0, 3)][: draw(st.integers(2, 3))]
    for name, x, y in places:
        loc = location(name, x, y)
        world.locations[loc.uri] = loc
    return world


@st.composite
def actions(draw: st.DrawFn) -> list[m.AtomicProcess]:
    """1-4 atomic processes: 1-4 s, a capability or none, some travelling."""
    out = []
    for i in range(draw(st.integers(1, 4))):
        needs = draw(st.lists(st.sampled_from(CAPABILITIES), max_size=1))
        seconds = draw(st.integers(1, 4))
        out.append(action(f"Act{i}", seconds, requires=tuple(needs), travel=draw(st.booleans())))
    return out


def _perform(b: _Builder, proc: m.AtomicProcess) -> m.Perform:
    """Perform `proc`: robot fresh or a shared variable, target fresh or a fixed location."""
    b.performs += 1
    tag = b.uri("perform")
    args: list[tuple[str, m.Term]] = []
    for p in proc.parameters:
        term: m.Term = m.Var(f"{tag}/{p.name}", p.type)
        if p.name == "robot" and b.shared and b.draw(st.booleans()):
            term = b.draw(st.sampled_from(b.shared))
        elif p.name == "to" and b.draw(st.booleans()):
            term = m.Const(EX + b.draw(st.sampled_from(("start", "near"))))
        args.append((p.uri, term))
    return m.Perform(tag, process=proc.uri, args=tuple(args))


def _finished(proc: m.AtomicProcess) -> m.Atom:
    """finished(P): some execution of P finished."""
    return m.Atom(m.FINISHED, (m.Const(proc.uri),))


def _leaf(b: _Builder) -> m.Perform:
    return _perform(b, b.draw(st.sampled_from(b.actions)))


def _list(b: _Builder, depth: int) -> m.Construct:
    kind = b.draw(st.sampled_from(LIST_KINDS))
    n = b.draw(st.integers(1, 3))
    return kind(b.uri(kind.__name__), tuple(_tree(b, depth - 1) for _ in range(n)))


def _if(b: _Builder, depth: int) -> m.Construct:
    """If door is Open (drawn in the world) or some action finished, then / else."""
    cond: m.Condition = m.Atom(OPEN, (m.Const(DOOR),))
    if b.draw(st.booleans()):
        cond = _finished(b.draw(st.sampled_from(b.actions)))
    if b.draw(st.booleans()):
        cond = m.Not(cond)
    orelse = _tree(b, depth - 1) if b.draw(st.booleans()) else None
    return m.IfThenElse(b.uri("If"), cond, _tree(b, depth - 1), orelse)


def _loop(b: _Builder, depth: int) -> m.Construct:
    """Repeat-While(not finished(a), body with a) or Repeat-Until(finished(a), body with a)."""
    proc = b.draw(st.sampled_from(b.actions))
    first = _perform(b, proc)
    body: m.Construct = first
    if depth > 1 and b.draw(st.booleans()):
        body = m.Sequence(b.uri("Sequence"), (_tree(b, depth - 1), first))
    if b.draw(st.booleans()):
        return m.RepeatWhile(b.uri("While"), m.Not(_finished(proc)), body)
    return m.RepeatUntil(b.uri("Until"), _finished(proc), body)


def _nested(b: _Builder, depth: int) -> m.Construct:
    """Perform a new composite with its own body (no parameters: its steps choose their robots)."""
    outer, b.shared = b.shared, []  # the goal's shared variable is not in scope in another composite
    name = f"Sub{next(b.ids)}"  # before the body: a composite nested inside takes the next number
    sub = composite(name, _tree(b, depth - 1))
    b.shared = outer
    b.composites.append(sub)
    return m.Perform(b.uri("perform"), process=sub.uri)


SHAPES = {"list": _list, "if": _if, "loop": _loop, "nested": _nested}


def _tree(b: _Builder, depth: int) -> m.Construct:
    """A construct tree of at most `depth` levels, within the step budget."""
    if depth <= 0 or b.performs >= MAX_PERFORMS or b.draw(st.integers(0, 3)) == 0:
        return _leaf(b)
    return _shape(b, depth)


def _shape(b: _Builder, depth: int) -> m.Construct:
    """A construct other than a bare Perform, its kind drawn from SHAPES."""
    return SHAPES[b.draw(st.sampled_from(sorted(SHAPES)))](b, depth)


def _cond(c: m.Condition) -> str:
    """Short text of a drawn condition: `Open`, `not done(Act0)`."""
    if isinstance(c, m.Not):
        return "not " + _cond(c.arg)
    if isinstance(c, m.Atom) and c.predicate == m.FINISHED:
        return f"done({c.args[0]})"
    return "Open" if isinstance(c, m.Atom) else str(c)


def _show(model: m.ProcessModel, c: m.Construct) -> str:
    """Compact text of a tree, e.g. `Sequence(Act0, Choice(Act1, Sub0[Act0]))`."""
    if isinstance(c, m.Perform):
        proc = model.processes[c.process]
        body = proc.body if isinstance(proc, m.CompositeProcess) else None
        return f"{proc.name}[{_show(model, body)}]" if body is not None else proc.name
    kids = ", ".join(_show(model, k) for k in m.children(c))
    cond = getattr(c, "condition", None)
    return f"{type(c).__name__}({_cond(cond) + ': ' if cond is not None else ''}{kids})"


def _summary(model: m.ProcessModel, body: m.Construct) -> str:
    """The tree, the robots' kits and the door, for reading a shrunk counterexample."""
    robots = ", ".join(f"{r.name}({'+'.join(h.name.split('_', 1)[1] for h in r.hardware)})"
                       for r in model.world.robots.values())
    acts = ", ".join(f"{a.name}({'+'.join(r.rsplit('#', 1)[-1] for r in a.requires)}"
                     f"{' travel' if a.duration.travel_to else ''} {a.duration.ticks})" for a in model.atomic)
    door = "open" if OPEN in model.world.things[DOOR].types else "closed"
    return f"{_show(model, body)} | {acts} | robots {robots} | door {door}"


@st.composite
def instances(draw: st.DrawFn, max_depth: int = 3) -> Instance:
    """A model whose goal composite `test` has a random valid construct tree."""
    world = draw(worlds())
    acts = draw(actions())
    b = _Builder(draw, acts)
    if draw(st.booleans()):
        b.shared.append(m.Var(EX + "shared_robot", OP + "Robot"))
    body = _shape(b, draw(st.integers(1, max_depth)))
    model = m.ProcessModel(world=world)
    for a in acts:
        model.processes[a.uri] = a
    for sub in b.composites:
        model.processes[sub.uri] = sub
    top = composite("test", body)
    model.processes[top.uri] = top
    types = frozenset({OPEN}) if draw(st.booleans()) else frozenset()
    world.things[DOOR] = m.Thing(DOOR, "door", types | {OP + "Thing"})
    return Instance(model, m.Goal(top.uri), _summary(model, body))
