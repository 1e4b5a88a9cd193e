"""Atomic process -> an encoding-neutral action spec (parameters, conditions, effects, duration).

Each encoding turns a spec into a durative action (htn, flat) or into
instantaneous variants with costs (classical), adding its own bookkeeping.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import unified_planning.shortcuts as ups
from unified_planning.model import Parameter

from compiler import model as m
from compiler.encodings.common import AT, Builder
from compiler.encodings.conditions import atom_expr, condition_expr, dnf, term_expr
from compiler.errors import ModelError
from compiler.names import sanitize

Assign = tuple[Any, Any]  # (fluent expression, value)


@dataclass
class Conditional:
    """A Result with a condition: effects that happen only when it holds (at the end)."""

    condition: Any
    cases: list[list[Any]]  # DNF of the condition, as UP literals
    negated: list[list[Any]]  # DNF of its negation
    effects: list[Assign]


@dataclass
class ActionSpec:
    """Everything about one atomic process that every encoding shares."""

    process: m.AtomicProcess
    params: list[Parameter]
    param_uris: list[str | None]  # process parameter URI per UP parameter; None for extras
    robot_index: int | None = None
    pre: list[Any] = field(default_factory=list)  # at start
    during: list[Any] = field(default_factory=list)  # from start until (not at) the end
    start_effects: list[Assign] = field(default_factory=list)
    end_effects: list[Assign] = field(default_factory=list)
    conditionals: list[Conditional] = field(default_factory=list)
    ticks: int = 0
    travel: tuple[int, int, int] | None = None  # indices of robot, from, to parameters
    speed_index: int | None = None  # the robot's speed class, when travel is tabled per class

    def add_param(self, base: str, utype: Any, uri: str | None = None) -> Parameter:
        """Append a parameter with a name unique in this action."""
        taken = {p.name for p in self.params}
        name, n = sanitize(base), 1
        while name in taken:
            n += 1
            name = f"{sanitize(base)}{n}"
        param = Parameter(name, utype)
        self.params.append(param)
        self.param_uris.append(uri)
        return param

    def scope(self) -> dict[str, Any]:
        return {u: p for p, u in zip(self.params, self.param_uris, strict=True) if u is not None}

    def travel_args(self) -> tuple[Parameter, Parameter, Parameter]:
        """Arguments of the travel fluent: robot (or its speed class), from, to."""
        if self.travel is None:
            raise ValueError(f"{self.process.uri} does not travel")
        r, f, t = self.travel
        who = r if self.speed_index is None else self.speed_index
        return self.params[who], self.params[f], self.params[t]

    def duration(self, b: Builder) -> Any:
        """Fixed ticks plus the precomputed travel time when the process drives somewhere."""
        if self.travel is None:
            return self.ticks
        return ups.Plus(b.travel_fluent()(*self.travel_args()), self.ticks)


def action_spec(b: Builder, proc: m.AtomicProcess, finished_any: set[str]) -> ActionSpec:
    """Build the shared spec of `proc` (see DESIGN.md, construct semantics)."""
    spec = ActionSpec(proc, [], [], ticks=proc.duration.ticks)
    for p in proc.parameters:
        param = spec.add_param(p.name, b.utype(b.kind_of_class(p.type)), p.uri)
        if b.is_narrow(p.type):
            spec.pre.append(b.class_fluent(p.type)(param))
    scope = spec.scope()
    spec.pre.append(condition_expr(b, proc.preconditions, scope))
    _add_agent(b, spec)
    _add_travel(b, spec)
    _add_results(b, spec, scope)
    _consume_at_start(spec)
    _add_outputs(b, spec, scope)
    finished = b.finished_fluent(proc)(*(scope[p.uri] for p in proc.inputs))
    spec.end_effects.append((finished, ups.TRUE()))
    if proc.uri in finished_any:
        spec.end_effects.append((b.finished_any_fluent(proc.uri)(), ups.TRUE()))
    return spec


def _add_agent(b: Builder, spec: ActionSpec) -> None:
    """One hardware parameter per requirement (busy while running); else the whole robot.

    A process that names no hardware needs the robot as a whole: it takes the
    robot token, and every hardware action requires that token to stay free
    while it runs (without taking it), so hardware actions overlap each other
    on one robot only through different items, and never a whole-robot action.
    """
    proc = spec.process
    if proc.agent is None:
        return
    uris = spec.param_uris
    if proc.agent not in uris:
        raise ModelError(proc.uri, f"agent {proc.agent} is not a parameter", "fix op:agent")
    spec.robot_index = uris.index(proc.agent)
    robot = spec.params[spec.robot_index]
    if not b.resources:  # sequential: no item is ever busy, so which item serves is irrelevant
        if proc.requires:  # and a parameter per item would multiply the ground actions
            spec.pre.append(b.capable_fluent(proc)(robot))
        return
    hws = [_hardware_param(b, spec, robot, cls) for cls in proc.requires]
    for i, first in enumerate(hws):
        spec.pre += [ups.Not(ups.Equals(first, other)) for other in hws[i + 1:]]
    if hws:
        _use_resource(b, spec, "hardware", hws)
        _share_resource(b, spec, "robot", robot)
    else:
        _use_resource(b, spec, "robot", [robot])


def _hardware_param(b: Builder, spec: ActionSpec, robot: Parameter, cls: str) -> Parameter:
    hw = spec.add_param("hw_" + cls, b.utype("hardware"))
    spec.pre += [b.mounted()(robot, hw), b.class_fluent(cls)(hw)]
    return hw


def _use_resource(b: Builder, spec: ActionSpec, kind: str, members: list[Parameter]) -> None:
    """Free at start is required; busy from start to end (sequential encodings need none)."""
    if not b.resources:
        return
    free = b.free(kind)
    for x in members:
        spec.pre.append(free(x))
        spec.start_effects.append((free(x), ups.FALSE()))
        spec.end_effects.append((free(x), ups.TRUE()))


def _share_resource(b: Builder, spec: ActionSpec, kind: str, member: Parameter) -> None:
    """Require the resource free from start to end without taking it (others may share it)."""
    if b.resources:
        spec.during.append(b.free(kind)(member))


def _add_travel(b: Builder, spec: ActionSpec) -> None:
    """Drive from ?from (where the robot is) to the travelTo input first."""
    target = spec.process.duration.travel_to
    if target is None:
        return
    if spec.robot_index is None or target not in spec.param_uris:
        raise ModelError(spec.process.uri, "op:travelTo needs an agent and a location input",
                         "give the process a robot input and name its target input")
    to_i = spec.param_uris.index(target)
    robot, to = spec.params[spec.robot_index], spec.params[to_i]
    frm = spec.add_param("from", b.utype("location"))
    spec.travel = (spec.robot_index, len(spec.params) - 1, to_i)
    if b.speeds is not None:  # travel tabled per speed class: the robot's class is a parameter
        speed = spec.add_param("speed", b.utype("speed"))
        spec.speed_index = len(spec.params) - 1
        spec.pre.append(b.speed_fluent()(robot, speed))
    at = b.property_fluent(AT, ("robot", "location"))
    spec.pre.append(at(robot, frm))
    spec.start_effects.append((at(robot, frm), ups.FALSE()))
    spec.end_effects.append((at(robot, to), ups.TRUE()))
    _use_resource(b, spec, "location", [to])
    # a driving robot does nothing else meanwhile: take it whole instead of sharing it
    whole = b.free("robot")(robot) if b.resources else None
    if whole is not None and whole not in spec.pre:
        spec.during = [c for c in spec.during if c != whole]
        _use_resource(b, spec, "robot", [robot])


def _effects(b: Builder, result: m.Result, scope: dict[str, Any]) -> list[Assign]:
    out = []
    for e in result.effects:
        expr = atom_expr(b, e.atom, scope)
        if not expr.is_fluent_exp():
            raise ModelError(e.atom.predicate, "effect on an atom whose kind never matches",
                             "check the classes of the effect's arguments")
        out.append((expr, ups.TRUE() if e.positive else ups.FALSE()))
    return out


def _add_results(b: Builder, spec: ActionSpec, scope: dict[str, Any]) -> None:
    for result in spec.process.results:
        effects = _effects(b, result, scope)
        if result.condition == m.TRUE:
            spec.end_effects += effects
            continue
        spec.conditionals.append(Conditional(
            condition_expr(b, result.condition, scope),
            [[condition_expr(b, c, scope) for c in case] for case in dnf(result.condition)],
            [[condition_expr(b, c, scope) for c in case] for case in dnf(m.Not(result.condition))],
            effects))


def _conjuncts(expr: Any) -> list[Any]:
    if expr.is_and():
        return [x for arg in expr.args for x in _conjuncts(arg)]
    return [expr]


def _consume_at_start(spec: ActionSpec) -> None:
    """A precondition the process deletes is consumed when it starts, not when it ends.

    Otherwise two overlapping actions could both use one fact (two arms hand
    over and load the same can): each reads it at its start, and only the
    ends delete it. The validator applies the same rule.
    """
    needed = {x for c in spec.pre for x in _conjuncts(c)}
    consumed = [(f, v) for f, v in spec.end_effects if v.is_false() and f in needed]
    spec.end_effects = [e for e in spec.end_effects if e not in consumed]
    spec.start_effects += consumed


def _add_outputs(b: Builder, spec: ActionSpec, scope: dict[str, Any]) -> None:
    """Planned output values: unconditional withOutput bindings and assumed values."""
    bound = [o for r in spec.process.results if r.condition == m.TRUE for o in r.outputs]
    for uri, term in bound + list(spec.process.assumed):
        if uri in scope:
            spec.pre.append(ups.Equals(scope[uri], term_expr(b, term, scope)))


def durative(b: Builder, spec: ActionSpec, name: str, pre: tuple[Any, ...] = (),
             start: tuple[Assign, ...] = (), end: tuple[Assign, ...] = ()) -> Any:
    """The spec as a durative action; preconditions at start, effects at end (plus extras)."""
    act = ups.DurativeAction(name, {p.name: p.type for p in spec.params})
    act.set_fixed_duration(spec.duration(b))
    for c in list(spec.pre) + list(pre):
        if not c.is_true():
            act.add_condition(ups.StartTiming(), c)
    for c in spec.during:
        act.add_condition(ups.RightOpenTimeInterval(ups.StartTiming(), ups.EndTiming()), c)
    for f, v in list(spec.start_effects) + list(start):
        act.add_effect(ups.StartTiming(), f, v)
    for f, v in list(spec.end_effects) + list(end):
        act.add_effect(ups.EndTiming(), f, v)
    for cond in spec.conditionals:
        for f, v in cond.effects:
            act.add_effect(ups.EndTiming(), f, v, cond.condition)
    return act
