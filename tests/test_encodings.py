"""Encodings: every construct x every encoding compiles, writes, parses back, and means what it should."""

from __future__ import annotations

import json
import tempfile
from dataclasses import replace
from pathlib import Path

import enc_builders as eb
import pytest
import unified_planning.shortcuts as ups
from builders import EX, action, perform, sequence_of_two
from unified_planning.io import PDDLReader

from compiler import model as m
from compiler.encodings import ENCODINGS, create_encoding
from compiler.errors import UnsupportedError, UsageError
from compiler.write import write_problem
from runtime import planners
from runtime.plan import Plan
from runtime.validate import validate

ups.get_environment().credits_stream = None
PLANNER = {"htn": "aries", "flat": "aries", "classical": "fast-downward"}
MODELS = eb.every_construct()
AMIGO, PICO = EX + "AMIGO", EX + "PICO"


def engine_solve(name: str, problem, timeout: float = 20):
    """One plain solve by the engine `name`, logging to a private file (up-aries leaves one in /tmp else)."""
    with tempfile.TemporaryFile("w+") as log, ups.OneshotPlanner(name=name) as planner:
        return planner.solve(problem, timeout=timeout, output_stream=log)


def solve(encoding: str, model: m.ProcessModel, goal: m.Goal) -> Plan:
    """Compile and solve with the encoding's test planner; fail the test if there is no plan."""
    cp = create_encoding(encoding).compile(model, goal)
    result = engine_solve(PLANNER[encoding], cp.problem)
    assert result.plan is not None, f"{encoding}: {result.status} {result.log_messages}"
    return cp.decode(result.plan)


def local(step_or_uri: object) -> str:
    uri = step_or_uri if isinstance(step_or_uri, str) else step_or_uri.process  # type: ignore
    return uri.rsplit("#", 1)[-1]


# ------------------------------------------------------------- registry --
@pytest.mark.parametrize("name", sorted(ENCODINGS))
def test_registry_creates_each_encoding(name: str) -> None:
    enc = create_encoding(name)
    assert enc.name == name
    assert enc.file_extension == ("hddl" if name == "htn" else "pddl")


def test_unknown_encoding_lists_the_names() -> None:
    with pytest.raises(UsageError, match="htn, flat, classical"):
        create_encoding("hddl")


# ---------------------------------------------------- write and read back --
def _reparsed_names(problem) -> set[tuple[str, str]]:
    out = {("action", a.name) for a in problem.actions}
    out |= {("fluent", f.name) for f in problem.fluents}
    out |= {("object", o.name) for o in problem.all_objects}
    if hasattr(problem, "tasks"):
        out |= {("task", t.name) for t in problem.tasks}
        out |= {("method", x.name) for x in problem.methods}
    return out


@pytest.mark.parametrize("case", sorted(MODELS))
@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_compile_write_and_parse_back(encoding: str, case: str, tmp_path: Path) -> None:
    cp = create_encoding(encoding).compile(*MODELS[case])
    paths = write_problem(cp, tmp_path)
    ext = ENCODINGS[encoding].file_extension
    assert [p.name for p in paths] == [f"domain.{ext}", f"problem.{ext}", "names.json"]
    back = PDDLReader().parse_problem(str(paths[0]), str(paths[1]))
    table = json.loads(paths[2].read_text())["names"]
    missing = {(k, n) for k, n in _reparsed_names(back) if table.get(n, {}).get("kind") != k}
    assert not missing
    assert cp.stats["actions"] == len(back.actions) > 0


def test_names_json_uses_the_writers_mangled_names(tmp_path: Path) -> None:
    cp = create_encoding("htn").compile(*sequence_of_two())
    table = json.loads(write_problem(cp, tmp_path)[2].read_text())["names"]
    assert table["amigo"] == {"kind": "object", "uri": AMIGO, "up_name": "AMIGO"}
    assert cp.names.uri_of("AMIGO") == AMIGO


# --------------------------------------------------------------- meaning --
@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize("n", [2, 5])
def test_sequence_runs_in_order(encoding: str, n: int) -> None:
    plan = solve(encoding, *eb.list_construct("sequence", n))
    assert [local(s) for s in plan.steps] == [f"A{i}" for i in range(1, n + 1)]
    assert all(a.end <= b.start for a, b in zip(plan.steps, plan.steps[1:], strict=False))
    assert plan.steps[0].path == (EX + "sequence", EX + "p0")


@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_split_join_runs_concurrently_on_two_robots(encoding: str) -> None:
    cp = create_encoding(encoding).compile(*eb.list_construct("splitjoin", 2))
    plan = planners.solve(cp, "aries", 20).plan  # a plain solve need not be the shortest
    assert plan is not None
    assert sorted(local(s) for s in plan.steps) == ["A1", "A2"]
    assert plan.robots == {AMIGO, PICO}
    assert plan.makespan == 100


def test_classical_split_join_has_both_steps() -> None:
    plan = solve("classical", *eb.list_construct("splitjoin", 2))
    assert sorted(local(s) for s in plan.steps) == ["A1", "A2"]


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_same_variable_forces_one_robot(encoding: str) -> None:
    plan = solve(encoding, *MODELS["shared"])
    assert len(plan.steps) == 2 and len(plan.robots) == 1


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_choice_runs_exactly_one(encoding: str) -> None:
    plan = solve(encoding, *eb.list_construct("choice", 5))
    assert len(plan.steps) == 1


@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_any_order_never_overlaps(encoding: str) -> None:
    plan = solve(encoding, *eb.list_construct("anyorder", 2))
    a, b = plan.steps
    assert a.end <= b.start


@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_any_order_lock_is_per_instance(encoding: str) -> None:
    model, goal = eb.two_rounds()
    cp = create_encoding(encoding).compile(model, goal)
    result = engine_solve("aries", planners.with_deadline(cp.problem, 210))  # a shared lock needs 400 ticks
    assert result.plan is not None, result.status
    plan = cp.decode(result.plan)
    assert validate(plan, model, goal).ok and len(plan.robots) == 2


def test_htn_any_order_locks_one_object_per_instance() -> None:
    cp = create_encoding("htn").compile(*eb.two_rounds())
    locks = [o.name for o in cp.problem.all_objects if o.type.name == "lock"]
    assert len(locks) == 2
    acquire = next(a for a in cp.problem.actions if a.name.startswith("acquire_"))
    assert [p.type.name for p in acquire.parameters] == ["lock"]


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize(("door_open", "branch"), [(True, "A_then"), (False, "A_else")])
def test_if_then_else_picks_branch_by_condition(encoding: str, door_open: bool,
                                                branch: str) -> None:
    plan = solve(encoding, *eb.if_then_else(door_open))
    assert [local(s) for s in plan.steps] == [branch]


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize(("already", "runs"), [(False, 1), (True, 0)])
def test_while_not_finished_runs_until_finished(encoding: str, already: bool, runs: int) -> None:
    plan = solve(encoding, *eb.repeat_while(already))
    assert len(plan.steps) == runs


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_until_runs_the_body_once(encoding: str) -> None:
    plan = solve(encoding, *eb.repeat_until())
    assert [local(s) for s in plan.steps] == ["A1"]


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_only_the_robot_with_arms_picks(encoding: str) -> None:
    plan = solve(encoding, *eb.capability())
    pick = next(s for s in plan.steps if local(s) == "Pick")
    assert pick.robot == AMIGO


@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_whole_robot_action_overlaps_no_hardware_action_of_its_robot(encoding: str) -> None:
    model, goal = eb.arm_and("Wave")
    plan = solve(encoding, model, goal)
    a, b = sorted(plan.steps, key=lambda s: s.start)
    assert a.robot == b.robot == AMIGO and a.end <= b.start
    assert validate(plan, model, goal).ok


@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_hardware_actions_of_one_robot_may_overlap_on_different_items(encoding: str) -> None:
    model, goal = eb.arm_and("Look", ("Camera",))
    cp = create_encoding(encoding).compile(model, goal)
    timed = [a for a in cp.problem.actions if isinstance(a, ups.DurativeAction)]
    hardware = [a for a in timed if a.name.startswith(("Pick", "Look"))]
    assert hardware and all("[start, end)" in map(str, a.conditions) for a in hardware)
    overlapping = Plan([replace(s, start=0) for s in solve(encoding, model, goal).steps])
    assert validate(overlapping, model, goal).ok


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_a_composite_output_is_its_inner_value(encoding: str) -> None:
    model, goal = eb.order_flow()
    plan = solve(encoding, model, goal)
    serve = next(s for s in plan.steps if local(s) == "Serve")
    assert serve.arg(EX + "Serve_kind") == m.Const(EX + "tea")
    assert validate(plan, model, goal).ok
    wrong = Plan([replace(s, args=tuple((u, m.Const(EX + "coffee") if u == EX + "Serve_kind" else v)
                                        for u, v in s.args)) for s in plan.steps])
    assert not validate(wrong, model, goal).ok


@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_a_deleted_precondition_is_consumed_at_the_start(encoding: str) -> None:
    problem = _pick_hand(encoding).compiled.problem
    (hand,) = [a for a in problem.actions if a.name.startswith("HandOver")]
    starts = {str(e.fluent) for t, effs in hand.effects.items() if t.is_from_start() for e in effs}
    assert any(s.startswith("holding(") for s in starts)


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_travel_duration_from_coordinates(encoding: str) -> None:
    plan = solve(encoding, *eb.travel())
    (step,) = plan.steps
    assert (step.robot, step.duration) == (AMIGO, 30 + 50)
    assert step.arg(EX + "Drive_to") == m.Const(EX + "near")


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
@pytest.mark.parametrize("limit", [0, 10**6])
def test_travel_is_tabled_per_speed_class_only_when_the_table_is_large(encoding: str, limit: int,
                                                                      monkeypatch) -> None:
    from compiler.encodings import common

    monkeypatch.setattr(common, "TRAVEL_TABLE_LIMIT", limit)
    model, goal = eb.travel()  # AMIGO and PICO drive at 1 m/s: one class
    problem = create_encoding(encoding).compile(model, goal).problem
    travel = next(f for f in problem.fluents if f.name.startswith("travel"))
    assert travel.signature[0].type.name == ("speed" if limit == 0 else "robot")
    assert problem.has_fluent("has_speed") == (limit == 0)
    plan = solve(encoding, model, goal)
    assert [(s.robot, s.duration) for s in plan.steps] == [(AMIGO, 30 + 50)]
    assert validate(plan, model, goal).ok


def test_flat_rejects_a_recursive_composite() -> None:
    model, goal = sequence_of_two()
    top = model.process(goal.process)
    loop = m.Sequence(EX + "again", (m.Perform(EX + "self", process=top.uri),))
    model.processes[top.uri] = m.CompositeProcess(top.uri, top.name, (), body=loop)
    with pytest.raises(UnsupportedError, match="--encoding htn"):
        create_encoding("flat").compile(model, goal)


def _split_model() -> tuple[m.ProcessModel, m.Goal]:
    """Sequence(A0, Split(A1, A2), A3)."""
    acts = [action(f"A{i}") for i in range(4)]
    p = [perform(a, f"p{i}") for i, a in enumerate(acts)]
    body = m.Sequence(EX + "seq", (p[0], m.Split(EX + "split", (p[1], p[2])), p[3]))
    return eb.model_of(body, acts)


def test_htn_split_successors_wait_only_for_its_predecessors() -> None:
    cp = create_encoding("htn").compile(*_split_model())
    (method,) = [x for x in cp.problem.methods if x.name == "m_test"]
    assert sorted(method.partial_order()) == [("s0", "s1"), ("s0", "s2"), ("s0", "s3")]


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_split_children_all_run(encoding: str) -> None:
    plan = solve(encoding, *_split_model())
    first = plan.steps[0]
    assert local(first) == "A0"
    assert sorted(local(s) for s in plan.steps[1:]) == ["A1", "A2", "A3"]
    assert all(s.start >= first.end for s in plan.steps[1:])


def test_flat_problem_solves_with_tamer_without_metric() -> None:
    cp = create_encoding("flat").compile(*eb.list_construct("splitjoin", 2))
    cp.problem.clear_quality_metrics()  # tamer supports no optimisation metric
    result = engine_solve("tamer", cp.problem)
    plan = cp.decode(result.plan)
    assert sorted(local(s) for s in plan.steps) == ["A1", "A2"]


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_goal_may_be_an_atomic_process_with_a_given_input(encoding: str) -> None:
    model, _ = eb.list_construct("sequence", 1)
    goal = m.Goal(EX + "A1", ((EX + "A1_robot", m.Const(PICO)),))
    plan = solve(encoding, model, goal)
    assert [(local(s), s.robot) for s in plan.steps] == [("A1", PICO)]


# ------------------------------------------------------------- families --
PARTY = Path(__file__).parent.parent / "domains" / "cocktail_party"
PICK_HAND = Path(__file__).parent / "data" / "encodings" / "pick_hand.ttl"


def _pick_hand(encoding: str):
    from compiler.pipeline import compile_files

    return compile_files([PARTY / "process.ttl", PARTY / "world.ttl", PICK_HAND], encoding,
                         "PickHand")


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_things_get_one_type_per_family(encoding: str) -> None:
    problem = _pick_hand(encoding).compiled.problem
    (hand,) = [a for a in problem.actions if a.name.startswith("HandOver")]
    kinds = {p.name.rsplit("_", 1)[-1]: p.type.name for p in hand.parameters}
    assert (kinds["drink"], kinds["guest"], kinds["kind"]) == ("drink", "guest", "drinkkind")



def test_a_class_without_members_joins_the_family_it_is_used_with() -> None:
    from compiler.encodings.common import Builder
    from compiler.names import NameTable

    model = _pick_hand("htn").model
    b = Builder(model, ups.Problem("p"), NameTable())
    party = "http://owlsplan.org/domains/cocktail_party#"
    assert b.kind_of_class(party + "SpottedDrink") == b.kind_of_class(party + "Drink") == "drink"
    assert b.kind_of_class(party + "EmptyDrink") == "drink"
    assert b.kind_of_class(party + "Guest") == "guest"


@pytest.mark.parametrize("encoding", ["htn", "flat"])
def test_three_thing_parameters_plan(encoding: str) -> None:
    comp = _pick_hand(encoding)
    plan = planners.solve(comp.compiled, "aries", 20).plan
    assert plan is not None and [local(s) for s in plan.steps] == ["PickUp", "HandOver"]
    assert validate(plan, comp.model, comp.goal).ok


def test_the_cocktail_party_plans_and_validates() -> None:
    from compiler.pipeline import compile_files

    comp = compile_files([PARTY], "htn")  # flat plans too, in about 10 s: too slow for here
    result = engine_solve("aries", comp.compiled.problem, timeout=30)
    assert result.plan is not None, result.status
    plan = comp.compiled.decode(result.plan)
    assert validate(plan, comp.model, comp.goal).ok
    assert sum(local(s) in ("HandOver", "Deliver") for s in plan.steps) == 4


def test_up_config_file_search_matches_unified_planning_without_inspect() -> None:
    import inspect
    import os

    import unified_planning.engines.factory as factory

    from compiler.encodings.upsetup import config_locations

    assert factory.get_possible_config_locations is config_locations  # installed on import
    outermost = os.path.abspath(inspect.stack()[-1].filename)  # what UP itself looks at
    beside = [os.path.join(os.path.dirname(outermost), n) for n in ("up.ini", ".up.ini")]
    assert config_locations()[:2] == beside


@pytest.mark.parametrize("encoding", ["flat", "classical"])
def test_split_children_have_positive_goals(encoding: str) -> None:
    """fast-downward multiplies a negative goal out over its mutex group (the party took 35 s)."""
    problem = create_encoding(encoding).compile(*_split_model()).problem
    goals = [g for goal in problem.goals for g in (goal.args if goal.is_and() else [goal])]
    assert len(goals) == 3 and not any(g.is_not() for g in goals)  # the root, and both Split children
    assert validate(solve(encoding, *_split_model()), *_split_model()).ok


@pytest.mark.parametrize("arms, capable", [(1, ["AMIGO"]), (2, ["AMIGO"]), (3, [])])
def test_classical_needs_distinct_items_without_item_parameters(arms: int, capable: list[str]) -> None:
    from builders import default_world, single_model

    model, goal = single_model(lambda a: perform(a[0], "p1"), [action("Lift", requires=("Arm",) * arms)])
    problem = create_encoding("classical").compile(model, goal).problem
    (lift,) = [a for a in problem.actions if a.name.startswith("Lift")]
    assert [p.type.name for p in lift.parameters] == ["robot"]  # no hardware parameters
    can = problem.fluent("can_Lift")
    assert [r.name for r in default_world().robots.values()
            if problem.initial_value(can(problem.object(r.name))).is_true()] == capable


# ---------------------------------------------------------- min depth --
CATALOGUE = Path(__file__).parent.parent / "domains" / "catalogue"


@pytest.mark.parametrize(("build", "depth"), [
    (lambda: eb.list_construct("sequence", 2), 2),  # goal method -> actions
    (lambda: eb.list_construct("choice", 3), 2),  # the goal takes the choice's methods -> action
    (lambda: eb.repeat_while(False), 1),  # the goal is the loop: its exit method is empty
    (lambda: eb.repeat_until(), 2),  # the body runs once, then the test task exits
])
def test_min_depth_is_the_shortest_derivation(build, depth: int) -> None:
    assert create_encoding("htn").compile(*build()).min_depth == depth


def _aries_plan_depth(problem) -> int:
    """The depth at which aries, starting from 0, finds its first plan (recursive problems)."""
    import re

    with tempfile.TemporaryFile("w+") as log, ups.OneshotPlanner(name="aries") as planner:
        result = planner.solve(problem, output_stream=log, timeout=20)
        log.seek(0)
        depths = re.findall(r"Solving with depth (\d+)", log.read())
    assert result.plan is not None and depths, result.status
    return int(depths[-1])


@pytest.mark.parametrize("folder", ["A1.7", "A1.8", "E2"])
def test_min_depth_never_exceeds_the_depth_aries_plans_at(folder: str) -> None:
    from compiler.pipeline import compile_files

    cp = compile_files([CATALOGUE / folder], "htn").compiled
    assert 0 < cp.min_depth <= _aries_plan_depth(cp.problem)


# ----------------------------------------------------------- inlining --
def test_htn_inlines_each_perform_of_a_static_composite_with_variables_of_its_own() -> None:
    model, goal = eb.two_rounds()  # Round(?r) performed twice, no preconditions
    cp = create_encoding("htn").compile(model, goal)
    assert "Round" not in {t.name for t in cp.problem.tasks}
    result = engine_solve("aries", planners.with_deadline(cp.problem, 210))
    assert result.plan is not None, result.status
    plan = cp.decode(result.plan)
    copies = {s.path[1]: s.robot for s in plan.steps}  # (split-join, r1|r2, any-order, perform)
    assert sorted(copies) == [EX + "r1", EX + "r2"] and len(set(copies.values())) == 2
    assert validate(plan, model, goal).ok


def _after_a1() -> tuple[m.ProcessModel, m.Goal]:
    """Sequence(A1, After) where After = A2 needs finished(A1): a precondition A1 changes."""
    a1, a2 = action("A1"), action("A2")
    after = replace(eb.composite("After", perform(a2, "p2")), preconditions=eb.finished_any(a1))
    model, goal = eb.model_of(m.Sequence(EX + "seq", (perform(a1, "p1"),
                                                      m.Perform(EX + "after", after.uri))), [a1, a2])
    model.processes[after.uri] = after
    return model, goal


def test_htn_keeps_a_task_for_a_composite_whose_preconditions_actions_change() -> None:
    model, goal = _after_a1()
    cp = create_encoding("htn").compile(model, goal)
    assert "After" in {t.name for t in cp.problem.tasks}
    plan = solve("htn", model, goal)
    assert [local(s) for s in plan.steps] == ["A1", "A2"] and validate(plan, model, goal).ok


def test_htn_keeps_a_task_for_a_composite_holding_a_choice_performed_twice() -> None:
    """The hospital round performs Deliver (Choice, If) twice; inlined copies once shared one choice task
    over the first copy's variables, and aries proved the round had no plan."""
    from compiler.pipeline import compile_files
    from runtime.planning import plan_compiled

    comp = compile_files([Path(__file__).resolve().parents[1] / "domains" / "hospital"], encoding="htn")
    assert "Deliver" in {t.name for t in comp.compiled.problem.tasks}
    result = plan_compiled(comp, "aries", 30.0, improve=0.0, polish=False)
    names = [s.process.rsplit("#", 1)[-1] for s in result.plan.steps]
    assert names.count("RecordDelivery") == 4  # every ward served (plan_compiled validated the plan)
