"""The `nested` family: a composite tree whose levels cycle over the OWL-S constructs.

Level k of the tree is built with construct KINDS[(seed + k) % 6], so seeds
differ in structure as well as in durations and leaves. List constructs get
`branching` children, If-Then-Else a then- and an else-branch, Repeat-While one
body. Every instance is solvable by construction:
- a branch condition tests `finished(Never)`, a process nobody performs, so it
  is known at the start (`(not ...)` takes the then-branch, the plain atom the else);
- a loop runs `Sequence(body, Mark_k)` while `(not (finished Mark_k))`: the
  body's last step makes the condition false, so every loop runs exactly once;
- every robot has a camera, an arm and a base; the first robot also a tray,
  so one robot can do everything.
Leaves perform Look (camera), Grip (arm), Carry (tray) or GoTo(place) (drives).
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path

from rdflib import Graph, Namespace, URIRef

from compiler.gen_party import place_points
from compiler.gen_turtle import (
    OP,
    add_atomic,
    add_class,
    add_composite,
    add_construct,
    add_if,
    add_location,
    add_pddl_condition,
    add_perform,
    add_robot,
    add_while,
    new_graph,
    write_turtle,
)

NS = Namespace("http://owlsplan.org/worlds/nested#")
KINDS = ("Sequence", "Split-Join", "Choice", "Any-Order", "Repeat-While", "If-Then-Else")
LEAVES = ("Look", "Grip", "Carry", "GoTo")
PLACES = 4
BASE_KIT = (("kinect", "Kinect"), ("arm", "Arm"), ("base", "Base"))


@dataclass
class TreeBuilder:
    """Builds the construct tree into `g`, drawing leaves from `rng`; counts the loops."""

    g: Graph
    rng: random.Random
    depth: int
    branching: int
    offset: int
    loops: int = 0
    builders: dict[str, Callable[[int, str], URIRef]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.builders = {"Repeat-While": self.loop, "If-Then-Else": self.branch}

    def node(self, level: int, path: str) -> URIRef:
        """The subtree at `level` (a leaf Perform below the last level)."""
        if level == self.depth:
            return self.leaf(path)
        kind = KINDS[(self.offset + level) % len(KINDS)]
        build = self.builders.get(kind)
        if build is not None:
            return build(level, path)
        members = [self.node(level + 1, f"{path}_{i}") for i in range(1, self.branching + 1)]
        return add_construct(self.g, NS, f"n{path}", kind, members)

    def leaf(self, path: str) -> URIRef:
        """A Perform of a random atomic process (GoTo to a random place)."""
        process = self.rng.choice(LEAVES)
        data = [("place", f"place_{self.rng.randint(1, PLACES)}")] if process == "GoTo" else []
        return add_perform(self.g, NS, f"p{path}", process, data)

    def branch(self, level: int, path: str) -> URIRef:
        """If-Then-Else on finished(Never): which branch is taken depends on the seed."""
        negate = self.rng.random() < 0.5
        body = "(not (finished Never))" if negate else "(finished Never)"
        condition = add_pddl_condition(self.g, NS, f"n{path}_cond", body)
        then, orelse = self.node(level + 1, f"{path}_t"), self.node(level + 1, f"{path}_e")
        return add_if(self.g, NS, f"n{path}", condition, then, orelse)

    def loop(self, level: int, path: str) -> URIRef:
        """Repeat-While(not finished(Mark_k), Sequence(subtree, Mark_k)): runs once."""
        self.loops += 1
        mark = f"Mark_{self.loops}"
        add_atomic(self.g, NS, mark, [("robot", OP.Robot)], Decimal("1"), [OP.Camera])
        body = add_construct(self.g, NS, f"n{path}_body", "Sequence", [
            self.node(level + 1, f"{path}_b"), add_perform(self.g, NS, f"n{path}_mark", mark)])
        condition = add_pddl_condition(self.g, NS, f"n{path}_cond", f"(not (finished {mark}))")
        return add_while(self.g, NS, f"n{path}", condition, body)


def add_leaf_processes(g: Graph, rng: random.Random) -> None:
    """The atomic processes the leaves perform, each with a random duration of 2..6 s."""
    robot = [("robot", OP.Robot)]
    for name, cls in (("Look", OP.Camera), ("Grip", OP.Arm), ("Carry", OP.Tray)):
        add_atomic(g, NS, name, robot, Decimal(rng.randint(2, 6)), [cls])
    add_atomic(g, NS, "GoTo", robot + [("place", NS.Place)], Decimal(rng.randint(1, 3)),
               travel_to="place")
    add_atomic(g, NS, "Never", robot, Decimal("1"))


def nested_process(depth: int, branching: int, seed: int) -> Graph:
    """process.ttl: classes, atomic processes and the goal composite `Nested`."""
    rng = random.Random(seed)
    g = new_graph(NS, f"http://owlsplan.org/worlds/nested-{depth}-{branching}-{seed}/process",
                  f"Generated nested constructs: depth {depth}, branching {branching}, seed {seed}.")
    add_class(g, NS, "Place", OP.Location, "Where GoTo drives to.")
    add_class(g, NS, "Dock", OP.Location, "Where robots start.")
    add_leaf_processes(g, rng)
    tree = TreeBuilder(g, rng, depth, branching, offset=seed % len(KINDS))
    add_composite(g, NS, "Nested", "The generated construct tree.", tree.node(0, "0"))
    return g


def nested_world(robots: int, seed: int) -> Graph:
    """world.ttl: `robots` robots at the dock (the first with a tray) and PLACES places."""
    rng = random.Random(seed)
    g = new_graph(NS, f"http://owlsplan.org/worlds/nested-r{robots}-{seed}/world",
                  f"Generated world for nested constructs: {robots} robots, seed {seed}.")
    points = place_points(rng, PLACES + 1, (8.0, 6.0))
    add_location(g, NS, "dock", NS.Dock, *points[0])
    for i, (x, y) in enumerate(points[1:], 1):
        add_location(g, NS, f"place_{i}", NS.Place, x, y)
    for i in range(robots):
        kit = BASE_KIT + ((("tray", "Tray"),) if i % 2 == 0 else ())
        add_robot(g, NS, f"robot_{i + 1}", "dock", Decimal("1.0"), kit)
    return g


def write_nested(out_dir: Path, seed: int, depth: int, branching: int, robots: int) -> list[Path]:
    """Write process.ttl and world.ttl of one nested instance; return both paths."""
    return [write_turtle(nested_process(depth, branching, seed), out_dir / "process.ttl"),
            write_turtle(nested_world(robots, seed), out_dir / "world.ttl")]
