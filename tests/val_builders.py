"""Builders for validator tests: plan steps and one-construct goal programs."""

from __future__ import annotations

from builders import EX, action, perform, single_model

from compiler import model as m
from runtime.plan import Plan, PlanStep

A1, A2, A3 = (action(f"Arbitrary_Action_{i}") for i in (1, 2, 3))


def step(proc: m.AtomicProcess, start: int, robot: str | None = "AMIGO",
         duration: int | None = None, to: str | None = None) -> PlanStep:
    """A step of `proc` by `robot` (its agent argument too), lasting the fixed duration by default."""
    args = []
    for p in proc.parameters:
        if p.name == "robot" and robot is not None:
            args.append((p.uri, m.Const(EX + robot)))
        elif p.name == "to" and to is not None:
            args.append((p.uri, m.Const(EX + to)))
    length = proc.duration.ticks if duration is None else duration
    return PlanStep(start, length, proc.uri, tuple(args), EX + robot if robot else None)


def plan(*steps: PlanStep) -> Plan:
    return Plan(list(steps))


def of_construct(kind: type, n: int = 2, robots: int = 2):
    """A goal whose body is `kind(Perform a1, ..., Perform an)` over arbitrary actions."""
    acts = [A1, A2, A3][:n]
    body = kind(EX + kind.__name__.lower(),
                tuple(perform(a, f"p{i + 1}") for i, a in enumerate(acts)))
    return single_model(lambda _: body, acts, robots)


def then_a3(kind: type):
    """Sequence(kind(a1, a2), a3): how the construct orders its successor."""
    inner = kind(EX + kind.__name__.lower(), (perform(A1, "p1"), perform(A2, "p2")))
    body = m.Sequence(EX + "seq", (inner, perform(A3, "p3")))
    return single_model(lambda _: body, [A1, A2, A3])
