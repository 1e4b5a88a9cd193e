"""Robot skills as generators: each `yield` is one control step; the return value is
"" on success or why the skill failed.

Every skill first drives to the step's travel target (if the process has
op:travelTo), then does its own part; the fixed part of the modelled duration
is spent dwelling there (scaled by the robot's speed fault factor).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Generator
from dataclasses import dataclass

import numpy as np

from compiler import model as m
from runtime.plan import PlanStep
from sim.path import plan_path
from sim.scene import (
    CAN_HEIGHT,
    ROBOT_HEIGHT,
    ROBOT_RADIUS,
    TABLE_HALF,
    Scene,
    heading_error,
    p,
    place_on_table,
    yaw_of,
)

log = logging.getLogger(__name__)

OP = "http://owlsplan.org/vocab#"
ARRIVE_TOLERANCE = 0.05  # metres
BLOCKED_RADIUS = 1.0  # a blocked location cannot be approached closer than this
TURN_RATE = 2.0  # rad/s
CLEARANCE = math.hypot(TABLE_HALF[0], TABLE_HALF[1]) + ROBOT_RADIUS + 0.1
REACH = 0.9  # an object this close to the robot's spot can be picked
CAMERA = dict(width=64, height=48, fov=60.0, height_m=0.8)

Run = Generator[None, None, str]


@dataclass
class SkillContext:
    """What a skill may use: the scene, the step, the robot and its (fault-scaled) pace."""

    scene: Scene
    world: m.World
    step: PlanStep
    process: m.AtomicProcess
    robot: str
    speed: float  # m/s after the speed fault
    factor: float  # dwell multiplier (speed fault)
    dt: float  # seconds per control step
    per_tick: int  # control steps per tick
    target: str | None  # travel target location
    blocked: bool  # the target is blocked

    @property
    def body(self) -> int:
        return self.scene.robots[self.robot]

    def objects(self) -> list[str]:
        """Step arguments that are placed objects of the world (cans), not guests or kinds."""
        values = [str(v.value) for _, v in self.step.args]
        return [v for v in values if v in self.world.things and self.world.things[v].location is not None]

    def here(self) -> str | None:
        """The location the robot stands at (its travel target, else the nearest spot)."""
        return self.target or nearest_spot(self.scene, self.scene.xy(self.body))


def nearest_spot(scene: Scene, xy: tuple[float, float], within: float = 0.4) -> str | None:
    best = min(scene.spots, key=lambda u: math.dist(scene.spots[u], xy), default=None)
    return best if best is not None and math.dist(scene.spots[best], xy) <= within else None


def drive(scene: Scene, body: int, vx: float, vy: float, wz: float) -> None:
    """Velocity command to a base: planar velocity and yaw rate; gravity keeps its own z."""
    v, _ = scene.client.getBaseVelocity(body)
    scene.client.resetBaseVelocity(body, (vx, vy, min(v[2], 0.0)), (0.0, 0.0, wz))


# ---------------------------------------------------------------- motion --
def _drive_to(ctx: SkillContext, goal: tuple[float, float], stop_short: float) -> Run:
    """Drive straight to `goal` until within tolerance (or `stop_short` of the final target)."""
    final = ctx.scene.spots[ctx.target] if ctx.target else goal
    while True:
        x, y = ctx.scene.xy(ctx.body)
        d = math.dist((x, y), goal)
        if math.dist((x, y), final) <= stop_short:
            return "blocked"
        if d <= ARRIVE_TOLERANCE:
            return ""
        v = min(ctx.speed, d / ctx.dt)
        heading = math.atan2(goal[1] - y, goal[0] - x)
        turn = heading_error(heading, yaw_of(ctx.scene, ctx.body)) / ctx.dt
        drive(ctx.scene, ctx.body, v * (goal[0] - x) / d, v * (goal[1] - y) / d,
              max(-TURN_RATE, min(TURN_RATE, turn)))
        yield


def navigate(ctx: SkillContext) -> Run:
    """Follow a detour path to the travel target; FAIL if it is blocked or the robot gets stuck."""
    if ctx.target is None:
        return ""
    goal = ctx.scene.spots[ctx.target]
    start = ctx.scene.xy(ctx.body)
    others = [ctx.scene.table_top(u)[:2] for u in ctx.scene.spots]
    budget = int(3 * (math.dist(start, goal) / ctx.speed / ctx.dt + 2 / ctx.dt)) + 60
    for waypoint in plan_path(start, goal, others, CLEARANCE):
        leg = _drive_to(ctx, waypoint, BLOCKED_RADIUS if ctx.blocked else -1.0)
        why = yield from _within(leg, budget)
        budget -= 1
        if why:
            drive(ctx.scene, ctx.body, 0, 0, 0)
            name = ctx.target.rsplit("#", 1)[-1]
            return f"location {name} is blocked" if why == "blocked" else f"stuck on the way to {name}"
    drive(ctx.scene, ctx.body, 0, 0, 0)
    return ""


def _within(run: Run, budget: int) -> Run:
    """Run a sub-skill, giving up ("stuck") after `budget` control steps."""
    for _ in range(budget):
        try:
            next(run)
        except StopIteration as stop:
            return stop.value
        yield
    return "stuck"


def dwell(ctx: SkillContext) -> Run:
    """Stand still for the fixed part of the modelled duration."""
    for _ in range(round(ctx.process.duration.ticks * ctx.factor) * ctx.per_tick):
        drive(ctx.scene, ctx.body, 0, 0, 0)
        yield
    return ""


# ------------------------------------------------------------ perception --
def visible(scene: Scene, robot: int, obj: str, location: str) -> bool:
    """Render a tiny camera image from the robot toward the location; is the object in the mask?"""
    if obj not in scene.objects:
        return False
    x, y = scene.xy(robot)
    eye, at = (x, y, CAMERA["height_m"]), scene.table_top(location)
    view = scene.client.computeViewMatrix(eye, at, (0, 0, 1))
    w, h = CAMERA["width"], CAMERA["height"]
    proj = scene.client.computeProjectionMatrixFOV(CAMERA["fov"], w / h, 0.05, 6.0)
    *_, seg = scene.client.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER)
    return bool(np.any(np.asarray(seg) == scene.objects[obj]))


def perceive(ctx: SkillContext) -> Run:
    """Look at the location; FAIL when an object the step names is not in the picture."""
    why = (yield from navigate(ctx)) or (yield from dwell(ctx))
    here = ctx.here()
    unseen = [o for o in ctx.objects() if here is None or not visible(ctx.scene, ctx.body, o, here)]
    return why or (f"{_name(unseen[0])} not seen at {_name(here)}" if unseen else "")


def _name(uri: str | None) -> str:
    return str(uri).rsplit("#", 1)[-1]


# ---------------------------------------------------------- manipulation --
def _holder(scene: Scene, obj: str) -> str | None:
    return scene.held[obj][0] if obj in scene.held else None


def attach(scene: Scene, obj: str, robot: str) -> None:
    """Fix the object on top of the robot (gripper or tray) with a constraint."""
    c, body, base = scene.client, scene.objects[obj], scene.robots[robot]
    release(scene, obj)
    (x, y, z), orn = c.getBasePositionAndOrientation(base)
    lift = ROBOT_HEIGHT / 2 + CAN_HEIGHT / 2 + 0.01
    c.resetBasePositionAndOrientation(body, (x, y, z + lift), orn)
    c.setCollisionFilterPair(body, base, -1, -1, 0)
    cid = c.createConstraint(base, -1, body, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, lift), (0, 0, 0))
    scene.held[obj] = (robot, cid)


def release(scene: Scene, obj: str) -> None:
    if obj in scene.held:
        robot, cid = scene.held.pop(obj)
        scene.client.removeConstraint(cid)
        scene.client.setCollisionFilterPair(scene.objects[obj], scene.robots[robot], -1, -1, 1)


def put_down(scene: Scene, obj: str, location: str) -> None:
    """Release the object onto the location's table, in the next free slot."""
    release(scene, obj)
    top = scene.table_top(location)[:2]
    slot = sum(1 for o, b in scene.objects.items()
               if o != obj and o not in scene.held and math.dist(scene.xy(b), top) < 0.25)
    place_on_table(scene, scene.objects[obj], location, slot)


def pick(ctx: SkillContext) -> Run:
    """Take each object the step names from the table here; FAIL if one is not within reach."""
    why = (yield from navigate(ctx)) or (yield from dwell(ctx))
    here = ctx.here()
    for o in ctx.objects():
        near = here is not None and o in ctx.scene.objects and o not in ctx.scene.held and \
            math.dist(ctx.scene.xy(ctx.scene.objects[o]), ctx.scene.spots[here]) < REACH
        if why or not near:
            return why or f"{_name(o)} not found at {_name(here)}"
        attach(ctx.scene, o, ctx.robot)
    return ""


def _held(ctx: SkillContext) -> list[str]:
    return [o for o in ctx.objects() if _holder(ctx.scene, o) == ctx.robot]


def place(ctx: SkillContext) -> Run:
    """Put what the robot holds on another robot's tray (a robot argument), else on the table here."""
    why = (yield from navigate(ctx)) or (yield from dwell(ctx))
    held, here = _held(ctx), ctx.here()
    if why or not held or here is None:
        return why or (f"{_name(ctx.robot)} holds none of {', '.join(map(_name, ctx.objects()))}"
                       if not held else f"{_name(ctx.robot)} is at no location")
    carriers = [str(v.value) for _, v in ctx.step.args if str(v.value) in ctx.scene.robots]
    carriers = [r for r in carriers if r != ctx.robot]
    for o in held:
        if carriers:
            attach(ctx.scene, o, carriers[0])
        else:
            put_down(ctx.scene, o, here)
    return ""


def deliver(ctx: SkillContext) -> Run:
    """Drive there with the objects (in hand or on the tray), wait, leave them on the table."""
    why = (yield from navigate(ctx)) or (yield from dwell(ctx))
    here = ctx.here()
    if why or here is None:
        return why or f"{_name(ctx.robot)} is at no location"
    for o in _held(ctx):
        put_down(ctx.scene, o, here)
    return ""


def wait_there(ctx: SkillContext) -> Run:
    """Drive there (if the process travels), then wait for the modelled time."""
    return (yield from navigate(ctx)) or (yield from dwell(ctx))


Skill = Callable[[SkillContext], Run]
SKILLS: dict[str, Skill] = {
    "navigate": wait_there, "perceive": perceive, "pick": pick, "place": place, "carry": deliver,
    "serve": deliver, "take_order": wait_there, "dwell": wait_there,
}
"""Skill by AtomicProcess.skill name; the world records take_order's answer as the step's output."""

SKILL_NEEDS: dict[str, str] = {"pick": OP + "Arm", "place": OP + "Arm", "carry": OP + "Tray"}
"""Hardware class a skill cannot work without (besides what the process requires)."""


def create_skill(name: str | None) -> Skill:
    """The skill called `name`; unknown or missing names dwell."""
    if name not in SKILLS:
        if name is not None:
            log.warning("unknown skill %r: the step dwells for its modelled time", name)
        return SKILLS["dwell"]
    return SKILLS[name]
