"""The constructive planner (runtime.greedy): valid plans, None when there is none, its dead-end tests."""

from __future__ import annotations

import dataclasses
import functools
import json
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest
from builders import EX, action, perform, single_model
from catalogue_checks import check_plan
from party_model import CP, party

from compiler import model as m
from compiler.generate import write_party
from compiler.load import load
from compiler.pipeline import resolve_goal
from runtime.bounds import lower_bound
from runtime.greedy import PASSES, Construction, Search, construct, know
from runtime.greedy_needs import robot_needs
from runtime.greedy_rank import RULES
from runtime.greedy_sift import KEEP, values
from runtime.greedy_steps import options
from runtime.greedy_timeline import GrowingTimeline
from runtime.plan import Plan
from runtime.program import initial_program, progress
from runtime.timeline import Timeline
from runtime.validate import validate

ROOT = Path(__file__).resolve().parent.parent
CATALOGUE = ROOT / "domains" / "catalogue"
TIMEOUT = 60.0  # a loaded machine is slow, not wrong: every search here takes well under a second idle


@functools.cache
def folder(test_id: str) -> tuple[m.ProcessModel, m.Goal, dict[str, Any]]:
    """Model, default goal and expected.json of a catalogue folder."""
    model = load([CATALOGUE / test_id])
    expected = json.loads((CATALOGUE / test_id / "expected.json").read_text(encoding="utf-8"))
    return model, resolve_goal(model, None, ()), expected


FOLDERS = sorted(p.name for p in CATALOGUE.iterdir() if (p / "expected.json").is_file())
SOLVABLE = [f for f in FOLDERS if folder(f)[2]["solvable"]]
UNSOLVABLE = [f for f in FOLDERS if not folder(f)[2]["solvable"]]


@pytest.mark.parametrize("test_id", SOLVABLE)
def test_catalogue_plans_are_valid_and_as_expected(test_id: str) -> None:
    """Every solvable catalogue folder: a plan the validator accepts, every expected.json key holds."""
    model, goal, expected = folder(test_id)
    plan = construct(model, goal, timeout=TIMEOUT)
    assert plan is not None and plan.planner == "greedy"
    assert validate(plan, model, goal).ok
    assert check_plan(expected, plan, model, optimal=False) == []


@pytest.mark.parametrize("test_id", UNSOLVABLE)
def test_unsolvable_catalogue_folders_give_none(test_id: str) -> None:
    model, goal, _ = folder(test_id)
    assert construct(model, goal, timeout=TIMEOUT) is None


def _needs(proc: m.AtomicProcess, fact: str, uses_up: bool = False) -> m.AtomicProcess:
    """The action, needing the robot-free fact `fact()` (and deleting it when `uses_up`)."""
    atom = m.Atom(EX + fact, ())
    results = (m.Result(effects=(m.Effect(atom, positive=False),)),) if uses_up else ()
    return dataclasses.replace(proc, preconditions=atom, results=results)


def test_a_need_nothing_brings_about_gives_none_at_once() -> None:
    """No step can start (a fact nobody makes): None, long before the timeout."""
    a1 = _needs(action("Arbitrary_Action_1"), "charged")
    model, goal = single_model(lambda acts: m.Sequence(EX + "seq", (perform(acts[0], "p1"),)), [a1])
    t0 = time.monotonic()
    assert construct(model, goal, timeout=30.0) is None
    assert time.monotonic() - t0 < 10.0


def test_a_fact_used_up_by_the_first_step_is_a_dead_end() -> None:
    """a1 uses up the only token that a2 needs later: every first step is dead, so None."""
    a1 = _needs(action("Arbitrary_Action_1"), "token", uses_up=True)
    a2 = _needs(action("Arbitrary_Action_2"), "token")
    model, goal = single_model(
        lambda acts: m.Sequence(EX + "seq", (perform(acts[0], "p1"), perform(acts[1], "p2"))), [a1, a2])
    model.world.facts.add(m.Atom(EX + "token", ()))
    assert construct(model, goal, timeout=30.0) is None
    model.world.facts.clear()
    a2_free = dataclasses.replace(a2, preconditions=m.TRUE)
    model.processes[a2_free.uri] = a2_free
    model.world.facts.add(m.Atom(EX + "token", ()))
    assert construct(model, goal, timeout=30.0) is not None  # the same program without the later need


@pytest.mark.parametrize("rule", sorted(RULES))
@pytest.mark.parametrize("test_id", ["B1.2.3", "C3", "D2", "E2"])
def test_every_rule_plans_alone(rule: str, test_id: str) -> None:
    """Each registered rule finishes alone, strict or not (identical twins, travel, conflicts, loops)."""
    model, goal, expected = folder(test_id)
    for strict in (True, False):
        plan = construct(model, goal, timeout=TIMEOUT, passes=((rule, strict),))
        assert plan is not None and check_plan(expected, plan, model, optimal=False) == []


def test_passes_name_registered_rules() -> None:
    assert PASSES and all(name in RULES for name, _ in PASSES)
    assert any(not strict for _, strict in PASSES)  # a permissive pass catches what strict ones skip


def _step_names(plan: Plan) -> list[tuple]:
    return [(s.start, s.duration, s.process, s.args, s.robot) for s in plan.steps]


@functools.cache
def party_plan() -> Plan:
    """The default party's plan, unvalidated (the validator alone takes a second or more there)."""
    model, goal = party()
    plan = construct(model, goal, timeout=TIMEOUT, check=False)
    assert plan is not None
    return plan


def test_default_party_is_planned_and_deterministic() -> None:
    """The default party (2 robots, 4 guests; the baseline finds nothing in 60 s): valid, the same twice."""
    model, goal = party()
    again = construct(model, goal, timeout=TIMEOUT, check=False)
    assert again is not None and _step_names(again) == _step_names(party_plan())
    assert validate(party_plan(), model, goal).ok
    assert party_plan().makespan >= lower_bound(model, goal).ticks


def test_a_construction_cut_by_its_deadline_goes_on_to_the_same_plan() -> None:
    """Cut every 20 ms, the first pass resumes where it stopped: the plan it would make uncut."""
    model, goal = party()
    job, runs = Construction(model, goal, budget=0.0), 0
    while not job.found and job.next < len(job.passes):
        job.run(time.monotonic() + 0.02)
        runs += 1
    assert runs > 3 and job.next == 1  # cut many times, all in the first pass
    uncut = Construction(model, goal, budget=0.0)  # the first pass alone (party_plan's budget runs more)
    uncut.run(time.monotonic() + TIMEOUT)
    assert _step_names(job.best(check=False)) == _step_names(uncut.best(check=False))


def test_stop_cuts_the_pass_under_way() -> None:
    model, goal = party()
    calls = []
    job = Construction(model, goal, budget=0.0)
    job.run(time.monotonic() + TIMEOUT, stop=lambda: calls.append(1) or len(calls) > 5)
    assert not job.found and job.next == 0 and job.search.cut and job.search.nodes <= 5


def test_generated_party_2x4_is_solved(tmp_path: Path) -> None:
    write_party(tmp_path, robots=2, guests=4, seed=1)
    model = load([tmp_path / "world.ttl", ROOT / "domains" / "cocktail_party"])
    goal = resolve_goal(model, None)
    plan = construct(model, goal, timeout=TIMEOUT)
    assert plan is not None and validate(plan, model, goal).ok
    served = {str(s.arg(CP + "Deliver_guest").value) for s in plan.steps if s.process == CP + "Deliver"}
    handed = {str(s.arg(CP + "HandOver_guest").value) for s in plan.steps if s.process == CP + "HandOver"}
    assert len(served | handed) == 4


def _party_after_first_order() -> tuple[Search, Any]:
    """A search on the default party, and its program once its plan has taken the first order."""
    model, goal = party()
    search = Search(model, goal, RULES["start"], True, time.monotonic() + TIMEOUT, know(model))
    steps = party_plan().steps
    first = next(i for i, s in enumerate(steps) if s.process == CP + "AskOrder")
    return search, progress(initial_program(model, goal), steps[:first + 1])


def test_a_tray_robot_sent_to_a_side_table_is_dead_at_once() -> None:
    """The baseline's trap: the carrier drives to a place where no full drink stands (and none can be put).

    Once an order is taken, DriveTo(PICO, side table) for that guest's tray path must be dead at
    commit time, DriveTo(PICO, bar) live.
    """
    search, program = _party_after_first_order()
    timeline = GrowingTimeline(search.model, program.steps)
    found = options(program, (), timeline, search.known.grounder)
    drives = {str(o.step.arg(CP + "DriveTo_location").value).rsplit("#", 1)[-1]: o for o in found
              if o.step.process == CP + "DriveTo" and o.step.robot == CP + "PICO"}
    assert {"side_table_1", "bar"} <= set(drives)
    for place, live in (("side_table_1", False), ("bar", True)):
        o = drives[place]
        child = search.commit(program, o, timeline.extend(o.step))
        assert (child is not None) is live, place


def test_growing_timeline_matches_a_fresh_one() -> None:
    """Extending by each step of a real plan gives the same states and places as replaying all steps."""
    model, plan = party()[0], party_plan()
    grown = GrowingTimeline(model, ())
    for i, step in enumerate(plan.steps):
        grown = grown.extend(step)
        fresh = Timeline(model, plan.steps[:i + 1])
        for t in sorted({0, step.start, step.end} | {s.end for s in plan.steps[:i + 1]}):
            assert grown.state_at(t).facts == fresh.state_at(t).facts, (i, t)
            assert grown.state_at(t).positions == fresh.state_at(t).positions, (i, t)


def test_capabilities_of_robot_parameters_are_respected() -> None:
    """D1.1: only the robot with arms picks; the plan names it."""
    model, goal, _ = folder("D1.1")
    plan = construct(model, goal, timeout=TIMEOUT)
    assert plan is not None
    for step in plan.steps:
        robot = model.world.robots[step.robot]  # type: ignore[index]
        assert all(robot.has_capability(c) for c in model.processes[step.process].requires)  # type: ignore


def test_robot_parameters_carry_the_hardware_their_steps_need() -> None:
    """The tray carrier drives and delivers (Base and Tray); the loader picks and loads (Arm)."""
    needs = robot_needs(party()[0])
    op = "http://owlsplan.org/vocab#"
    assert needs[CP + "ServeByTray_carrier"] == {op + "Tray", op + "Base"}
    assert needs[CP + "ServeByTray_loader"] == {op + "Arm"}
    assert needs[CP + "TakeOrder_robot"] == {op + "Camera"}


def test_sifting_drops_drinks_of_the_wrong_kind_before_ranking() -> None:
    """Orders are planned as cola: a PickUp of the water or the juice for a guest is doomed at once."""
    search, program = _party_after_first_order()
    timeline = GrowingTimeline(search.model, program.steps)
    found = options(program, (), timeline, search.known.grounder)
    drinks = {str(o.step.arg(CP + "PickUp_drink").value) for o in found if o.step.process == CP + "PickUp"}
    kept = {str(o.step.arg(CP + "PickUp_drink").value) for o in search.sift(found, timeline)
            if o.step.process == CP + "PickUp"}
    assert {CP + "water_1", CP + "juice_1"} <= drinks
    assert kept and not kept & {CP + "water_1", CP + "juice_1"}


def test_colas_standing_together_are_twins_and_a_named_one_is_not() -> None:
    """Same kind, same place: one class; another place or kind, or a pinned cola: a class of its own."""
    model = party()[0]
    twins = know(model).twins
    facts = frozenset(model.world.facts)
    cls = twins.classer(facts, frozenset({CP + "cola_4"}))
    drink = {name: cls(m.Const(CP + name)) for name in ("cola_1", "cola_2", "water_1", "cola_3", "cola_4")}
    assert drink["cola_1"] == drink["cola_2"]
    assert len({drink[n] for n in ("cola_1", "water_1", "cola_3")}) == 3
    assert drink["cola_4"] == m.Const(CP + "cola_4") != drink["cola_3"]
    assert cls(m.Const(CP + "AMIGO")) == m.Const(CP + "AMIGO")  # robots are never twins


def test_twins_offer_one_pickup_per_class_and_the_search_still_plans() -> None:
    """After the first order: the PickUps offered with twins are those without, one per class of colas."""
    search, program = _party_after_first_order()
    timeline = GrowingTimeline(search.model, program.steps)
    known = search.known
    plain = options(program, (), timeline, known.grounder)
    paired = options(program, (), timeline, known.grounder, known.twins, search.named)

    def picks(found: list) -> set[tuple]:
        return {(o.waiting.perform.uri, o.step.robot, o.step.start, o.step.end,
                 str(o.step.arg(CP + "PickUp_location").value))
                for o in found if o.step.process == CP + "PickUp"}

    assert picks(paired) == picks(plain)  # the same timings and places are offered
    drinks = {str(o.step.arg(CP + "PickUp_drink").value) for o in paired if o.step.process == CP + "PickUp"}
    assert not {CP + "cola_2", CP + "cola_4"} & drinks  # cola_1 and cola_3 stand for their twins
    assert len(paired) < len(plain)


def test_readings_are_shared_by_instances_alike() -> None:
    """The dead-end reading of a Perform is remembered under its shape, not its instance's variable names."""
    model = party()[0]
    deadends = know(model).deadends
    pick = next(p for p in m.walk(model.processes[CP + "ServeByArm"].body) if isinstance(p, m.Perform)
                and p.process == CP + "PickUp")
    renamed = dataclasses.replace(pick, args=tuple(
        (u, m.Var(t.id + "@@other", t.type) if isinstance(t, m.Var) else t) for u, t in pick.args))
    first = deadends.reading(pick, {})
    assert deadends.reading(renamed, {}) is first and len(deadends.readings) == 1
    robot = next(t for u, t in pick.args if u == CP + "PickUp_robot")
    assert deadends.reading(pick, {robot: m.Const(CP + "PICO")})[0]  # PICO has no arm: dead
    assert not first[0]


@functools.cache
def _party_2x6_midway() -> tuple[Search, Any]:
    """A search on a generated 2x6 party, and its program a third of the way through its own plan."""
    folder = Path(tempfile.mkdtemp(prefix="greedy-2x6-"))
    write_party(folder, robots=2, guests=6, seed=1)
    model = load([folder / "world.ttl", ROOT / "domains" / "cocktail_party"])
    goal = resolve_goal(model, None)
    plan = construct(model, goal, timeout=TIMEOUT, check=False)
    assert plan is not None
    search = Search(model, goal, RULES["end-shared"], True, time.monotonic() + TIMEOUT, know(model))
    steps = sorted(plan.steps, key=lambda s: (s.start, s.end, s.process))
    return search, progress(initial_program(model, goal), steps[:len(steps) // 3])


def test_performs_alike_are_offered_for_the_first_instances_only() -> None:
    """Ordered guests' unbegun PickUps give the same steps: with alike=1 each step is offered once."""
    search, program = _party_2x6_midway()
    timeline = GrowingTimeline(search.model, program.steps)
    known = search.known
    every = options(program, (), timeline, known.grounder, known.twins, search.named)
    first = options(program, (), timeline, known.grounder, known.twins, search.named, alike=1)

    def offered(found: list) -> set[tuple]:
        return {(o.waiting.perform.uri, o.step.start, o.step.args) for o in found}

    assert offered(first) == offered(every)
    def picking(found: list) -> int:
        return len({id(o.waiting) for o in found if o.step.process == CP + "PickUp"})

    assert picking(every) > picking(first)


def test_sifting_keeps_a_few_live_options_per_perform_and_robot() -> None:
    """A 2x6 party mid-way: every group keeps at most 2 x KEEP options, and its earliest-ending live one."""
    search, program = _party_2x6_midway()
    timeline = GrowingTimeline(search.model, program.steps)
    found = options(program, (), timeline, search.known.grounder, search.known.twins, search.named)
    kept = search.sift(found, timeline)
    assert kept
    groups: dict[tuple, list] = {}
    for o in found:
        groups.setdefault((id(o.config), id(o.waiting), o.step.robot), []).append(o)
    kept_ids = {id(o) for o in kept}
    deadends = search.known.deadends
    for group in groups.values():
        mine = [o for o in group if id(o) in kept_ids]
        assert len(mine) <= 2 * KEEP
        if group[0].waiting.perform.uri not in search.known.statics.positioning and mine:
            env = dict(group[0].config[1])
            outlook = deadends.outlook(group[0].config[0], env)
            live = [o for o in group if not deadends.doomed(outlook, env, o.entered, values(o),
                                                            [timeline.state_at(o.step.start)])]
            assert min(o.step.end for o in mine) == min(o.step.end for o in live)
