"""One sound prune for the baseline search: configurations that can never finish.

A configuration of the interpreter is dead when a step it must still take is
bound to a robot that lacks the step's capability (in the party, a PlaceOnTray
whose carrier is an arm robot commits the later Deliver to a robot without a
tray). Without this check the depth-first search explores every ordering of
the steps in between before it backtracks past the binding.

Must-run steps are the atomic Performs already entered (or directly inside an
entered Sequence, Split-Join, Split or Any-Order); Choice, If-Then-Else and
loops not entered yet are skipped, so the check never drops a live configuration.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

from compiler import model as m
from runtime import program as pg

Env = dict[m.Var, m.Const]


def _static_musts(c: m.Construct | None, model: m.ProcessModel) -> Iterator[m.Perform]:
    """Atomic Performs a construct not entered yet runs whatever it chooses (a safe subset)."""
    if isinstance(c, m.Perform):
        if isinstance(model.processes.get(c.process), m.AtomicProcess):
            yield c
    elif isinstance(c, (m.Sequence, m.SplitJoin, m.Split, m.AnyOrder)):
        for child in c.children:
            yield from _static_musts(child, model)


def must_performs(node: pg.Node, model: m.ProcessModel) -> Iterator[m.Perform]:
    """Atomic Performs the configuration's node must still execute."""
    if isinstance(node, pg.Waiting):
        yield node.perform
    elif isinstance(node, pg.Pending):
        yield from _static_musts(node.construct, model)
    elif isinstance(node, pg.Seq):
        for part in (node.current, *node.detached):
            yield from must_performs(part, model)
        for construct, _ in node.rest:
            yield from _static_musts(construct, model)
    elif isinstance(node, pg.Par):
        for branch in node.branches:
            yield from must_performs(branch, model)
    elif isinstance(node, pg.AnyOrd):
        if node.current is not None:
            yield from must_performs(node.current, model)
        for construct in node.pending:
            yield from _static_musts(construct, model)
    elif isinstance(node, pg.Guard):
        yield from must_performs(node.body, model)


def incapable(p: m.Perform, env: Env, model: m.ProcessModel) -> bool:
    """Whether the Perform's robot is already fixed to one that lacks a required capability."""
    proc = model.processes[p.process]
    if not isinstance(proc, m.AtomicProcess) or proc.agent is None:
        return False
    term = dict(p.args).get(proc.agent)
    value = env.get(term) if isinstance(term, m.Var) else term
    if value is None:
        return False
    robot = model.world.robots.get(str(value.value))
    return robot is None or not all(robot.has_capability(c) for c in proc.requires)


def live_configs(program: pg.Program) -> pg.Program:
    """The program without its dead configurations (possibly none left)."""
    model = program.model
    live = tuple((node, env) for node, env in program.configs
                 if not any(incapable(p, dict(env), model) for p in must_performs(node, model)))
    return program if len(live) == len(program.configs) else replace(program, configs=live)
