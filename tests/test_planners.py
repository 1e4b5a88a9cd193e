"""Planner registry and containment: hangs, crashes, orphans and garbage are reported, not inherited."""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path

import pytest
from fake_engines import PID_FILE_ENV, alive, hang_record

from compiler.errors import NoPlan
from compiler.pipeline import compile_files
from runtime import planners, planning
from runtime.planners import PLANNERS, PlannerSpec, PlanStatus, solve
from runtime.planning import (
    BOUND_PROOF,
    MIN_POLISH_SECONDS,
    RETRIES,
    other_rules_seconds,
    plan_compiled,
    polish_seconds,
)
from runtime.validate import validate

DOMAINS = Path(__file__).resolve().parent.parent / "domains"
A1_1 = DOMAINS / "catalogue" / "A1.1"
FAKES = {name: PlannerSpec(name, name, ("htn",), module="fake_engines", cls=cls)
         for name, cls in (("fake-hang", "Hang"), ("fake-crash", "Crash"), ("fake-garbage", "Garbage"))}


@pytest.fixture(scope="module")
def compiled():
    return compile_files([A1_1], encoding="htn")


@pytest.fixture
def fakes(monkeypatch):
    """Register the misbehaving engines for one test; shorten the kill grace period."""
    monkeypatch.setattr(planners, "PLANNERS", {**PLANNERS, **FAKES})
    monkeypatch.setattr(planners, "GRACE_SECONDS", 0.5)
    planners.up_environment()


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_every_registered_planner_is_installed_and_named(name: str) -> None:
    spec = planners.create_planner(name)
    assert planners.installed(spec), f"{name} is registered but its engine is missing"
    assert spec.encodings and set(spec.encodings) <= {"htn", "flat", "classical"}


def test_hanging_planner_times_out_and_leaves_no_process_and_no_file(fakes, compiled, tmp_path,
                                                                     monkeypatch) -> None:
    """Killed at its timeout, a planner leaves no process, and no work file where the user runs owlsplan."""
    pid_file = tmp_path / "pid"
    monkeypatch.setenv(PID_FILE_ENV, str(pid_file))
    users = tmp_path / "cwd"
    users.mkdir()
    monkeypatch.chdir(users)
    t0 = time.perf_counter()
    outcome = solve(compiled.compiled, "fake-hang", timeout=1.0)
    assert outcome.status is PlanStatus.TIMEOUT and outcome.plan is None
    assert time.perf_counter() - t0 < 5
    pid, ran_in = hang_record(pid_file)
    assert list(users.iterdir()) == [] and Path(ran_in) != users and not Path(ran_in).exists()
    for _ in range(50):  # the killed helper may take a moment to be reaped by init
        if not alive(pid):
            break
        time.sleep(0.05)
    assert not alive(pid), "the planner's helper process survived"


def test_crashing_planner_is_reported(fakes, compiled) -> None:
    outcome = solve(compiled.compiled, "fake-crash", timeout=5.0)
    assert outcome.status is PlanStatus.ERROR
    assert "crashed (exit code 3)" in outcome.message


def test_garbage_plan_is_never_shown_and_auto_falls_back(fakes, compiled, monkeypatch) -> None:
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ("fake-garbage", "aries"))
    result = plan_compiled(compiled, planner="auto", timeout=10.0)
    assert [a.planner for a in result.attempts] == ["greedy", "fake-garbage", "aries"]
    assert result.attempts[2].status.solved and result.plan.planner in ("greedy", "aries")
    assert result.plan.steps and validate(result.plan, compiled.model, compiled.goal).ok
    assert "fake-garbage returned an invalid plan" in result.notes[0]


def test_auto_keeps_the_first_plan_when_every_engine_fails(fakes, compiled, monkeypatch) -> None:
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ("fake-crash",))
    result = plan_compiled(compiled, planner="auto", timeout=5.0)
    assert result.plan.planner == "greedy" and result.first_plan_seconds is not None
    crashes = [("fake-crash", "error")] * (1 + RETRIES)  # an early crash is run again
    assert [(a.planner, a.status.value) for a in result.attempts] == [("greedy", "solved"), *crashes]
    names = [s.process.rsplit("#", 1)[-1] for s in result.plan.steps]
    assert names == ["Arbitrary_Action_1", "Arbitrary_Action_2"]


def test_a_slow_first_plan_is_finished_beside_the_engine(fakes, compiled, monkeypatch, tmp_path) -> None:
    """The foreground try gets no time here, so the first plan can only come from beside the engine."""
    monkeypatch.setenv(PID_FILE_ENV, str(tmp_path / "pid"))  # else the hang fails at once (and is retried)
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ("fake-hang",))
    monkeypatch.setattr("runtime.planning.FIRST_SHARE", 0.0)
    result = plan_compiled(compiled, planner="auto", timeout=3.0)
    assert [a.planner for a in result.attempts] == ["greedy", "fake-hang"]
    assert result.attempts[0].status.solved and result.plan.planner == "greedy"
    names = [s.process.rsplit("#", 1)[-1] for s in result.plan.steps]
    assert names == ["Arbitrary_Action_1", "Arbitrary_Action_2"]


def test_local_search_goes_on_when_the_engine_beside_it_ends_early(fakes, monkeypatch) -> None:
    """An engine that gives up long before its timeout stopped local search beside it: polishing goes on."""
    party = compile_files([DOMAINS / "cocktail_party"], encoding="htn")
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ("fake-crash",))
    calls, real = [], planning._polish

    def polish(result, seconds, patience=None):
        calls.append((result.plan.makespan, seconds, patience))
        real(result, seconds, patience)

    monkeypatch.setattr(planning, "_polish", polish)
    result = plan_compiled(party, planner="auto", timeout=10.0)
    assert result.plan.planner == "greedy" and result.attempts[1].status is PlanStatus.ERROR
    assert len(calls) == 1 and calls[0][1] >= MIN_POLISH_SECONDS and result.plan.makespan <= calls[0][0]
    assert calls[0][2] is None  # beside an engine, polishing has a fixed time: no early stop
    assert result.polished_from is None or result.polished_from > result.plan.makespan
    assert validate(result.plan, party.model, party.goal).ok


def test_auto_without_an_installed_engine_plans_alone(compiled, monkeypatch) -> None:
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ())
    result = plan_compiled(compiled, planner="auto", timeout=5.0)
    assert [a.planner for a in result.attempts] == ["greedy"] and result.plan.planner == "greedy"
    assert validate(result.plan, compiled.model, compiled.goal).ok
    assert result.notes == ["no installed engine takes the htn encoding: list scheduling alone"]


def test_without_a_plan_the_reason_names_the_engines(fakes, compiled, monkeypatch) -> None:
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ("fake-crash",))
    monkeypatch.setattr("runtime.greedy.Construction.best", lambda self, check=True: None)
    with pytest.raises(NoPlan, match=r"every planner failed \(fake-crash: fake-crash crashed"):
        plan_compiled(compiled, planner="auto", timeout=5.0)


def test_an_engine_that_times_out_is_not_run_again(fakes, compiled, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(PID_FILE_ENV, str(tmp_path / "pid"))
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ("fake-hang",))
    result = plan_compiled(compiled, planner="auto", timeout=1.0)
    assert [(a.planner, a.status.value) for a in result.attempts] == [("greedy", "solved"),
                                                                        ("fake-hang", "timeout")]


def test_a_plan_at_the_lower_bound_is_proven_optimal_by_it(compiled) -> None:
    result = plan_compiled(compiled, planner="greedy", timeout=5.0)
    assert result.plan.makespan == result.bound.ticks == 200  # A1.1: two 10 s actions in sequence
    assert result.optimal and result.proof == BOUND_PROOF


def test_optimal_without_a_proof_says_what_each_prover_did(fakes, monkeypatch) -> None:
    c3 = compile_files([A1_1.parent / "C3"], encoding="htn")  # its optimum (14 s) is above its bound (13 s)
    monkeypatch.setitem(planners.OPTIMAL_ORDER, "htn", ("fake-crash",))
    monkeypatch.setitem(planners.AUTO_ORDER, "htn", ())
    monkeypatch.setitem(planners.PLANNERS, "fake-crash", replace(FAKES["fake-crash"], proves="makespan"))
    result = plan_compiled(c3, planner="auto", timeout=5.0, optimal=True)
    assert not result.optimal and result.plan.makespan == 140
    assert result.notes == ["no proven optimum (fake-crash failed: fake-crash crashed (exit code 3))"]
    assert [a.planner for a in result.attempts] == ["greedy", *["fake-crash"] * (1 + RETRIES)]


def test_a_proof_covers_an_equally_short_plan_of_another_planner(compiled) -> None:
    from runtime.planning import _proven

    mine = plan_compiled(compiled, planner="greedy", timeout=5.0).plan
    proof = planners.PlanningOutcome(PlanStatus.SOLVED_OPTIMALLY, "aries-opt", mine)
    longer = replace(mine, steps=[replace(s, start=s.start + 1) for s in mine.steps])
    assert _proven(proof, mine) and not _proven(replace(proof, plan=longer), mine)
    assert not _proven(replace(proof, status=PlanStatus.SOLVED_SATISFICING), mine)


def test_garbage_plan_from_a_chosen_planner_is_an_error(fakes, compiled) -> None:
    from runtime.planning import PlannerFailure

    with pytest.raises(PlannerFailure, match="fake-garbage returned an invalid plan"):
        plan_compiled(compiled, planner="fake-garbage", timeout=10.0)


def test_wrong_encoding_is_refused_before_solving(compiled) -> None:
    outcome = solve(compiled.compiled, "tamer", timeout=5.0)
    assert outcome.status is PlanStatus.ERROR and "does not take the htn encoding" in outcome.message


def test_the_outcome_says_when_the_first_plan_arrived(compiled) -> None:
    outcome = solve(compiled.compiled, "aries", timeout=30.0)
    assert outcome.status.solved
    assert 0 < outcome.extra["first_plan_seconds"] <= outcome.seconds


@pytest.mark.parametrize(("planner", "encoding", "params"), [
    ("aries", "htn", {"min-depth": "2"}), ("aries-opt", "htn", {"min-depth": "2"}),
    ("aries", "flat", None), ("tamer", "flat", None),
])
def test_aries_starts_at_the_least_depth_of_an_htn_problem(planner, encoding, params) -> None:
    cp = compile_files([A1_1], encoding=encoding).compiled
    assert planners.engine_kwargs(cp, PLANNERS[planner]).get("params") == params


def test_aries_with_a_min_depth_plans_a_loop() -> None:
    cp = compile_files([A1_1.parent / "A1.7"], encoding="htn").compiled
    outcome = solve(cp, "aries", timeout=30.0)
    assert outcome.status.solved and len(outcome.plan.steps) == 1


class _PanickingAnytime:
    """aries' optimiser as it sometimes behaves: `plans` real results, then a server panic."""

    plans = 0
    marker = ""  # a file written when the panic happens (the child's proof for the parent)

    def __init__(self, **kwargs) -> None:
        from unified_planning.shortcuts import OneshotPlanner

        self._inner = OneshotPlanner(**kwargs)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self._inner.destroy()

    def get_solutions(self, problem, timeout=None, output_stream=None):
        for _ in range(self.plans):
            yield self._inner.solve(problem, timeout=timeout, output_stream=output_stream)
        Path(self.marker).write_text("panicked", encoding="utf-8")
        raise RuntimeError("thread panicked (simulated)")


@pytest.mark.parametrize("plans", [0, 1])
def test_a_panicking_optimiser_still_yields_a_plan(compiled, monkeypatch, tmp_path, plans: int) -> None:
    import unified_planning.shortcuts as ups

    monkeypatch.setattr(_PanickingAnytime, "plans", plans)
    monkeypatch.setattr(_PanickingAnytime, "marker", str(tmp_path / "panicked"))
    monkeypatch.setattr(ups, "AnytimePlanner", _PanickingAnytime)  # the forked child inherits it
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    outcome = solve(compiled.compiled, "aries", timeout=30.0)
    assert (tmp_path / "panicked").exists()
    assert outcome.status.solved
    assert [s.process.rsplit("_", 1)[-1] for s in outcome.plan.steps] == ["1", "2"]
    assert list(scratch.iterdir()) == []  # the plain solve and the deadlines logged to our own stream


def _later(plan, ticks: int):
    """The same plan started `ticks` later (still valid, longer)."""
    from dataclasses import replace

    from runtime.plan import Plan

    steps = [replace(s, start=s.start + ticks) for s in plan.steps]
    return Plan(steps, plan.tick, plan.encoding, "elsewhere")


def test_a_longer_warm_start_is_beaten(compiled) -> None:
    first = solve(compiled.compiled, "aries", timeout=30.0).plan
    outcome = solve(compiled.compiled, "aries", timeout=30.0, warm_start=_later(first, 100))
    assert outcome.plan.planner == "aries" and outcome.extra["warm_start"] == "beaten"
    assert outcome.plan.makespan < first.makespan + 100


def test_a_warm_start_survives_a_crashing_planner(fakes, compiled) -> None:
    warm = _later(solve(compiled.compiled, "aries", timeout=30.0).plan, 0)
    outcome = solve(compiled.compiled, "fake-crash", timeout=5.0, warm_start=warm)
    assert outcome.status is PlanStatus.SOLVED_SATISFICING and outcome.plan is warm
    assert outcome.extra["warm_start"] == "kept" and "crashed" not in outcome.message
    assert outcome.message == f"kept the warm start ({warm.makespan} ticks; fake-crash: error)"


def test_work_alongside_a_solve_is_told_when_the_answer_is_in(fakes, compiled, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv(PID_FILE_ENV, str(tmp_path / "pid"))
    seen: list[tuple[bool, float]] = []
    t0 = time.monotonic()

    def work(done) -> None:
        while not done() and time.monotonic() - t0 < 30:
            time.sleep(0.02)
        seen.append((done(), time.monotonic() - t0))

    outcome = solve(compiled.compiled, "fake-hang", timeout=1.0, alongside=work)
    assert outcome.status is PlanStatus.TIMEOUT
    assert len(seen) == 1 and seen[0][0] and seen[0][1] < 15  # told, and joined before solve returned


PARTY = A1_1.parent.parent / "cocktail_party"


def test_greedy_s_other_rules_replace_a_longer_first_plan() -> None:
    """The first plan comes from the first rule; the others run after it and the shortest stands."""
    from runtime.greedy import PASSES, construct
    from runtime.planning import _other_passes

    comp = compile_files([PARTY], encoding="htn")
    first = construct(comp.model, comp.goal, budget=0.0)
    others = construct(comp.model, comp.goal, budget=float("inf"), passes=PASSES[1:])
    better = _other_passes(first, comp, 60.0)
    assert others.makespan < first.makespan  # on the party another rule wins (148.7 vs 155.7 s)
    assert better.makespan == others.makespan and validate(better, comp.model, comp.goal).ok
    assert _other_passes(first, comp, 60.0, stop=lambda: True) is first  # a finished engine stops them
    assert _other_passes(first, comp, 0.0) is first  # no time: no pass


@pytest.mark.parametrize("elapsed, alone_in, improve, seconds", [
    (1.0, None, 3.0, 1.5), (20.0, None, 3.0, 6.0), (60.0, None, 3.0, 10.0),
    (1.0, 60.0, 3.0, 3.0), (21.0, 60.0, 3.0, 39.0), (59.5, 60.0, 3.0, 10.0), (4.0, 20.0, 1.0, 4.0)])
def test_local_search_after_planning(elapsed: float, alone_in: float | None, improve: float,
                                     seconds: float) -> None:
    """A share of the planning time within 1.5-10 s; the list scheduler alone gets `improve` times the
    planning time within the timeout, at least that share (8x30: first plan 21 s of 60, 39 s of local
    search unless it converges; a replan of the executive, improve 1: as long as planning took)."""
    assert polish_seconds(elapsed, alone_in, improve) == pytest.approx(seconds)


@pytest.mark.parametrize("since_gain, to_gain, patience, done", [
    (0.5, 0.2, 1.0, False), (1.0, 0.2, 1.0, True), (10.0, 17.0, 1.0, False), (17.0, 17.0, 1.0, True),
    (20.0, 17.0, 2.0, False)])
def test_local_search_converges_when_it_waited_as_long_again(since_gain: float, to_gain: float,
                                                            patience: float, done: bool) -> None:
    """At least a second after the last gain, and `patience` times as long as the search took to reach it."""
    from runtime.improve import converged

    assert converged(since_gain, to_gain, patience) is done


@pytest.mark.parametrize("timeout, first, left", [(60.0, 2.6, 27.4), (60.0, 7.0, 23.0), (60.0, 9.1, 0.0),
                                                  (60.0, 15.0, 0.0), (300.0, 20.0, 130.0), (60.0, 31.0, 0.0)])
def test_other_rules_run_only_when_their_share_holds_three_first_plans(timeout: float, first: float,
                                                                      left: float) -> None:
    """Half the timeout for the first plan and the other rules; none when what is left holds less than three
    times the first plan's time (an 8x30 party's first plan takes 9 s: the 21 s left would hold two passes,
    time local search needs more there)."""
    assert other_rules_seconds(timeout, first) == pytest.approx(left)
