"""BulletWorld: the execution interface on a PyBullet scene, stepped at a fixed control rate."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from compiler import model as m
from runtime.execution import Active, ExecutionWorld, Fault, Outcomes, StepResult, StepStatus, local
from sim.scene import build_scene, yaw_of
from sim.skills import SKILL_NEEDS, Run, SkillContext, create_skill, drive, nearest_spot

CONTROL_RATE = 60  # Hz: enough for these bodies (DESIGN pitfalls: 240 Hz is slow)


@dataclass(eq=False)
class _Job:
    active: Active
    run: Run


class BulletWorld(ExecutionWorld):
    """Robots in PyBullet: skills act in the physics; the clock counts ticks of sim time."""

    def __init__(self, model: m.ProcessModel, seed: int = 0, faults: Sequence[Fault] = (),
                 outcomes: Outcomes | None = None, gui: bool = False, rate: int = CONTROL_RATE):
        super().__init__(model, seed, faults)
        self.outcomes: Outcomes = outcomes or {}
        self.per_tick = max(1, math.ceil(model.world.tick * rate - 1e-9))
        self.dt = model.world.tick / self.per_tick
        self.scene = build_scene(model.world, self.faults.object_locations(model.world), seed, gui, self.dt)
        self._jobs: list[_Job] = []
        for robot in model.world.robots:
            self._record(robot)

    def close(self) -> None:
        self.scene.close()

    def robot_location(self, robot: str) -> str | None:
        return nearest_spot(self.scene, self.scene.xy(self.scene.robots[robot]))

    def robot_pose(self, robot: str) -> tuple[float, float, float]:
        body = self.scene.robots[robot]
        x, y = self.scene.xy(body)
        return x, y, yaw_of(self.scene, body)

    # ------------------------------------------------------------- hooks --
    def _start(self, active: Active) -> str | None:
        step, proc = active.step, self._process(active.step)
        if step.robot is None:
            return "the simulation runs robot steps only; this step has no robot"
        need = SKILL_NEEDS.get(proc.skill or "")
        robot = self.model.world.robots[step.robot]
        if need is not None and not robot.has_capability(need):
            return f"{robot.name} has no {local(need)} for skill {proc.skill}"
        factor = self.faults.factor(step.robot)
        target = self._target(step)
        ctx = SkillContext(self.scene, self.model.world, step, proc, step.robot, robot.speed / factor, factor,
                           self.dt, self.per_tick, target, target in self.faults.blocked())
        self._jobs.append(_Job(active, create_skill(proc.skill)(ctx)))
        return None

    def _abort(self, active: Active) -> None:
        self._jobs = [j for j in self._jobs if j.active is not active]

    def _advance(self, until: int) -> list[StepResult]:
        while self._now < until:
            done = self._tick()
            if done:
                return done
        return []

    # ----------------------------------------------------------- stepping --
    def _tick(self) -> list[StepResult]:
        """One tick of sim time: control steps of every started skill, then the poses."""
        ended: dict[int, tuple[_Job, str]] = {}
        for _ in range(self.per_tick):
            moving = set()
            for job in self._jobs:
                if id(job) in ended or job.active.begin > self._now:
                    continue
                moving.add(job.active.step.robot)
                try:
                    next(job.run)
                except StopIteration as stop:
                    ended[id(job)] = (job, stop.value or "")
            for robot, body in self.scene.robots.items():
                if robot not in moving:  # no friction on the bases: idle robots are held still
                    drive(self.scene, body, 0.0, 0.0, 0.0)
            self.scene.client.stepSimulation()
        self._now += 1
        for robot in self.model.world.robots:
            self._record(robot)
        return [self._result(job, why) for job, why in ended.values()]

    def _result(self, job: _Job, why: str) -> StepResult:
        self._jobs.remove(job)
        step, begin = job.active.step, job.active.begin
        if why:
            return StepResult(step, StepStatus.FAILED, begin, self._now, message=why)
        return StepResult(step, StepStatus.SUCCEEDED, begin, self._now, self._observed(step, self.outcomes))
