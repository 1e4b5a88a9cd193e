"""Build small intermediate models in Python, for tests that must not depend on the loader.

The default world mirrors the seed's: AMIGO (two arms, Kinect, laser, base) and
PICO (tray, Kinect, laser, base), both at a start location, with two more
locations 3 m and 4 m away.
"""

from __future__ import annotations

from compiler import model as m

OP = "http://owlsplan.org/vocab#"
EX = "http://example.org/test#"

HARDWARE_SUPERS = {
    OP + "Arm": (OP + "Actuator", OP + "Hardware"),
    OP + "Tray": (OP + "Actuator", OP + "Hardware"),
    OP + "Base": (OP + "Actuator", OP + "Hardware"),
    OP + "Kinect": (OP + "DepthCamera", OP + "Camera", OP + "Sensor", OP + "Hardware"),
    OP + "Laser": (OP + "Sensor", OP + "Hardware"),
}


def hardware(robot: str, label: str, cls: str) -> m.Hardware:
    """A hardware individual of class `cls` mounted on `robot`."""
    types = frozenset((OP + cls,) + HARDWARE_SUPERS[OP + cls])
    return m.Hardware(EX + f"{robot}_{label}", f"{robot}_{label}", types)


def robot(name: str, kit: list[tuple[str, str]], at: str = "start", speed: float = 1.0) -> m.Robot:
    """A robot with hardware `kit` = [(label, class local name)], standing at location `at`."""
    hw = tuple(hardware(name, label, cls) for label, cls in kit)
    return m.Robot(EX + name, name, frozenset({OP + "Robot"}), EX + at, speed, hw)


AMIGO_KIT = [("left_arm", "Arm"), ("right_arm", "Arm"), ("kinect", "Kinect"),
             ("laser", "Laser"), ("base", "Base")]
PICO_KIT = [("tray", "Tray"), ("kinect", "Kinect"), ("laser", "Laser"), ("base", "Base")]


def location(name: str, x: float, y: float, cls: str = OP + "Location") -> m.Location:
    return m.Location(EX + name, name, frozenset({cls, OP + "Location"}), (x, y))


def default_world(robots: int = 2) -> m.World:
    """AMIGO and PICO (or fewer) at `start`; locations `near` (3 m) and `far` (4 m)."""
    world = m.World()
    for r in [robot("AMIGO", AMIGO_KIT), robot("PICO", PICO_KIT)][:robots]:
        world.robots[r.uri] = r
    for loc in (location("start", 0, 0), location("near", 3, 0), location("far", 0, 4)):
        world.locations[loc.uri] = loc
    world.superclasses = {c: frozenset(s) for c, s in HARDWARE_SUPERS.items()}
    return world


def action(name: str, seconds: float = 10.0, requires: tuple[str, ...] = (),
           travel: bool = False, tick: float = 0.1) -> m.AtomicProcess:
    """An 'arbitrary action': one robot input (and a target location when `travel`)."""
    params = [m.Parameter(EX + f"{name}_robot", "robot", OP + "Robot", m.Role.INPUT)]
    if travel:
        params.append(m.Parameter(EX + f"{name}_to", "to", OP + "Location", m.Role.INPUT))
    return m.AtomicProcess(
        uri=EX + name, name=name, parameters=tuple(params), agent=params[0].uri,
        requires=tuple(OP + r for r in requires),
        duration=m.Duration(round(seconds / tick), params[1].uri if travel else None),
    )


def perform(proc: m.AtomicProcess, tag: str, **bound: m.Term) -> m.Perform:
    """Perform `proc`; parameters named in `bound` (by local name) are bound, others fresh."""
    args = []
    for p in proc.parameters:
        term = bound.get(p.name, m.Var(f"{EX}{tag}/{p.name}", p.type))
        args.append((p.uri, term))
    return m.Perform(EX + tag, process=proc.uri, args=tuple(args))


def composite(name: str, body: m.Construct, params: tuple[m.Parameter, ...] = ()) -> m.CompositeProcess:
    return m.CompositeProcess(uri=EX + name, name=name, parameters=params, body=body)


def single_model(body_of, actions: list[m.AtomicProcess], robots: int = 2) -> tuple[m.ProcessModel, m.Goal]:
    """A model with `actions` and one composite `test` whose body is `body_of(actions)`."""
    model = m.ProcessModel(world=default_world(robots))
    for a in actions:
        model.processes[a.uri] = a
    top = composite("test", body_of(actions))
    model.processes[top.uri] = top
    return model, m.Goal(top.uri)


def sequence_of_two() -> tuple[m.ProcessModel, m.Goal]:
    """Seed A1.1: Sequence(Arbitrary_Action_1, Arbitrary_Action_2)."""
    a1, a2 = action("Arbitrary_Action_1"), action("Arbitrary_Action_2")
    return single_model(
        lambda acts: m.Sequence(EX + "seq", (perform(acts[0], "p1"), perform(acts[1], "p2"))),
        [a1, a2],
    )
