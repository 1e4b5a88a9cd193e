"""Which hardware the robot a composite parameter names must have, whatever the program chooses.

A tray carrier parameter that drives (Base) and delivers (Tray) can only be a
robot with both, so the constructive planner (runtime.greedy_steps) offers
only such robots for it instead of finding out a step later that the
carrier's Deliver is dead.
"""

from __future__ import annotations

from compiler import model as m

MUST_RUN = (m.Sequence, m.Split, m.SplitJoin, m.AnyOrder, m.RepeatUntil)


def _runs(c: m.Construct | None) -> list[m.Perform]:
    """The Performs a construct runs whichever way it goes (Choice, If and While parts left out)."""
    if isinstance(c, m.Perform):
        return [c]
    if isinstance(c, MUST_RUN):
        return [p for child in m.children(c) for p in _runs(child)]
    return []


class _Needs:
    """Hardware needs of composite parameters, each worked out once (recursion adds nothing)."""

    def __init__(self, model: m.ProcessModel):
        self.model = model
        self.memo: dict[tuple[str, str], frozenset[str]] = {}

    def of(self, proc: m.CompositeProcess, param: str, stack: tuple[str, ...]) -> frozenset[str]:
        """What the robot bound to `param` of `proc` needs for the steps `proc` surely runs."""
        key = (proc.uri, param)
        if key not in self.memo:
            self.memo[key] = frozenset()  # a recursive use adds nothing
            found: set[str] = set()
            for p in _runs(proc.body):
                inner = self.model.processes.get(p.process)
                for uri, term in p.args:
                    if not (isinstance(term, m.Var) and term.id == param):
                        continue
                    if isinstance(inner, m.AtomicProcess) and uri == inner.agent:
                        found |= set(inner.requires)
                    elif isinstance(inner, m.CompositeProcess) and inner.uri not in stack:
                        found |= self.of(inner, uri, stack + (inner.uri,))
            self.memo[key] = frozenset(found)
        return self.memo[key]


def robot_needs(model: m.ProcessModel) -> dict[str, frozenset[str]]:
    """Variable id (a composite's parameter, or a Perform's variable for one) -> hardware its robot needs.

    A carrier parameter that drives (a Base) and delivers (a Tray) can only be a
    robot with both; the planner offers only such robots for it.
    """
    needs = _Needs(model)
    out = {q.uri: found for proc in model.composite for q in proc.parameters
           if not q.is_data and (found := needs.of(proc, q.uri, (proc.uri,)))}
    for proc in model.composite:  # a Perform's own variable for a composite's open robot input
        for p in (c for c in m.walk(proc.body) if isinstance(c, m.Perform)) if proc.body else ():
            inner = model.processes.get(p.process)
            if isinstance(inner, m.CompositeProcess):
                for uri, term in p.args:
                    if isinstance(term, m.Var) and (found := needs.of(inner, uri, (inner.uri,))):
                        out[term.id] = out.get(term.id, frozenset()) | found
    return out
