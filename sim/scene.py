"""A PyBullet scene built from the world model: floor, a table per location, cans, robots.

Geometry conventions: a robot stops *at* a location's coordinates; the
location's table stands TABLE_OFFSET metres north (+y) of that spot, and the
objects at the location stand on the table. Robots do not collide with each
other (the planner's location locks keep them apart; there is no multi-robot
avoidance), but they do collide with tables and cans.
"""

from __future__ import annotations

import logging
import math
import random
from dataclasses import dataclass, field

from compiler import model as m
from sim.quiet import pybullet, quiet_stdout

log = logging.getLogger(__name__)
p = pybullet()

TABLE_HALF = (0.15, 0.15, 0.2)  # a 0.3 x 0.3 x 0.4 m table
TABLE_OFFSET = 0.6
ROBOT_RADIUS, ROBOT_HEIGHT, ROBOT_MASS = 0.25, 0.4, 20.0
CAN_RADIUS, CAN_HEIGHT, CAN_MASS = 0.033, 0.12, 0.3
CAN_SPACING = 0.08
ROBOT_COLOURS = [(0.2, 0.4, 0.9, 1), (0.9, 0.5, 0.1, 1), (0.3, 0.7, 0.3, 1), (0.6, 0.3, 0.7, 1)]
CAN_COLOURS = {"cola": (0.6, 0.1, 0.1, 1), "water": (0.5, 0.8, 1.0, 1), "juice": (1.0, 0.7, 0.1, 1),
               "empty": (0.7, 0.7, 0.7, 1)}


@dataclass
class Scene:
    """Body ids of everything in one PyBullet client, by URI."""

    client: object  # pybullet_utils.bullet_client.BulletClient
    robots: dict[str, int] = field(default_factory=dict)
    tables: dict[str, int] = field(default_factory=dict)
    objects: dict[str, int] = field(default_factory=dict)
    spots: dict[str, tuple[float, float]] = field(default_factory=dict)  # where robots stop
    held: dict[str, tuple[str, int]] = field(default_factory=dict)  # object -> (robot, constraint id)

    def table_top(self, location: str) -> tuple[float, float, float]:
        x, y = self.spots[location]
        return x, y + TABLE_OFFSET, 2 * TABLE_HALF[2]

    def xy(self, body: int) -> tuple[float, float]:
        pos, _ = self.client.getBasePositionAndOrientation(body)
        return pos[0], pos[1]

    def close(self) -> None:
        self.client.disconnect()


def connect(gui: bool, dt: float) -> object:
    """A fresh deterministic physics client (fixed step, no real-time clock)."""
    from pybullet_utils.bullet_client import BulletClient

    with quiet_stdout():
        client = BulletClient(connection_mode=p.GUI if gui else p.DIRECT)
    client.setGravity(0, 0, -9.81)
    client.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=1, deterministicOverlappingPairs=1)
    client.setRealTimeSimulation(0)
    return client


def _box(c: object, half: tuple[float, float, float], pos: tuple[float, ...], rgba, mass: float = 0.0) -> int:
    col = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
    vis = c.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
    return c.createMultiBody(mass, col, vis, basePosition=pos)


def _cylinder(c: object, radius: float, height: float, pos, rgba, mass: float) -> int:
    col = c.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height)
    vis = c.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=height, rgbaColor=rgba)
    return c.createMultiBody(mass, col, vis, basePosition=pos)


def _add_tables(scene: Scene, world: m.World) -> None:
    for uri, loc in sorted(world.locations.items()):
        x, y = (tuple(loc.coords) + (0.0, 0.0))[:2]
        scene.spots[uri] = (float(x), float(y))
        pos = (x, y + TABLE_OFFSET, TABLE_HALF[2])
        scene.tables[uri] = _box(scene.client, TABLE_HALF, pos, (0.55, 0.4, 0.25, 1))


def _can_colour(world: m.World, thing: m.Thing) -> tuple[float, ...]:
    names = [world.individual(str(a.args[1].value)).name for a in world.facts
             if len(a.args) == 2 and a.args[0] == m.Const(thing.uri) and str(a.args[1].value) in world.things]
    names += [t.rsplit("#", 1)[-1].lower() for t in thing.types]
    for key, rgba in CAN_COLOURS.items():
        if any(key in n.lower() for n in names):
            return rgba
    return (0.8, 0.8, 0.2, 1)


def place_on_table(scene: Scene, body: int, location: str, slot: int, jitter: float = 0.0) -> None:
    """Stand a can in slot `slot` of the location's table (rows of three)."""
    x, y, z = scene.table_top(location)
    dx = ((slot % 3) - 1) * CAN_SPACING + jitter
    dy = ((slot // 3) % 3 - 1) * CAN_SPACING
    pos = (x + dx, y + dy, z + CAN_HEIGHT / 2 + 0.002)
    scene.client.resetBasePositionAndOrientation(body, pos, (0, 0, 0, 1))
    scene.client.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0))


def _add_objects(scene: Scene, world: m.World, where: dict[str, str], rng: random.Random) -> None:
    slots: dict[str, int] = {}
    for uri in sorted(where):
        loc = where[uri]
        if loc not in scene.spots:
            log.warning("%s is at %s, which has no coordinates: not in the simulation", uri, loc)
            continue
        rgba = _can_colour(world, world.things[uri])
        body = _cylinder(scene.client, CAN_RADIUS, CAN_HEIGHT, (0, 0, 0), rgba, CAN_MASS)
        place_on_table(scene, body, loc, slots.get(loc, 0), rng.uniform(-0.005, 0.005))
        # cans standing on a table sleep: most of the physics cost otherwise
        scene.client.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING)
        slots[loc] = slots.get(loc, 0) + 1
        scene.objects[uri] = body


def _add_robots(scene: Scene, world: m.World, rng: random.Random) -> None:
    for i, (uri, robot) in enumerate(sorted(world.robots.items())):
        x, y = scene.spots.get(robot.location or "", (0.0, 0.0))
        body = _cylinder(scene.client, ROBOT_RADIUS, ROBOT_HEIGHT, (x, y, ROBOT_HEIGHT / 2 + 0.001),
                         ROBOT_COLOURS[i % len(ROBOT_COLOURS)], ROBOT_MASS)
        yaw = rng.uniform(-0.05, 0.05)
        scene.client.resetBasePositionAndOrientation(body, (x, y, ROBOT_HEIGHT / 2 + 0.001),
                                                     p.getQuaternionFromEuler((0, 0, yaw)))
        scene.client.changeDynamics(body, -1, lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0)
        for other in scene.robots.values():
            scene.client.setCollisionFilterPair(body, other, -1, -1, 0)
        scene.robots[uri] = body


def build_scene(world: m.World, where: dict[str, str], seed: int = 0, gui: bool = False,
                dt: float = 1 / 60) -> Scene:
    """Floor, tables at the locations, objects at `where` (object -> location), robots at their start."""
    import pybullet_data

    rng = random.Random(seed)
    scene = Scene(connect(gui, dt))
    with quiet_stdout():
        scene.client.setAdditionalSearchPath(pybullet_data.getDataPath())
        scene.client.loadURDF("plane.urdf")
    _add_tables(scene, world)
    _add_objects(scene, world, where, rng)
    _add_robots(scene, world, rng)
    log.info("scene: %d robots, %d tables, %d objects",
             len(scene.robots), len(scene.tables), len(scene.objects))
    return scene


def yaw_of(scene: Scene, body: int) -> float:
    _, orn = scene.client.getBasePositionAndOrientation(body)
    return p.getEulerFromQuaternion(orn)[2]


def heading_error(want: float, have: float) -> float:
    """Signed smallest angle from `have` to `want`."""
    return (want - have + math.pi) % (2 * math.pi) - math.pi
