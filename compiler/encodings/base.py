"""The encoding interface and its result, shared by every encoding."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

from compiler.model import Const, Goal, ProcessModel
from compiler.names import NameTable
from runtime.plan import Plan


@dataclass(frozen=True)
class ActionInfo:
    """How to read one UP action back: which process, which parameter is what."""

    process: str | None  # atomic process URI; None for control/bookkeeping actions
    param_uris: tuple[str | None, ...] = ()  # per UP parameter; None for extras (hardware, from)
    robot_index: int | None = None
    ticks: int = 0  # fixed part of the duration
    travel: tuple[int, int, int] | None = None  # parameter indices of robot, from, to
    path: tuple[str, ...] = ()  # construct URIs from the goal to the Perform (flat, classical)


@dataclass
class CompiledProblem:
    """A unified-planning problem plus what is needed to read its plans in model terms."""

    encoding: str
    problem: Any  # unified_planning.model.AbstractProblem
    names: NameTable
    stats: dict[str, int] = field(default_factory=dict)
    objective: str = ""
    tick: float = 0.1
    actions: dict[str, ActionInfo] = field(default_factory=dict)
    consts: dict[str, Const] = field(default_factory=dict)  # object name -> model constant
    travel: dict[tuple[str, str, str], int] = field(default_factory=dict)
    # (method name, subtask ident) -> construct URIs from the method root to that subtask;
    # method name "" is the initial task network
    subtask_paths: dict[tuple[str, str], tuple[str, ...]] = field(default_factory=dict)
    min_depth: int = 0  # htn: no complete decomposition is shallower (aries may start there)

    def decode(self, up_plan: Any) -> Plan:
        """Translate a UP plan of this problem into a Plan in model terms."""
        from compiler.encodings.decode import decode_plan

        return decode_plan(self, up_plan)


class Encoding(ABC):
    """Compile a process model and goal into one kind of planning problem."""

    name: str = ""
    file_extension: str = "pddl"

    @abstractmethod
    def compile(self, model: ProcessModel, goal: Goal) -> CompiledProblem:
        """Build the problem for `goal` over `model`."""
