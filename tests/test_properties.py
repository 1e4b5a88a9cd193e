"""Properties over random valid construct trees (tests/strategies.py).

(a) every encoding compiles every tree, and what it writes parses back;
(b) every plan a planner finds is one our validator accepts;
(c) the htn and flat encodings agree on whether a plan exists.
Example counts keep the file near a minute on a loaded 2-core machine. The
default run draws the same examples every time (a CI run is red only for a
change, not for a lucky draw); OWLSPLAN_PROPERTY_SCALE=N runs N times as many,
drawn at random (a long search for bugs). Nested Splits (a plan with c
beside b for Sequence(Sequence(a, Split(b)), c)) are checked shape by shape in
tests/test_split_nested.py.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import replace
from pathlib import Path

import pytest
import strategies as gen
from builders import EX, OP, action, composite, location, perform, robot, sequence_of_two
from hypothesis import HealthCheck, assume, event, given, settings
from unified_planning.io import PDDLReader

from compiler import model as m
from compiler.encodings import ENCODINGS, create_encoding
from compiler.errors import NoPlan
from compiler.pipeline import Compilation
from compiler.write import write_problem
from runtime.plan import Plan
from runtime.planners import PlanStatus, solve
from runtime.planning import plan_compiled
from runtime.validate import validate

TIMEOUT = 30.0  # aries on a loaded machine
AGREE_TIMEOUT = 10.0  # per side in (c): a timeout is inconclusive, so a short one only skips more
SCALE = int(os.environ.get("OWLSPLAN_PROPERTY_SCALE", "1"))
PROVERS = {"htn": "aries", "flat": "tamer", "classical": "fast-downward"}  # quick to prove "no plan"
SETTINGS = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow], "derandomize": SCALE == 1}


def compilation(inst: gen.Instance, encoding: str) -> Compilation:
    """Compile an instance with one encoding, as the pipeline would."""
    return Compilation(inst.model, inst.goal, create_encoding(encoding).compile(inst.model, inst.goal))


def check_valid(plan: Plan, inst: gen.Instance, who: str) -> None:
    """Fail the test unless our validator accepts `plan`."""
    verdict = validate(plan, inst.model, inst.goal)
    if not verdict.ok:
        pytest.fail(f"{who} returned a plan the validator rejects: {verdict.reason}\n{inst!r}")


# ------------------------------------------------------------------ (a) --
@settings(max_examples=15 * SCALE, **SETTINGS)
@given(gen.instances())
def test_every_encoding_compiles_writes_and_reads_back(inst: gen.Instance) -> None:
    for name in ENCODINGS:
        compiled = create_encoding(name).compile(inst.model, inst.goal)
        assert compiled.stats["actions"] > 0
        with tempfile.TemporaryDirectory() as out:
            domain, problem, _ = write_problem(compiled, Path(out))
            back = PDDLReader().parse_problem(str(domain), str(problem))
        assert len(back.actions) == len(compiled.problem.actions), name


# ------------------------------------------------------------------ (b) --
PLAN_CASES = [("htn", "aries"), ("flat", "aries"), ("flat", "tamer")]


@pytest.mark.parametrize("encoding, planner", PLAN_CASES)
@settings(max_examples=10 * SCALE, **SETTINGS)
@given(inst=gen.instances(max_depth=2))
def test_every_plan_found_is_valid(encoding: str, planner: str, inst: gen.Instance) -> None:
    comp = compilation(inst, encoding)
    if planner == "aries":  # aries may run to its timeout when there is no plan; tamer proves it at once
        flat = comp.compiled if encoding == "flat" else compilation(inst, "flat").compiled
        assume(solve(flat, "tamer", AGREE_TIMEOUT).status is not PlanStatus.UNSOLVABLE)
    try:  # a named planner (not auto): an invalid plan raises PlannerFailure, which fails the test
        result = plan_compiled(comp, planner, TIMEOUT, improve=0.0, polish=False)
    except NoPlan as err:
        if err.reason.startswith("every planner failed"):  # a crash or garbage on a valid instance
            pytest.fail(f"{err}\n{inst!r}")
        event(f"{planner} on {encoding}: no plan")
        assume("within" not in err.reason)  # timed out: inconclusive
        return
    event(f"{planner} on {encoding}: plan")
    check_valid(result.plan, inst, planner)


def test_check_valid_rejects_a_broken_plan() -> None:
    """The checker used above fails on a plan that skips a step: the property can fail."""
    inst = gen.Instance(*sequence_of_two())
    comp = compilation(inst, "htn")
    good = plan_compiled(comp, "aries", TIMEOUT, improve=0.0, polish=False).plan
    check_valid(good, inst, "aries")
    broken = replace(good, steps=good.steps[1:])
    with pytest.raises(pytest.fail.Exception, match="validator rejects"):
        check_valid(broken, inst, "test")


# ------------------------------------------------------------------ (c) --
def verdict(inst: gen.Instance, encoding: str, planner: str) -> str:
    """'plan', 'none' (proven) or 'unknown' (timeout or error) for one encoding."""
    comp = compilation(inst, encoding)
    outcome = solve(comp.compiled, planner, AGREE_TIMEOUT, improve=0.0)
    if outcome.status.solved:
        check_valid(outcome.plan, inst, f"{planner} on {encoding}")
        return "plan"
    return "none" if outcome.status is PlanStatus.UNSOLVABLE else "unknown"


@settings(max_examples=10 * SCALE, **SETTINGS)
@given(gen.instances(max_depth=2))
def test_htn_and_flat_agree_on_solvability(inst: gen.Instance) -> None:
    htn, flat = verdict(inst, "htn", PROVERS["htn"]), verdict(inst, "flat", PROVERS["flat"])
    event(f"htn {htn}, flat {flat}")
    assume("unknown" not in (htn, flat))
    assert htn == flat, f"htn says {htn}, flat says {flat}: {inst!r}"


# ------------------------------------------------ shrunk counterexamples --
def camera_nobody_has() -> gen.Instance:
    """Shrunk from (a): IfThenElse(Open: Act0) | Act0(Camera 10) | robots R0(laser+base) | door closed.

    The strategy's world once lacked Camera's superclasses, and the encodings
    crashed (is_Camera(Camera) not well-formed); a capability no robot has
    must compile everywhere and plan to "no plan".
    """
    world = m.World(superclasses=gen.hardware_superclasses())
    r0 = robot("R0", gen.KITS["laser"], speed=0.5)
    world.robots[r0.uri] = r0
    for loc in (location("start", 0, 0), location("near", 2, 0)):
        world.locations[loc.uri] = loc
    world.things[gen.DOOR] = m.Thing(gen.DOOR, "door", frozenset({OP + "Thing"}))
    look = action("Act0", 1, requires=("Camera",))
    cond = m.Atom(gen.OPEN, (m.Const(gen.DOOR),))
    model = m.ProcessModel(world=world, processes={look.uri: look})
    top = composite("test", m.IfThenElse(EX + "If1", cond, perform(look, "p0")))
    model.processes[top.uri] = top
    return gen.Instance(model, m.Goal(top.uri), "IfThenElse(Open: Act0) | Act0(Camera 10) | R0(laser+base)")


@pytest.mark.parametrize("encoding", sorted(ENCODINGS))
def test_capability_nobody_has_compiles_to_no_plan(encoding: str) -> None:
    inst = camera_nobody_has()
    open_door = replace(inst.model.world.things[gen.DOOR], types=frozenset({OP + "Thing", gen.OPEN}))
    inst.model.world.things[gen.DOOR] = open_door  # the branch is taken: the Camera step is needed
    comp = compilation(inst, encoding)
    assert comp.compiled.stats["actions"] > 0
    with pytest.raises(NoPlan):  # proved by the planner: the cheap checks skip avoidable branches
        plan_compiled(comp, PROVERS[encoding], TIMEOUT, improve=0.0, polish=False)
