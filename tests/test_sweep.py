import sys

import pytest

from sim.errors import BadInput
from sim.sweep import report, spec, task
from sim.sweep.keys import run_key
from sim.sweep.results import ResultsFile
from sim.sweep.runner import run_sweep

LIPM_4 = {
    "description": "four LIPM runs",
    "fixed": {"model": "lipm", "basis": "laguerre"},
    "grid": {"scenario": ["forward", "sidewalk"], "basis.laguerre_a": [0.2, 0.5]},
}


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    yield ray
    ray.shutdown()


def sweep_of(data, name="test"):
    return spec.parse(data, name=name)


def test_a_grid_is_every_combination_with_the_fixed_fields_and_defaults():
    sweep = sweep_of(LIPM_4)
    assert len(sweep.runs) == 4 and sweep.varied == ("scenario", "basis.laguerre_a")
    assert sweep.runs[0] == {
        "model": "lipm",
        "seed": 0,
        "basis": "laguerre",
        "scenario": "forward",
        "basis.laguerre_a": 0.2,
    }
    assert len({run_key(r) for r in sweep.runs}) == 4


def test_a_key_hashes_the_whole_spec_whatever_the_order():
    assert run_key({"a": 1, "b": [1, 2]}) == run_key({"b": [1, 2], "a": 1})
    assert run_key({"a": 1}) != run_key({"a": 1.5})


def test_random_draws_are_reproducible_and_crossed_with_the_grid():
    data = {
        "fixed": {"scenario": "forward"},
        "grid": {"basis": ["pulse", "haar"]},
        "random": {
            "draws": 3,
            "rng_seed": 4,
            "command.vx": {"uniform": [0.1, 0.3]},
            "seed": {"integers": [0, 9]},
        },
    }
    first, second = sweep_of(data), sweep_of(data)
    assert first.runs == second.runs and len(first.runs) == 6
    vx = [r["command.vx"] for r in first.runs]
    assert vx[:3] == vx[3:] and all(0.1 <= v <= 0.3 for v in vx)


def test_cases_are_named_sets_of_fields_crossed_with_the_grid():
    data = {
        "fixed": {"scenario": "forward"},
        "case": [{"label": "nominal"}, {"label": "heavy", "model.torso_mass_scale": 1.1}],
        "grid": {"seed": [0, 1]},
    }
    sweep = sweep_of(data)
    assert sweep.varied == ("case", "seed") and len(sweep.runs) == 4
    assert sweep.runs[2] == {
        "model": "full",
        "seed": 0,
        "scenario": "forward",
        "case": "heavy",
        "model.torso_mass_scale": 1.1,
    }
    assert task.build(sweep.runs[2])[0].model_errors.torso_mass_scale == 1.1
    with pytest.raises(BadInput, match="label"):
        sweep_of({**data, "case": [{"model.friction": 0.5}]})


def test_unquoted_dotted_fields_mean_the_same_runs():
    import tomllib

    quoted = tomllib.loads('[fixed]\nscenario = "forward"\n"basis.laguerre_a" = 0.2\n')
    bare = tomllib.loads(
        '[fixed]\nscenario = "forward"\nbasis.laguerre_a = 0.2\n'
        "[random]\ndraws = 2\ncommand.vx = { uniform = [0.1, 0.2] }\n"
    )
    assert sweep_of(quoted).runs[0]["basis.laguerre_a"] == 0.2
    runs = sweep_of(bare).runs
    assert runs[0]["basis.laguerre_a"] == 0.2 and 0.1 <= runs[1]["command.vx"] <= 0.2


@pytest.mark.parametrize(
    "data, words",
    [
        ({"fixed": {"scenario": "forward", "basis.pole": 0.3}}, "unknown field"),
        ({"fixed": {"scenario": "forward", "model.mass": 2}}, "[model] has"),
        ({"grid": {"basis": ["pulse"]}}, "no scenario"),
        ({"fixed": {"scenario": "forward"}, "grid": {"seed": 3}}, "non-empty list"),
        ({"fixed": {"scenario": "forward"}, "random": {"seed": {"integers": [0, 3]}}}, "draws"),
    ],
)
def test_a_bad_sweep_file_says_what_to_change(data, words):
    with pytest.raises(BadInput, match=words.replace("[", r"\[")):
        sweep_of(data)


def test_a_run_edits_the_shipped_scenario_as_its_file_would():
    scenario, basis = task.build(
        {
            "scenario": "forward",
            "command.vx": 0.1,
            "model.torso_mass_scale": 1.1,
            "control.step_dcm_gain": 0.0,
            "push.direction": "left",
            "push.impulse_n_s": 15.0,
            "horizon": 20,
            "basis": "haar",
            "basis.haar_keep": 8,
        }
    )
    assert scenario.commands[0].velocity == (0.1, 0.0, 0.0)
    assert scenario.model_errors.torso_mass_scale == 1.1
    assert scenario.control.step_dcm_gain == 0.0
    assert scenario.pushes[0].force_n == pytest.approx((0.0, 150.0, 0.0))
    assert scenario.pushes[0].time_s == task.PUSH_TIME_S
    assert scenario.config.horizon == 20
    assert basis.family == "haar" and dict(basis.haar_keep)["x"] == 8


def test_a_run_over_its_time_limit_is_a_timeout_row_with_what_it_logged():
    row = task.execute({"scenario": "forward", "model": "full"}, timeout_s=0.5)
    assert row["end"] == "timeout" and "limit" in row["error"]
    assert row["run_wall_s"] < 1.5
    # interrupted inside the loop it keeps its summary; before it (loading), it has none
    assert row["summary"] is None or 0.0 < row["summary"]["sim_time_s"] < 6.0


def test_an_unfinished_last_line_is_dropped_on_resume(tmp_path):
    sweep = sweep_of(LIPM_4)
    path = tmp_path / "r.csv"
    results = ResultsFile(path, sweep)
    results.append(task.execute(sweep.runs[0]), sweep.runs[0], 0)
    results.close()
    with path.open("a") as file:
        file.write("abc,1,forward,0.5,comp")  # killed mid-row
    again = ResultsFile(path, sweep)
    assert again.finished_keys() == {run_key(sweep.runs[0])}


def test_four_runs_on_two_local_workers_each_a_row(local_ray, tmp_path):
    sweep = sweep_of(LIPM_4)
    results = ResultsFile(tmp_path / "four.csv", sweep)
    outcome = run_sweep(sweep, results, workers=2, log=lambda line: None)
    rows = results.rows()
    assert outcome.ran == 4 and outcome.workers == 2
    assert sorted(r["key"] for r in rows) == sorted(run_key(r) for r in sweep.runs)
    assert all(r["end"] == "completed" and r["summary"]["model"] == "lipm" for r in rows)
    assert {r["basis.laguerre_a"] for r in rows} == {0.2, 0.5}
    md, png = report.write(sweep, rows, results.path)
    assert "4 of 4 runs have a row: 4 completed" in md.read_text() and png.stat().st_size > 0


def test_a_failing_run_is_a_row_with_its_error_and_resume_runs_only_what_is_missing(
    local_ray, tmp_path
):
    data = {**LIPM_4, "grid": {"scenario": ["forward"], "basis.laguerre_a": [0.3, 1.5]}}
    path = tmp_path / "fail.csv"
    first = run_sweep(sweep_of(data), ResultsFile(path, sweep_of(data)), log=lambda line: None)
    assert (first.ran, first.failed) == (2, 1)
    # the grid grows by two runs: only those two run
    data["grid"]["scenario"] = ["forward", "sidewalk"]
    sweep = sweep_of(data)
    lines = []
    second = run_sweep(sweep, ResultsFile(path, sweep), log=lines.append)
    assert (second.skipped, second.ran) == (2, 2)
    assert "resuming: 2 of 4" in lines[0]
    rows = ResultsFile(path, sweep).rows()
    assert sorted(r["key"] for r in rows) == sorted(run_key(r) for r in sweep.runs)
    failed = [r for r in rows if r["basis.laguerre_a"] == 1.5]
    assert len(failed) == 2 and all(r["end"] == "error" for r in failed)
    assert all("Laguerre pole a must be in [0, 1)" in r["error"] for r in failed)
    assert all(r["end"] == "completed" for r in rows if r["basis.laguerre_a"] == 0.3)
    third = run_sweep(sweep, ResultsFile(path, sweep), log=lambda line: None)
    assert third.ran == 0 and third.skipped == 4


def test_without_ray_the_command_says_how_to_install_it(monkeypatch, tmp_path, capsys):
    from sim.cli.main import main

    path = tmp_path / "s.toml"
    path.write_text('[fixed]\nscenario = "forward"\nmodel = "lipm"\n')
    monkeypatch.setitem(sys.modules, "ray", None)
    assert main(["sweep", str(path), "--results", str(tmp_path / "r.csv")]) == 2
    assert 'pip install -e ".[sweep]"' in capsys.readouterr().err
    assert not (tmp_path / "r.csv").exists()


def test_the_report_plots_against_a_named_field_and_marks_failed_runs(tmp_path):
    sweep = sweep_of({**LIPM_4, "plot": {"x": "scenario", "y": ["sim_time_s"]}})
    rows = [
        {"key": run_key(run), **run, "end": "completed" if i else "error", "error": "a | b"}
        for i, run in enumerate(sweep.runs)
    ]
    for row in rows:
        row["sim_time_s"] = 6.0 if row["end"] == "completed" else None
    assert report.plot(sweep, rows, tmp_path / "p.png").stat().st_size > 0
    text = report.markdown(sweep, rows)
    assert "3 completed" in text and "1 error" in text and "error (a / b)" in text


def test_the_benchs_runs_as_sweep_tasks_pool_what_they_pool_run_here(local_ray):
    from sim.bench.cases import Case
    from sim.bench.measure import bench_task, measure
    from sim.sweep.runner import run_specs

    cases = [Case("1", "forward", b, ("x",), duration_s=1.0) for b in ("pulse", "laguerre")]
    order = []

    def on_ray(specs):
        order.extend(s["bench_case"]["family"] for s in specs)
        return run_specs(specs, workers=2, task=bench_task)

    here = measure(cases, repeats=2)
    swept = measure(cases, repeats=2, run_batch=on_ray)
    assert order == ["pulse", "laguerre", "laguerre", "pulse"]  # the same rotation
    for case in cases:
        a, b = here[case], swept[case]
        assert b.repeats == 2 and b.first is not None
        for name in ("iterations", "feasible", "qp_variables", "velocity_error_pct", "fell"):
            assert getattr(a, name) == getattr(b, name), name
        assert (a.first.trajectory["com"] == b.first.trajectory["com"]).all()
