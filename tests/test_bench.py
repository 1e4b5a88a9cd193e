"""owlsplan bench: the smoke suite locally and on Dask, resume, contained planner failures, owlsplan's own
planners as cells (greedy, auto, baseline: no encoding compiled for the model-only ones), the report."""

from __future__ import annotations

import inspect
import json
import os
import shutil
import time
from dataclasses import asdict
from pathlib import Path

import pytest
from bench_scripts import load_bench
from fake_engines import PID_FILE_ENV, alive, hang_record

from batch.backends import create_backend
from batch.bench import resume_bench, run_bench
from batch.matrix import ENCODINGS, NO_ENCODING, Cell, Instance, build_cells, grid_instances, with_inputs
from batch.pseudo import AUTO, BASELINE, GREEDY, PSEUDO_PLANNERS
from batch.report import with_ratios, write_report
from batch.results import RESULTS, ResultLog, read_results, save_matrix
from batch.suites import SUITES, create_suite
from cli import main
from compiler.errors import UsageError
from runtime.planners import PLANNERS, PlannerSpec
from runtime.planning import BOUND_PROOF

TESTS = Path(__file__).resolve().parent
TINY = Instance("nested", (("depth", 1), ("branching", 2), ("robots", 2)))
FAKES = {name: PlannerSpec(name, name, ("htn",), module="fake_engines", cls=cls)
         for name, cls in (("fake-hang", "Hang"), ("fake-crash", "Crash"), ("fake-garbage", "Garbage"))}


def _statuses(folder: Path) -> dict[str, str]:
    return {line["key"]: line["status"] for line in read_results(folder)}


@pytest.fixture(scope="module")
def smoke_local(tmp_path_factory) -> Path:
    """The smoke suite run once through the CLI, locally, two cells at a time."""
    out = tmp_path_factory.mktemp("smoke-local")
    assert main(["bench", "--suite", "smoke", "--out", str(out), "--jobs", "2", "--json"]) == 0
    return out


def test_smoke_suite_runs_every_cell_with_a_real_status(smoke_local) -> None:
    lines = read_results(smoke_local)
    cells = create_suite("smoke").cells()
    assert sorted(line["key"] for line in lines) == sorted(c.key for c in cells)
    by_key = {line["key"]: line for line in lines}
    for cell in cells:
        line = by_key[cell.key]
        if not cell.applicable:
            assert line["status"] == "n/a"
        else:  # small instances: every planner and the baseline solve them, with valid plans
            assert line["status"] in ("solved", "optimal"), line
            assert line["valid"] is True and line["makespan"] >= line["bound"] > 0
            assert line["makespan_s"] == pytest.approx(line["makespan"] * 0.1)
            assert line["compile_s"] > 0 and line["peak_mb"] > 0
            assert (line["size"] is None) == (cell.encoding == NO_ENCODING)  # model-only: nothing encoded
            assert line["size"] is None or line["size"]["actions"] > 0
            assert line["planner_version"].startswith(("up_aries", "up_fast_downward", "owlsplan"))
        assert line["provenance"]["tool"].startswith("owlsplan")
    assert all((smoke_local / "instances" / c.instance.id / "instance.json").exists() for c in cells)


def test_smoke_suite_reports_owlsplans_planners_with_their_figures(smoke_local) -> None:
    lines = [line for line in read_results(smoke_local) if line["planner"] in (GREEDY, AUTO)]
    assert sorted({(line["planner"], line["encoding"]) for line in lines}) == [(AUTO, "htn"), (GREEDY, "-")]
    for line in lines:
        assert 0 < line["first_plan_s"] <= line["plan_s"], line
        assert line["found_by"] in ((GREEDY,) if line["planner"] == GREEDY else (GREEDY, "aries"))
        if line["polished_from"] is not None:
            assert line["polished_from"] > line["makespan"]
            assert line["polished_from_s"] == pytest.approx(line["polished_from"] * 0.1)
    # the fleet's first greedy plan (13.5 s) is far above its bound (8.4 s): local search shortens it
    assert any(line["polished_from"] for line in lines if line["planner"] == GREEDY)


def test_smoke_suite_on_a_dask_cluster_gives_the_same_statuses(smoke_local, tmp_path) -> None:
    from distributed import LocalCluster

    cells = create_suite("smoke").cells()
    cells = [c for c in cells if c.instance == cells[0].instance]  # one instance has every kind of cell
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        summary = run_bench(cells, tmp_path, backend="dask", address=cluster.scheduler_address)
    assert summary.complete and summary.skipped == 0
    solved_as_one = {"optimal": "solved"}  # whether aries proves an optimum in time depends on the load

    def norm(statuses: dict[str, str]) -> dict[str, str]:
        return {k: solved_as_one.get(v, v) for k, v in statuses.items() if k in {c.key for c in cells}}
    assert len(norm(_statuses(tmp_path))) == len(cells)
    assert norm(_statuses(tmp_path)) == norm(_statuses(smoke_local))


def _cut_after(path: Path, lines: int, extra: int) -> None:
    """Keep `lines` complete lines and `extra` bytes of the next (a batch killed while writing)."""
    text = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"".join(text[:lines]) + text[lines][:extra])


def test_resume_after_interruption_runs_each_missing_cell_once(smoke_local, tmp_path) -> None:
    out = tmp_path / "out"
    shutil.copytree(smoke_local, out)
    before = read_results(out)
    kept = before[:-2]  # the last cell lost, the one before it cut mid-line
    _cut_after(out / RESULTS, len(kept), 40)
    assert main(["bench", "--resume", str(out), "--json"]) == 0
    after = read_results(out)
    keys = [line["key"] for line in after]
    assert sorted(keys) == sorted(line["key"] for line in before) and len(set(keys)) == len(keys)
    assert after[:len(kept)] == kept  # finished cells are neither rerun nor rewritten
    assert (out / RESULTS).read_bytes().endswith(b"\n")


def _wait_for(predicate, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.2)
    return False


RUN_SAVED = ("import sys; from pathlib import Path; from batch.bench import run_bench; "
             "from batch.results import load_matrix; out = Path(sys.argv[1]); "
             "run_bench(load_matrix(out), out)")


def test_a_killed_batch_leaves_no_process_behind(tmp_path, monkeypatch) -> None:
    import subprocess
    import sys

    import psutil

    _fake_env(monkeypatch, tmp_path)
    out = tmp_path / "out"
    by_name = {c.planner: c for c in _fake_cells(timeout=60.0, hang_limit_s=15.0)}
    cells = [by_name["fake-crash"], by_name["fake-hang"]]  # one line written, then a cell to interrupt
    save_matrix(out, cells)
    batch = subprocess.Popen([sys.executable, "-c", RUN_SAVED, str(out)])
    hanging = lambda: read_results(out) and (tmp_path / "hang.pid").exists()  # noqa: E731
    assert _wait_for(hanging, 120), "the hanging cell did not start"
    helper = hang_record(tmp_path / "hang.pid")[0]
    tree = psutil.Process(batch.pid).children(recursive=True)
    batch.kill()
    batch.wait()
    gone = lambda: not alive(helper) and not any(p.is_running() and p.status() != "zombie" for p in tree)  # noqa: E731
    assert _wait_for(gone, 20), "cell processes outlived the killed batch"  # else alive for 60 s
    assert [line["key"] for line in read_results(out)] == [cells[0].key]  # resumable: see the next test


def test_resume_of_a_finished_batch_runs_nothing(smoke_local, tmp_path) -> None:
    out = tmp_path / "out"
    shutil.copytree(smoke_local, out)
    summary = resume_bench(out)
    assert summary.written == [] and summary.skipped == len(read_results(smoke_local))


def _fake_cells(timeout: float, hang_limit_s: float) -> list[Cell]:
    """One cell per fake planner; only the hang gets the short hard limit (a loaded machine is slow)."""
    return [Cell(TINY, name, "htn", timeout, limit_s=hang_limit_s if name == "fake-hang" else 0.0,
                 spec={**asdict(spec), "encodings": ["htn"]})
            for name, spec in FAKES.items()]


def _fake_env(monkeypatch, tmp_path: Path) -> None:
    """Let cell processes import tests/fake_engines.py; the hang writes its helper's pid."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.setenv(PID_FILE_ENV, str(tmp_path / "hang.pid"))


def test_crashing_hanging_and_lying_planners_are_recorded_not_fatal(tmp_path, monkeypatch) -> None:
    _fake_env(monkeypatch, tmp_path)
    # the hang outlasts the planner timeout: the cell's own hard limit kills the process tree
    summary = run_bench(_fake_cells(timeout=60.0, hang_limit_s=12.0), tmp_path / "out", jobs=3)
    assert summary.complete
    lines = {line["planner"]: line for line in read_results(tmp_path / "out")}
    assert lines["fake-crash"]["status"] == "crash" and "exit code 3" in lines["fake-crash"]["message"]
    assert lines["fake-hang"]["status"] == "timeout" and "hard limit" in lines["fake-hang"]["message"]
    assert lines["fake-garbage"]["status"] == "invalid" and lines["fake-garbage"]["valid"] is False
    pid, ran_in = hang_record(tmp_path / "hang.pid")
    assert not Path(ran_in).exists()  # the planner's work folder went with the cell
    for _ in range(50):  # a killed process may take a moment to be reaped by init
        if not alive(pid):
            break
        time.sleep(0.1)
    assert not alive(pid), "the hanging planner's helper process survived its cell"


def test_a_cell_over_its_memory_limit_is_a_memout(tmp_path) -> None:
    cell = Cell(TINY, "aries", "htn", 10.0, memory_mb=150, spec={**asdict(PLANNERS["aries"]),
                                                                  "encodings": ["htn", "flat"]})
    run_bench([cell], tmp_path)
    (line,) = read_results(tmp_path)
    assert line["status"] == "memout", line


@pytest.mark.parametrize("planner", sorted(PLANNERS))
@pytest.mark.parametrize("encoding", ENCODINGS)
def test_unsupported_pairs_are_na_by_the_registry(planner: str, encoding: str) -> None:
    (cell,) = build_cells([TINY], [planner], [encoding], 5.0)
    assert cell.applicable == (encoding in PLANNERS[planner].encodings)


def test_baseline_is_one_cell_per_instance_whatever_the_encodings() -> None:
    cells = build_cells([TINY], [BASELINE, "aries"], ["htn", "flat"], 5.0)
    assert [c.key.split("/", 1)[1] for c in cells] == ["baseline/-", "aries/htn", "aries/flat"]


@pytest.mark.parametrize("name", sorted(PSEUDO_PLANNERS))
def test_pseudo_planners_are_cells_by_their_registry_entry(name: str) -> None:
    cells = build_cells([TINY], [name], list(ENCODINGS), 5.0)
    pseudo = PSEUDO_PLANNERS[name]
    if pseudo.model_only:  # plans on the model: one cell, no encoding
        assert [(c.encoding, c.applicable) for c in cells] == [(NO_ENCODING, True)]
    else:
        assert [(c.encoding, c.applicable) for c in cells] == [(e, e in pseudo.encodings) for e in ENCODINGS]
    assert all(c.applicable == (c.refusal == "") for c in cells)
    assert all(c.spec == {} for c in cells)  # nothing to register in the cell's child
    assert name in {c.planner for c in create_suite("smoke").cells()}  # the smoke suite runs each


@pytest.fixture
def fake_auto(monkeypatch) -> None:
    """auto's engines faked: fake-garbage (installed) for htn, one whose module is missing for flat, none
    for classical."""
    import runtime.planners

    missing = PlannerSpec("fake-missing", "fake-missing", ("flat",), module="no_such_engines", cls="Nothing")
    monkeypatch.setitem(PLANNERS, "fake-garbage", FAKES["fake-garbage"])
    monkeypatch.setitem(PLANNERS, "fake-missing", missing)
    monkeypatch.setattr(runtime.planners, "AUTO_ORDER", {"htn": ("fake-garbage",), "flat": ("fake-missing",)})


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_auto_cells_run_where_plan_compiled_does_engine_or_not(encoding, fake_auto, tmp_path) -> None:
    from batch.measure import measure
    from compiler.errors import NoPlan
    from compiler.pipeline import compile_files
    from runtime.planning import plan_compiled

    (cell,) = with_inputs(build_cells([TINY], [AUTO], [encoding], 10.0), tmp_path)
    try:  # htn: the garbage plan is rejected, greedy's stands; flat and classical: no engine, greedy alone
        runs = plan_compiled(compile_files(list(cell.inputs), encoding=encoding), AUTO, timeout=10.0) \
            .plan.planner == GREEDY
    except NoPlan as err:  # how plan_compiled once treated an encoding without an engine
        runs = "no installed planner" not in str(err)
    assert cell.applicable == runs, cell.refusal
    record = measure(cell)
    assert record["found_by"] == GREEDY, record
    assert (record["status"], record["optimal_by"]) == ("optimal", BOUND_PROOF), record  # at TINY's bound
    alone = f"no installed engine takes the {encoding} encoding: list scheduling alone"
    assert (alone in record["message"]) == (encoding != "htn")


def test_cells_a_planner_cannot_run_are_na_with_the_reason() -> None:
    from batch.cell import run_cell

    (cell,) = build_cells([TINY], ["tamer"], ["classical"], 5.0)
    assert not cell.applicable and cell.refusal == "tamer does not take the classical encoding"
    assert run_cell(cell.to_json()) == {"status": "n/a", "message": cell.refusal}


def test_grid_crosses_given_values_and_keeps_defaults() -> None:
    instances = grid_instances("party", {"robots": [2, 4], "guests": [1, 3]}, [0, 1])
    assert len(instances) == 8 and len({i.id for i in instances}) == 8
    assert "party-robots4-guests3-s1" in {i.id for i in instances}
    with pytest.raises(UsageError, match="no parameter 'wings'"):
        grid_instances("party", {"wings": [1]}, [0])


@pytest.mark.parametrize("name", sorted(SUITES))
def test_every_suite_builds_cells_for_known_families(name: str) -> None:
    cells = create_suite(name).cells()
    assert cells and len({c.key for c in cells}) == len(cells)
    assert Cell.from_json(json.loads(json.dumps(cells[0].to_json()))) == cells[0]


def test_unknown_backend_is_a_usage_error() -> None:
    with pytest.raises(UsageError, match="known: local, dask"):
        create_backend("slurm")


def test_result_log_cuts_an_incomplete_tail(tmp_path) -> None:
    (tmp_path / RESULTS).write_text('{"key": "a"}\n{"key": "b", "sta', encoding="utf-8")
    assert [line["key"] for line in read_results(tmp_path)] == ["a"]
    log = ResultLog(tmp_path)
    log.append({"key": "c"})
    log.close()
    assert [line["key"] for line in read_results(tmp_path)] == ["a", "c"]


@pytest.mark.parametrize("argv, message", [
    (["bench"], "give --family or --suite"),
    (["bench", "--suite", "smoke"], "give --out DIR"),
    (["bench", "--suite", "smoke", "--family", "party", "--out", "x"], "exactly one of"),
    (["bench", "--suite", "huge", "--out", "x"], "unknown bench suite 'huge'"),
    (["bench", "--family", "party", "--robots", "2,x", "--out", "x"], "--robots '2,x'"),
    (["bench", "--family", "party", "--param", "wings=2", "--out", "x"], "no parameter 'wings'"),
    (["bench", "--family", "party", "--planners", "nope", "--out", "x"], "unknown planner 'nope'"),
    (["bench", "--family", "party", "--encodings", "pddl3", "--out", "x"], "unknown encoding 'pddl3'"),
    (["bench", "--resume", "nowhere"], "no benchmark matrix here"),
    (["bench", "report", "nowhere"], "no benchmark results"),
    (["bench", "--suite", "smoke", "--out", "x", "--dask", " "], "--dask needs a scheduler address"),
])
def test_bad_usage_exits_2_with_one_line(argv, message, capsys, tmp_path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def _line(instance: str, planner: str, encoding: str, status: str, plan_s: float | None,
          makespan: int | None, size: int = 10) -> dict:
    return {"key": f"{instance}/{planner}/{encoding}", "instance": instance, "family": "party",
            "planner": planner, "encoding": encoding, "status": status, "plan_s": plan_s,
            "makespan": makespan, "makespan_s": makespan and makespan / 10, "gap": 0.5 if makespan else None,
            "instance_size": size, "valid": True if makespan else None}


def test_report_rows_ratios_and_plots(tmp_path) -> None:
    lines = [_line("p1", "aries", "htn", "solved", 2.0, 100), _line("p1", BASELINE, "-", "solved", 8.0, 150),
             {**_line("p1", GREEDY, "-", "solved", 1.0, 120), "first_plan_s": 0.25, "polished_from_s": 15.0},
             _line("p1", "tamer", "htn", "n/a", None, None),
             _line("p2", "aries", "htn", "timeout", 60.0, None, 20),
             _line("p2", "aries", "flat", "optimal", 4.0, 90, 20)]
    (tmp_path / RESULTS).write_text("".join(json.dumps(x) + "\n" for x in lines), encoding="utf-8")
    report = write_report(tmp_path)
    table = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert table == report.markdown and table.count("\n| p") == 6
    row = next(r for r in report.rows if r["key"] == "p1/aries/htn")
    assert row["time_ratio"] == 4.0 and row["makespan_ratio"] == 1.5
    assert next(r for r in report.rows if r["key"] == "p2/aries/flat")["time_ratio"] is None  # no baseline
    assert "| p1 | 10 | aries | htn | solved | - | - | 2.00 | - | 10.0 | 50% | yes | - | 4.00 | 1.50 |" \
        in table
    assert "| p1 | 10 | greedy | - | solved | - | 0.25 | 1.00 | 15.0 | 12.0 | 50% | yes | - | 8.00 | 1.25 |" \
        in table
    pngs = sorted(p.name for p in report.files if p.suffix == ".png")
    assert pngs == ["first-plan-party.png", "gap-party.png", "plan-time-party.png"]
    assert all((tmp_path / name).read_bytes().startswith(b"\x89PNG") for name in pngs)


def test_report_command_on_the_smoke_results(smoke_local, capsys) -> None:
    assert main(["bench", "report", str(smoke_local)]) == 0
    out = capsys.readouterr().out
    assert out.count("\n| ") == len(read_results(smoke_local)) + 1  # header + one row per cell
    rows = with_ratios(read_results(smoke_local))
    planned = [r for r in rows if r["planner"] != BASELINE and r["status"] != "n/a"]
    # a ratio is rounded to 2 digits: a millisecond baseline against seconds of local search shows 0.0
    assert planned and all(r["time_ratio"] is not None and r["makespan_ratio"] > 0 for r in planned)


def test_cells_the_backend_cannot_run_get_no_line_and_exit_1(tmp_path, monkeypatch, capsys) -> None:
    import batch.backends

    def broken(doc: dict) -> dict:
        if doc["planner"] == "tamer":
            raise RuntimeError("worker lost")
        return {"status": "n/a", "message": ""}
    monkeypatch.setattr(batch.backends, "run_cell", broken)
    argv = ["bench", "--family", "nested", "--param", "depth=1", "--planners", "tamer,aries",
            "--encodings", "classical", "--out", str(tmp_path), "--json"]
    assert main(argv) == 1
    captured = capsys.readouterr()
    doc = json.loads(captured.out)  # --json: the one document on stdout
    assert doc["ran"] == 1 and [f["key"].split("/")[1] for f in doc["failed"]] == ["tamer"]
    assert "could not be run: RuntimeError: worker lost" in captured.err
    assert [line["planner"] for line in read_results(tmp_path)] == ["aries"]


PARTY = Instance("party", (("robots", 2), ("guests", 1)))


@pytest.fixture
def encoded(monkeypatch) -> list[str]:
    """The encodings compiled from now on (compile_files and create_encoding both recorded)."""
    import compiler.encodings
    import compiler.pipeline

    seen: list[str] = []
    for module, name, param in ((compiler.pipeline, "compile_files", "encoding"),
                                (compiler.encodings, "create_encoding", "name")):
        real = getattr(module, name)

        def spy(*args, _real=real, _param=param, **kwargs):
            seen.append(inspect.signature(_real).bind(*args, **kwargs).arguments.get(_param, "htn"))
            return _real(*args, **kwargs)
        monkeypatch.setattr(module, name, spy)
    return seen


def test_model_only_cells_compile_no_encoding_and_report_the_plans_own_makespan(
        tmp_path, monkeypatch, encoded) -> None:
    import batch.measure
    from batch.measure import load_model, measure
    from runtime.validate import validate

    judged = []
    real_judge = batch.measure._judge
    monkeypatch.setattr(batch.measure, "_judge",
                        lambda plan, *rest: (judged.append(plan), real_judge(plan, *rest)))
    cells = with_inputs(build_cells([PARTY], [BASELINE, GREEDY], ["htn"], 20.0), tmp_path)
    records = [measure(c) for c in cells]
    assert encoded == []  # baseline and greedy plan on the model
    comp = load_model(list(cells[0].inputs))
    for record, plan in zip(records, judged, strict=True):
        assert record["status"] == "solved" and record["size"] is None and record["valid"] is True, record
        assert record["makespan"] == plan.makespan and validate(plan, comp.model, comp.goal).ok
        assert record["gap"] == pytest.approx((plan.makespan - record["bound"]) / record["bound"], abs=1e-4)
        assert record["bound_s"] == pytest.approx(record["bound"] * plan.tick)
        assert 0 < record["first_plan_s"] <= record["plan_s"]
    baseline, greedy = records
    assert baseline["first_plan_s"] == baseline["plan_s"]  # one valid plan, validated at the end
    assert greedy["polished_from"] is None or greedy["polished_from"] > greedy["makespan"]


def test_engine_cells_compile_their_encoding(tmp_path, monkeypatch, encoded) -> None:
    from batch.measure import measure

    _fake_env(monkeypatch, tmp_path)
    monkeypatch.setitem(PLANNERS, "fake-garbage", FAKES["fake-garbage"])  # restored after the test
    (cell,) = with_inputs([c for c in _fake_cells(20.0, 20.0) if c.planner == "fake-garbage"], tmp_path)
    record = measure(cell)
    assert "htn" in encoded and record["size"]["actions"] > 0 and record["status"] == "invalid"
    assert record["bound"] > 0 and record["bound_s"] == pytest.approx(record["bound"] * 0.1)


@pytest.mark.parametrize("error, status", [(RuntimeError("boom"), "crash"),
                                           (OSError("Cannot allocate memory"), "memout")])
def test_a_search_that_raises_is_a_record_keeping_the_figures_so_far(error, status, tmp_path,
                                                                    monkeypatch) -> None:
    import batch.measure

    def broken(*_args) -> None:
        raise error
    monkeypatch.setattr(batch.measure, "_search", broken)
    (cell,) = with_inputs(build_cells([TINY], [GREEDY], ["htn"], 5.0), tmp_path)
    record = batch.measure.measure(cell)
    assert record["status"] == status and record["message"] == f"{type(error).__name__}: {error}"
    assert record["compile_s"] > 0 and record["instance_size"] > 0


@pytest.mark.parametrize("status, expected", [("timeout", "timeout"), ("unsolvable", "no-plan"),
                                              ("error", "crash")])
def test_pipeline_failures_carry_cell_statuses(status: str, expected: str) -> None:
    from runtime.planners import PlanningOutcome, PlanStatus
    from runtime.planning import _failure  # the NoPlan whose status a cell records

    attempts = [PlanningOutcome(PlanStatus(status), "aries", message="boom")]
    assert _failure(attempts, 5.0, "ServeDrinks", []).status == expected


bench_plan = load_bench("plan")


def test_bench_plan_runs_issue_3s_parties_with_the_optimum_under_its_own_timeout() -> None:
    sizes = bench_plan.parse_sizes("2x4, 4x12,8x30")
    cells = bench_plan.party_cells(sizes, ["aries-opt", "aries", GREEDY, AUTO], 1, 60.0, 30.0, 8192)
    assert [c.key.split("/", 1)[1] for c in cells[:5]] == ["aries-opt/htn", "aries/htn", "aries/flat",
                                                            "greedy/-", "auto/htn"]
    assert len(cells) == 15 and all(c.applicable for c in cells)
    assert {c.timeout for c in cells if c.planner == "aries-opt"} == {30.0}
    assert {c.timeout for c in cells if c.planner != "aries-opt"} == {60.0}
    scale = {c.instance for c in create_suite("party-scale").cells()}  # the same generated parties
    assert {c.instance for c in cells} == scale


@pytest.mark.parametrize("call, message", [
    (lambda: bench_plan.parse_sizes("4by12"), "--sizes '4by12': expected ROBOTSxGUESTS"),
    (lambda: bench_plan.parse_sizes(" , "), "give at least one"),
    (lambda: bench_plan.party_cells([(2, 4)], ["lpg"], 1, 5.0, 5.0, 512), "--planners 'lpg'"),
])
def test_bench_plan_bad_arguments_are_usage_errors(call, message: str) -> None:
    with pytest.raises(UsageError, match=message):
        call()


def _plan_line(cell: Cell, status: str, makespan_s: float | None = None, message: str = "") -> dict:
    figures = {"makespan_s": makespan_s, "gap": makespan_s / 80.0 - 1, "plan_s": 2.0,
               "first_plan_s": 0.5, "found_by": GREEDY} if makespan_s else {}
    return {"key": cell.key, "status": status, "message": message, "compile_s": 0.3, "bound_s": 80.0,
            **figures}


def test_bench_plan_rows_compare_with_the_optimum_and_say_why_a_row_has_no_plan() -> None:
    planners = ["aries-opt", "aries", GREEDY, AUTO]
    cells = bench_plan.party_cells([(2, 4), (4, 12)], planners, 1, 60.0, 60.0, 512)
    by = {(bench_plan.size_of(c), c.planner, c.encoding): c for c in cells}
    lines = [_plan_line(by["2x4", "aries-opt", "htn"], "optimal", 100.0),
             _plan_line(by["2x4", "aries", "htn"], "solved", 110.0),
             _plan_line(by["2x4", "aries", "flat"], "timeout", message="cell killed after its hard limit"),
             _plan_line(by["2x4", GREEDY, "-"], "solved", 104.0),
             _plan_line(by["4x12", "aries-opt", "htn"], "timeout"),
             _plan_line(by["4x12", GREEDY, "-"], "solved", 150.0)]  # 2x4 auto: the backend failed
    rows = {(r["party"], r["planner"], r["encoding"]): r
            for r in bench_plan.table_rows(cells, {line["key"]: line for line in lines})}
    assert rows["2x4", "aries", "htn"]["to_optimum"] == pytest.approx(0.1)
    assert rows["2x4", "aries-opt", "htn"]["to_optimum"] == 0.0
    assert rows["4x12", GREEDY, "-"]["optimum_s"] is None and rows["4x12", GREEDY, "-"]["gap"] > 0.8
    timed_out = rows["2x4", "aries", "flat"]
    assert timed_out["makespan_s"] is None and timed_out["bound_s"] == 80.0  # the bound, plan or not
    text = bench_plan.table(list(rows.values()))
    shown = {"{0} {2}/{1}".format(*line.split()): line for line in text.splitlines()[1:] if line.strip()}
    assert shown["2x4 aries/htn"].split()[3:10] == ["0.30", "0.50", "2.00", "110.0", "80.0", "38%", "10%"]
    assert shown["4x12 aries/htn"].split()[3:11] == ["-"] * 7 + ["could"]  # no line: the backend failed
    assert shown["2x4 aries/flat"].split()[3:10] == ["0.30", "-", "-", "-", "80.0", "-", "-"]
    assert "timeout: cell killed after its hard limit" in shown["2x4 aries/flat"]
    assert "could not run" in shown["2x4 auto/htn"]
    assert len(text.splitlines()) == 1 + 10 + 1  # the header, the rows, a blank line between the parties


def test_bench_plan_json_on_a_small_party_and_its_rerun_resumes(tmp_path, capsys) -> None:
    argv = ["--sizes", "2x1", "--planners", GREEDY, "--timeout", "20", "--out", str(tmp_path), "--json"]
    assert bench_plan.main(argv) == 0
    captured = capsys.readouterr()
    doc = json.loads(captured.out)
    (row,) = doc["rows"]
    assert doc["format"] == "owlsplan-bench-plan/1" and row["status"] == "solved", row
    assert 0 < row["first_plan_s"] <= row["plan_s"] and row["makespan_s"] >= row["bound_s"] > 0
    assert row["gap"] == pytest.approx(row["makespan_s"] / row["bound_s"] - 1, abs=1e-3)
    assert "[1/1" in captured.err and "2x1 greedy/-: solved" in captured.err  # the progress line
    assert bench_plan.main(argv) == 0  # finished cells are not rerun
    again = capsys.readouterr()
    assert "0 cells to run" in again.err and json.loads(again.out)["rows"] == doc["rows"]
    changed = [*argv[:argv.index("--timeout")], "--timeout", "30", *argv[argv.index("--timeout") + 2:]]
    assert bench_plan.main(changed) == 2  # results under another timeout are not mixed in
    err = capsys.readouterr().err
    assert "finished with timeout 20.0, this run asks 30.0" in err and "fresh --out" in err
    assert len(read_results(tmp_path)) == 1  # nothing rerun or added
