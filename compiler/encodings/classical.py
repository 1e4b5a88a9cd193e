"""classical: sequential instantaneous actions with costs (fast-downward, fast-downward-opt).

Same program counter as flat; durations become action costs (travel cost from
the static travel fluent); no resources (the plan is sequential); a Result
with a condition becomes action variants instead of a conditional effect.
"""

from __future__ import annotations

import itertools
from typing import Any

import unified_planning.shortcuts as ups

from compiler import model as m
from compiler.encodings.actions import ActionSpec, Assign
from compiler.encodings.base import ActionInfo, CompiledProblem, Encoding
from compiler.encodings.pc import PcCompiler, _dedupe
from compiler.encodings.program import Node


class _ClassicalCompiler(PcCompiler):
    def __init__(self, *args: Any) -> None:
        super().__init__(*args)
        self.b.resources = False
        self.costs: dict[Any, Any] = {}

    def perform_action(self, n: Node, spec: ActionSpec, pre: list[Any], start: list[Assign],
                       end: list[Assign]) -> None:
        """One action per combination of conditional-result cases."""
        options = [[(case, c.effects) for case in c.cases] + [(case, []) for case in c.negated]
                   for c in spec.conditionals]
        for i, combo in enumerate(itertools.product(*options)):
            tests = [x for case, _ in combo for x in case]
            effects = [e for _, effs in combo for e in effs]
            suffix = f"_v{i}" if spec.conditionals else ""
            self._variant(n, spec, suffix, pre + tests,
                          list(spec.start_effects) + start + list(spec.end_effects) + effects + end)

    def _variant(self, n: Node, spec: ActionSpec, suffix: str, pre: list[Any],
                 effects: list[Assign]) -> None:
        name = self.names.fresh(f"{spec.process.name}_{n.id}{suffix}", "action", spec.process.uri)
        act = ups.InstantaneousAction(name, {p.name: p.type for p in spec.params})
        for c in list(spec.pre) + pre:
            if not c.is_true():
                act.add_precondition(c)
        for f, v in _dedupe(effects):
            act.add_effect(f, v)
        self.problem.add_action(act)
        self.costs[act] = self._cost(spec)
        self.cp.actions[name] = ActionInfo(spec.process.uri, tuple(spec.param_uris),
                                           spec.robot_index, spec.ticks, spec.travel, n.path)

    def _cost(self, spec: ActionSpec) -> Any:
        """Duration ticks as one plain term: a constant or a static travel fluent."""
        if spec.travel is None:
            return ups.Int(spec.ticks)
        return self.b.travel_fluent(spec.ticks)(*spec.travel_args())

    def set_objective(self) -> None:
        costs = {a: self.costs.get(a, ups.Int(0)) for a in self.problem.actions}
        self.problem.add_quality_metric(ups.MinimizeActionCosts(costs))
        self.cp.objective = "action-costs (duration ticks)"


class ClassicalEncoding(Encoding):
    name = "classical"
    file_extension = "pddl"

    def compile(self, model: m.ProcessModel, goal: m.Goal) -> CompiledProblem:
        return _ClassicalCompiler(self.name, model, goal).run()
