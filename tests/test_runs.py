"""Step paths name the composite runs a step serves; replays that read steps by them keep one reading."""

from __future__ import annotations

import functools
from dataclasses import replace

import pytest
from party_model import CP, party

from runtime import program as pg
from runtime.greedy import construct
from runtime.improve_replay import Replayer, specs_of
from runtime.plan import Plan, PlanStep
from runtime.validate import validate

GUEST_ARGS = ("FindGuest_guest", "AskOrder_guest", "Deliver_guest", "HandOver_guest")


@functools.cache
def greedy_plan() -> Plan:
    model, goal = party()
    plan = construct(model, goal, 30, budget=0.0, check=False)
    assert plan is not None
    return plan


def _arg(step: PlanStep, name: str) -> str | None:
    return next((str(v.value).rsplit("#", 1)[-1] for u, v in step.args if u == CP + name), None)


def _replay(steps: list[PlanStep], by_run: bool, loose: bool = False) -> tuple[pg.Program, list[int]]:
    """The program after the steps one at a time, and the readings kept after each."""
    model, goal = party()
    program, readings = pg.initial_program(model, goal), []
    for step in sorted(steps, key=pg.step_order):
        program = pg.progress(program, [step], by_run=by_run, loose=loose)
        readings.append(len(program.configs))
    return program, readings


def test_greedy_steps_name_the_guest_or_can_they_serve() -> None:
    """Each step's path starts at the goal's Perform of its guest (or can) and ends at its own Perform."""
    model, _ = party()
    runs = pg.build_static(model).runs
    for step in greedy_plan().steps:
        head, *middle, last = step.path
        assert last.startswith(CP) and all(u in runs for u in (head, *middle))
        guest = next((g for a in GUEST_ARGS if (g := _arg(step, a))), None)
        if guest is not None:
            assert head == CP + f"CocktailParty_{guest}", step
    # the tray runs of a guest: the PickUp of the drink its Deliver brings names the same guest
    delivered = {_arg(s, "Deliver_drink"): s.path[0] for s in greedy_plan().steps if _arg(s, "Deliver_drink")}
    picks = [s for s in greedy_plan().steps if _arg(s, "PickUp_drink") in delivered]
    assert picks and all(s.path[0] == delivered[_arg(s, "PickUp_drink")] for s in picks)


def test_reading_steps_by_their_runs_keeps_one_reading() -> None:
    """Four guests' PickUps and drives fit many runs (26 readings at once); read by run, one."""
    plain, plain_readings = _replay(greedy_plan().steps, by_run=False)
    by_run, run_readings = _replay(greedy_plan().steps, by_run=True)
    assert max(plain_readings) >= 12 and set(run_readings) == {1}
    assert pg.is_final(plain)[0] and pg.is_final(by_run)[0]


def test_paths_of_other_runs_fail_the_run_reading_but_not_the_validator() -> None:
    """A PickUp given another guest's path is read as that guest's by run, so the run reading gets
    stuck; paths are hints, so the validator still finds the plan valid."""
    model, goal = party()
    steps = list(greedy_plan().steps)
    picks = [i for i, s in enumerate(steps) if _arg(s, "PickUp_drink") and "guest" in s.path[0]]
    first, second = picks[:2]
    steps[first], steps[second] = (replace(steps[first], path=steps[second].path),
                                   replace(steps[second], path=steps[first].path))
    with pytest.raises(pg.ProgressError):
        _replay(steps, by_run=True)
    assert validate(Plan(steps, greedy_plan().tick), model, goal).ok


def test_a_stale_path_is_read_as_any_run_and_the_rest_by_their_runs() -> None:
    """With `loose`, the PickUps whose paths name each other's guest are read as any run's PickUp and
    every other step as its own run's: the plan reads as a finished execution in a few readings (the
    validator's first pass: an 8x30 plan whose twin DriveTo named a stale run was 'undecided' in 60 s)."""
    steps = list(greedy_plan().steps)
    picks = [i for i, s in enumerate(steps) if _arg(s, "PickUp_drink") and "guest" in s.path[0]]
    first, second = picks[:2]
    steps[first], steps[second] = (replace(steps[first], path=steps[second].path),
                                   replace(steps[second], path=steps[first].path))
    program, readings = _replay(steps, by_run=True, loose=True)
    _, plain = _replay(steps, by_run=False)
    assert pg.is_final(program)[0]
    assert max(readings) > 1 and max(readings) < max(plain)  # the stale steps opened a few readings only


def test_a_replay_commits_to_the_runs_its_specs_name() -> None:
    """Local search's replay of a plan keeps its steps' runs and ends with one reading."""
    model, goal = party()
    plan = greedy_plan()
    decoded = Replayer(model, goal, plan).decode(specs_of(plan))
    assert decoded is not None and decoded.dropped == 0
    assert len(decoded.points[-1].program.configs) == 1
    assert sorted(s.path for s in decoded.plan.steps) == sorted(s.path for s in plan.steps)


def test_a_replay_names_the_runs_it_placed_steps_of_a_plan_without_them() -> None:
    """Steps whose paths name only their Perform get the runs the replay put them in, and the plan
    read by those runs is a finished execution (so the validator's first pass settles it)."""
    model, goal = party()
    bare = Plan([replace(s, path=s.path[-1:]) for s in greedy_plan().steps], greedy_plan().tick)
    decoded = Replayer(model, goal, bare).decode(specs_of(bare))
    assert decoded is not None and all(len(s.path) >= 2 for s in decoded.plan.steps)
    program, _ = _replay(decoded.plan.steps, by_run=True)
    assert pg.is_final(program)[0]


def test_relink_names_in_the_plan_the_runs_the_finished_reading_gives() -> None:
    """A step placed on another run than the one that used it names it in the replay's list; the
    relinked plan names the run whose bindings it fits, so it reads by runs to the end, while the list
    the search moves keeps the paths it was placed by."""
    model, goal = party()
    plan = greedy_plan()
    replayer = Replayer(model, goal, plan)
    decoded = replayer.decode(specs_of(plan))
    assert decoded is not None
    picks = [k for k, s in enumerate(decoded.steps) if _arg(s, "PickUp_drink") and "guest" in s.path[0]]
    first, second = picks[:2]
    true_paths = decoded.steps[first].path, decoded.steps[second].path
    steps = list(decoded.steps)  # as if each PickUp had been placed on the other's run
    steps[first], steps[second] = (replace(steps[first], path=true_paths[1]),
                                   replace(steps[second], path=true_paths[0]))
    stale = replace(decoded, steps=steps, plan=Plan(list(steps), plan.tick))
    with pytest.raises(pg.ProgressError):
        _replay(stale.plan.steps, by_run=True)
    relinked = replayer.relink(stale)
    shown = {(s.start, s.process, s.robot, s.args): s.path for s in relinked.plan.steps}
    named = [shown[(s.start, s.process, s.robot, s.args)] for s in (steps[first], steps[second])]
    assert named == list(true_paths)
    program, _ = _replay(relinked.plan.steps, by_run=True)
    assert pg.is_final(program)[0]
    assert relinked.steps == steps
