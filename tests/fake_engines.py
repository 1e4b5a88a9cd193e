"""Misbehaving unified-planning engines, for testing that planner failures are contained.

Loaded by name through UP's factory (`add_engine(name, "fake_engines", cls)`),
so they also work inside the forked planner child.
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

from unified_planning.engines import Engine, PlanGenerationResult, PlanGenerationResultStatus
from unified_planning.engines.mixins import OneshotPlannerMixin
from unified_planning.model import ProblemKind
from unified_planning.plans import SequentialPlan

PID_FILE_ENV = "OWLSPLAN_TEST_PID_FILE"  # where Hang writes its helper's pid and the folder it ran in
LITTER = "output.sas"


class _Fake(Engine, OneshotPlannerMixin):
    """Accepts every problem; subclasses decide how to misbehave."""

    def __init__(self, **_options) -> None:
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)

    @property
    def name(self) -> str:
        return type(self).__name__

    @staticmethod
    def supported_kind() -> ProblemKind:
        return ProblemKind()

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return True


class Hang(_Fake):
    """Starts a helper process (which must not outlive us), leaves a work file where it runs (as
    fast-downward's translator leaves output.sas), and never answers."""

    def _solve(self, problem, heuristic=None, timeout=None, output_stream=None):
        helper = subprocess.Popen(["sleep", "600"])
        with open(LITTER, "w", encoding="utf-8") as f:
            f.write("a planner's work file")
        record = os.environ[PID_FILE_ENV]
        with open(record + ".part", "w", encoding="utf-8") as f:
            f.write(f"{helper.pid}\n{os.getcwd()}")
        os.replace(record + ".part", record)  # whole when it appears: tests wait for it
        time.sleep(600)


class Crash(_Fake):
    """Dies without a word, as a segfaulting native planner would."""

    def _solve(self, problem, heuristic=None, timeout=None, output_stream=None):
        os._exit(3)


class Garbage(_Fake):
    """Claims success with a plan that executes nothing of the program."""

    def _solve(self, problem, heuristic=None, timeout=None, output_stream=None):
        solved = PlanGenerationResultStatus.SOLVED_SATISFICING
        return PlanGenerationResult(solved, SequentialPlan([]), self.name)


def hang_record(path) -> tuple[int, str]:
    """What Hang wrote to the PID_FILE_ENV file: its helper's pid and the folder it ran in."""
    pid, ran_in = Path(path).read_text(encoding="utf-8").split("\n")
    return int(pid), ran_in


def alive(pid: int) -> bool:
    """Whether a process with this pid still exists (a fake's helper must not outlive its planner)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True
