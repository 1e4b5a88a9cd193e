"""Incremental timelines (Timeline.extended, Program.timeline) answer exactly as timelines built afresh."""

from __future__ import annotations

import functools
from dataclasses import replace

import pytest
from party_model import party

from runtime.greedy import construct
from runtime.plan import PlanStep
from runtime.program import initial_program, progress, step_order
from runtime.timeline import Timeline


@functools.cache
def party_steps() -> tuple[PlanStep, ...]:
    """The greedy planner's plan for the default party, in consumption order."""
    model, goal = party()
    plan = construct(model, goal, timeout=60.0, budget=0.0)
    assert plan is not None, "the greedy planner found no party plan"
    return tuple(sorted(plan.steps, key=step_order))


def answers(timeline: Timeline) -> list:
    """Every public answer of a timeline at each moment that matters (and just after, and the end)."""
    model, _ = party()
    times = timeline.changes(-1, float("inf"))
    out: list = [times]
    for t in [0, *times, *(x + 1 for x in times), float("inf")]:
        state = timeline.state_at(t)
        out.append((t, state.facts, state.positions,
                    tuple(timeline.location_at(r, t) for r in model.world.robots)))
    return out


@pytest.mark.parametrize("cut", [0, 1, 5, 14, 27, 28])
def test_extended_answers_like_a_rebuild(cut: int) -> None:
    model, _ = party()
    steps = party_steps()
    fresh = Timeline(model, steps)
    grown = Timeline(model, steps[:cut]).extended(steps[cut:])
    assert answers(grown) == answers(fresh)


def test_extending_leaves_the_original_alone() -> None:
    model, _ = party()
    steps = party_steps()
    base = Timeline(model, steps[:10])
    before = answers(base)
    base.extended(steps[10:])
    assert answers(base) == before == answers(Timeline(model, steps[:10]))


def test_progress_keeps_the_timeline_of_its_steps() -> None:
    model, goal = party()
    program = initial_program(model, goal)
    for step in party_steps():
        program = progress(program, [step])
    assert answers(program.timeline()) == answers(Timeline(model, program.steps))
    copy = replace(program, configs=program.configs[:1])  # as pruning and capping make them
    assert copy.timeline() is program.timeline()
    assert replace(program, steps=program.steps[:3]).timeline() is not program.timeline()
