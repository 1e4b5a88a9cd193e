"""flat: a temporal Problem with a program counter (tamer, aries); one durative action per Perform."""

from __future__ import annotations

from typing import Any

import unified_planning.shortcuts as ups

from compiler import model as m
from compiler.encodings.actions import ActionSpec, Assign, durative
from compiler.encodings.base import ActionInfo, CompiledProblem, Encoding
from compiler.encodings.pc import PcCompiler
from compiler.encodings.program import Node


class _FlatCompiler(PcCompiler):
    def perform_action(self, n: Node, spec: ActionSpec, pre: list[Any], start: list[Assign],
                       end: list[Assign]) -> None:
        name = self.names.fresh(f"{spec.process.name}_{n.id}", "action", spec.process.uri)
        self.problem.add_action(durative(self.b, spec, name, tuple(pre), tuple(start),
                                         tuple(end)))
        self.cp.actions[name] = ActionInfo(spec.process.uri, tuple(spec.param_uris),
                                           spec.robot_index, spec.ticks, spec.travel, n.path)

    def set_objective(self) -> None:
        self.problem.add_quality_metric(ups.MinimizeMakespan())
        self.cp.objective = "makespan"


class FlatEncoding(Encoding):
    name = "flat"
    file_extension = "pddl"

    def compile(self, model: m.ProcessModel, goal: m.Goal) -> CompiledProblem:
        return _FlatCompiler(self.name, model, goal).run()
