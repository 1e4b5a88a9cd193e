"""Cheap "no plan" checks that run before any search.

Planners can take their whole timeout to give up on an unsolvable problem
(aries on flat encodings), so obvious causes are found here first: no robots,
no robot with a needed capability, no object of a needed class. A check only
fires for steps the program cannot avoid (all Choice branches, not just one).
"""

from __future__ import annotations

from compiler import model as m
from compiler.pipeline import local_name


def _input_reason(model: m.ProcessModel, proc: m.AtomicProcess, term: m.Term, param: m.Parameter) -> str:
    """Why an object-typed input cannot be filled, or ''."""
    world = model.world
    if param.uri == proc.agent and isinstance(term, m.Const) and term.value not in world.robots:
        return f"robot {local_name(str(term.value))} needed by {proc.name} is not in the world"
    if param.is_data or param.uri == proc.agent or param.role is not m.Role.INPUT:
        return ""
    if isinstance(term, m.Const):
        if term.is_individual and term.value not in {i.uri for i in world.individuals()}:
            return f"no object {local_name(str(term.value))} in the world needed by {proc.name}"
        return ""
    if not world.instances(param.type):
        return f"no object of class {local_name(param.type)} needed by {proc.name}"
    return ""


def _atomic_reason(model: m.ProcessModel, proc: m.AtomicProcess, args: dict[str, m.Term]) -> str:
    """Why this atomic step can never run, or ''."""
    world = model.world
    if proc.agent is not None:
        if not world.robots:
            return "no robots in the world"
        for cls in proc.requires:
            if not any(r.has_capability(cls) for r in world.robots.values()):
                return f"no robot has capability {local_name(cls)} needed by {proc.name}"
        if len(proc.requires) > 1 and not any(
            all(r.has_capability(c) for c in proc.requires) for r in world.robots.values()
        ):
            needs = " and ".join(local_name(c) for c in proc.requires)
            return f"no robot has capabilities {needs} needed by {proc.name}"
    for param in proc.parameters:
        reason = _input_reason(model, proc, args.get(param.uri, param.var), param)
        if reason:
            return reason
    return ""


class _Checker:
    def __init__(self, model: m.ProcessModel):
        self.model = model
        self.stack: list[str] = []

    def reason(self, c: m.Construct | None) -> str:
        """Why construct `c` can never be executed, or ''."""
        if c is None:
            return ""
        if isinstance(c, m.Perform):
            return self._perform(c)
        if isinstance(c, (m.Sequence, m.Split, m.SplitJoin, m.AnyOrder)):
            return next((r for r in map(self.reason, c.children) if r), "")
        if isinstance(c, m.Choice):
            reasons = [self.reason(x) for x in c.children]
            return reasons[0] if reasons and all(reasons) else ""
        if isinstance(c, m.IfThenElse):
            reasons = [self.reason(c.then), self.reason(c.orelse)]
            return reasons[0] if all(reasons) else ""
        if isinstance(c, m.RepeatUntil):
            return self.reason(c.body)
        return ""  # Repeat-While may run zero times

    def _perform(self, p: m.Perform) -> str:
        proc = self.model.process(p.process)
        if isinstance(proc, m.AtomicProcess):
            return _atomic_reason(self.model, proc, dict(p.args))
        if proc.uri in self.stack:
            return ""
        self.stack.append(proc.uri)
        try:
            return self.reason(proc.body)
        finally:
            self.stack.pop()


def construct_reason(model: m.ProcessModel, c: m.Construct | None) -> str:
    """Why construct `c` (e.g. a Perform of a remaining program) can never run in the model's world, or ''."""
    return _Checker(model).reason(c)


def no_plan_reason(model: m.ProcessModel, goal: m.Goal) -> str:
    """The reason why the goal obviously has no plan, or '' when search is needed."""
    proc = model.process(goal.process)
    if isinstance(proc, m.AtomicProcess):
        return _atomic_reason(model, proc, dict(goal.inputs))
    checker = _Checker(model)
    checker.stack.append(proc.uri)
    return checker.reason(proc.body)
