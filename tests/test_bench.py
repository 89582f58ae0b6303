"""`python -m sim bench`: the structure of its rows and outputs (not its timings)."""

import dataclasses
import json

import pytest

from sim.bench import tables as bench
from sim.bench.cases import BASES, QUICK_HORIZONS, TABLES, Case
from sim.bench.measure import Pool, measure, run_case
from sim.bench.report import table_markdown
from sim.bench.rows import build_rows
from sim.cli.main import main as cli
from sim.errors import BadInput
from sim.runs.lipm import WALL_LIMIT_END

DESIGN_KEYS = {
    "scenario",
    "controller",
    "basis",
    "inputs",
    "error_pct",
    "solve_ms_median",
    "time_saving_pct",
}
SCALING_KEYS = {"scenario", "horizon", "basis", "inputs", "solve_ms_median", "cycle_ms_median"}


#: the quick bench abandons a scaling run after 3 s; on a loaded machine one could, and
#: its row would have no times to check. The tests give it all the time it needs (the
#: time limit itself is tested with a limit of 0 s below).
GENEROUS_TIMEOUT_S = 300.0


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(bench, "QUICK_TIMEOUT_S", GENEROUS_TIMEOUT_S)
        code = bench.main(
            model="lipm", json_path=out / "bench.json", markdown_path=out / "bench.md", quick=True
        )
    rows = json.loads((out / "bench.json").read_text())
    return code, rows, out


def _rows(rows, table, controller="position"):
    return {r["basis"]: r for r in rows if r["table"] == table and r["controller"] == controller}


def test_quick_run_succeeds_and_writes_markdown(quick):
    code, _, out = quick
    assert code == 0
    text = (out / "bench.md").read_text()
    for table in TABLES:
        assert f"### Table {table}" in text
    assert "### Scaling" in text


def test_every_table_has_a_row_per_basis(quick):
    _, rows, _ = quick
    for table in TABLES:
        assert set(_rows(rows, table)) == set(BASES), table
    assert set(_rows(rows, "4", "orientation")) == set(BASES)
    scaling = [r for r in rows if r["table"] == "scaling"]
    assert {(r["horizon"], r["basis"]) for r in scaling} == {
        (n, b) for n in QUICK_HORIZONS for b in BASES
    }


def test_table_1_input_dimensions_are_the_papers(quick):
    _, rows, _ = quick
    table = _rows(rows, "1")
    assert {b: r["inputs"] for b, r in table.items()} == {"pulse": 16, "haar": 13, "laguerre": 10}
    assert {b: r["inputs"] for b, r in _rows(rows, "4", "orientation").items()} == {
        "pulse": 16,
        "haar": 14,
        "laguerre": 10,
    }


def test_rows_have_the_design_keys(quick):
    _, rows, _ = quick
    for row in rows:
        assert DESIGN_KEYS <= set(row), row
        assert row["controller"] in ("position", "orientation")
        if row["table"] == "scaling":
            assert SCALING_KEYS <= set(row)
            assert row["scenario"] == "scaling"
    json.dumps(rows)  # plain JSON types only


def test_time_saving_is_computed_from_the_measured_medians(quick):
    _, rows, _ = quick
    groups = {}
    for row in rows:
        groups.setdefault((row["table"], row["controller"], row.get("horizon")), {})[
            row["basis"]
        ] = row
    for group in groups.values():
        pulse = group["pulse"]
        assert pulse["time_saving_pct"] is None
        for basis in ("haar", "laguerre"):
            row = group[basis]
            expected = (
                (row["solve_ms_median"] - pulse["solve_ms_median"]) / pulse["solve_ms_median"] * 100
            )
            assert row["time_saving_pct"] == pytest.approx(expected, rel=1e-9, abs=1e-9)
            expected = (
                (row["cycle_ms_median"] - pulse["cycle_ms_median"]) / pulse["cycle_ms_median"] * 100
            )
            assert row["cycle_saving_pct"] == pytest.approx(expected, rel=1e-9, abs=1e-9)


def test_solve_statistics_are_consistent(quick):
    _, rows, _ = quick
    for row in rows:
        assert not row["status"].startswith("timed out"), row
        assert row["repeats"] == 1 and row["solves"] == 60, row  # 6 s at 10 Hz
        assert 0 <= row["infeasible"] <= row["solves"]
        assert (row["status"] == "feasible") == (row["infeasible"] == 0)
        assert 0 < row["solve_ms_median"] <= row["solve_ms_p90"]
        assert row["cycle_ms_median"] > 0
    for row in _rows(rows, "4", "orientation").values():
        assert 0 <= row["closed_form_solves"] <= row["solves"]
        assert row["resolve_max_coefficient_gap"] < 1e-2


def test_plots_are_written_next_to_the_markdown(quick):
    pytest.importorskip("matplotlib")
    _, _, out = quick
    for name in ("solve_times.png", "scaling.png", *(f"trajectories_table{t}.png" for t in TABLES)):
        assert (out / name).stat().st_size > 0, name


def test_an_infeasible_case_keeps_its_row():
    case = Case("2", "forward", "laguerre", ("x", "y"))
    failed = Pool(case, repeats=1, solve_ms=[1.0, 2.0], cycle_ms=[2.0, 3.0], iterations=[200, 200])
    failed.feasible = [False, False]
    failed.qp_variables = [22, 22]
    failed.summary = {
        "velocity_error_pct": [-100.0, None, None],
        "velocity_error_pct_whole": [None] * 3,
    }
    pulse = Pool(
        Case("2", "forward", "pulse", ("x", "y")), repeats=1, solve_ms=[1.0], cycle_ms=[2.0]
    )
    pulse.iterations, pulse.feasible, pulse.qp_variables = [3], [True], [34]
    pulse.summary = failed.summary
    rows = build_rows([pulse, failed])
    row = _rows(rows, "2")["laguerre"]
    assert row["infeasible"] == 2 and row["status"].startswith("infeasible")
    assert row["time_saving_pct"] == pytest.approx(50.0)


def test_repeats_alternate_the_bases():
    lines = []
    cases = [Case("1", "forward", b, ("x",)) for b in BASES]
    pools = measure(cases, repeats=2, keep_trajectories=False, progress=lines.append)
    order = [line.split()[4] for line in lines]
    assert order == ["pulse", "haar", "laguerre", "haar", "laguerre", "pulse"]
    for pool in pools.values():
        assert pool.repeats == 2 and len(pool.solve_ms) == len(pool.cycle_ms) > 0
        assert len(pool.wall_s) == 2


def test_an_unknown_model_is_bad_input():
    with pytest.raises(BadInput, match="unknown model"):
        bench.main(model="pendulum")
    assert cli(["bench", "--model", "pendulum"]) == 2


def test_a_total_budget_stops_the_repeats_for_every_case_alike():
    lines = []
    cases = [Case("1", "forward", b, ("x",), duration_s=2.0) for b in BASES]
    pools = measure(cases, repeats=3, total_budget_s=0.0, progress=lines.append)
    assert [p.repeats for p in pools.values()] == [1, 1, 1]
    assert lines[-1].startswith("stopping after 1 of 3 repeats")


@pytest.fixture(scope="module")
def quick_full(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench_full")
    code = bench.main(
        model="full",
        json_path=out / "bench.json",
        markdown_path=out / "bench.md",
        quick=True,
        workers=1,  # in this process; tests/test_sweep.py runs the bench's tasks on Ray
    )
    rows = json.loads((out / "bench.json").read_text())
    return code, rows, out


def test_full_quick_run_has_table_4_with_the_robots_columns(quick_full):
    code, rows, out = quick_full
    assert code == 0
    text = (out / "bench.md").read_text()
    assert "### Table 4" in text and "### Table 1" not in text
    for column in ("fell", "realtime ×", "IK tick µs", "worst ZMP margin mm", "max tilt °"):
        assert column in text
    assert "horizon scaling is a property of the QP" in text
    assert set(_rows(rows, "4")) == set(_rows(rows, "4", "orientation")) == set(BASES)
    assert {b: r["inputs"] for b, r in _rows(rows, "4", "orientation").items()} == {
        "pulse": 16,
        "haar": 14,
        "laguerre": 10,
    }


def test_full_rows_report_the_robot(quick_full):
    _, rows, _ = quick_full
    for row in rows:
        assert DESIGN_KEYS <= set(row) and row["model"] == "full"
        assert row["fell"] is False and row["fell_at_s"] is None and row["falls"] == 0
        assert row["repeats"] == 1  # quick: one run (see the next test for two)
        assert row["solves"] == 20 and row["infeasible"] == 0  # 2 s at 10 Hz
        assert row["realtime_factor_median"] > 0 and row["ik_tick_us_median"] > 0
        assert row["worst_zmp_margin_mm"] > 0  # the measured ZMP stayed inside the soles
        assert 0 <= row["max_stance_slip_mm"] < 20 and 0 <= row["max_tilt_deg"] < 10
    for row in _rows(rows, "4", "orientation").values():
        assert row["resolve_max_coefficient_gap"] < 1e-2  # the replayed yaw QPs are the loop's


def test_two_full_runs_of_a_case_agree():
    case = Case("1", "forward", "pulse", ("x",), model="full", duration_s=2.0)
    pools = measure([case], repeats=2, progress=None)
    (pool,) = pools.values()
    assert pool.repeats == 2 and pool.fell == [False, False]
    first, second = pool.velocity_error_pct
    assert first[0] is not None and first[0] == pytest.approx(second[0], abs=1e-6)
    (row,) = build_rows([pool])
    assert row["repeats"] == 2 and row["solves"] == 40
    assert row["runs_agree"] and row["error_spread_pct"] < 0.05


def test_runs_that_differ_do_not_agree():
    def pool(errors: list) -> Pool:
        summary = {"velocity_error_pct": errors[0], "velocity_error_pct_whole": [None] * 3}
        p = Pool(Case("1", "forward", "pulse", ("x",), model="full"), repeats=len(errors))
        p.solve_ms, p.cycle_ms, p.iterations = [1.0], [2.0], [3]
        p.feasible, p.qp_variables, p.summary = [True], [29], summary
        p.fell, p.velocity_error_pct = [False] * len(errors), errors
        return p

    (row,) = build_rows([pool([[-2.0, None, None], [-2.1, None, None]])])
    assert row["error_spread_pct"] == pytest.approx(0.1) and not row["runs_agree"]
    (row,) = build_rows([pool([[-2.0, None, None], [-2.01, None, None]])])
    assert row["error_spread_pct"] == pytest.approx(0.01) and row["runs_agree"]
    (row,) = build_rows([pool([[-2.0, None, None], [None, None, None]])])  # one lost its error
    assert row["error_spread_pct"] == float("inf") and not row["runs_agree"]


def test_full_plots_are_prefixed(quick_full):
    pytest.importorskip("matplotlib")
    _, _, out = quick_full
    for name in ("full_solve_times.png", "full_trajectories_table4.png"):
        assert (out / name).stat().st_size > 0, name


def test_a_fall_is_reported_with_its_time():
    case = Case("1", "forward", "haar", ("x",), model="full")
    summary = {
        "velocity_error_pct": [-60.0, None, None],
        "velocity_error_pct_whole": [None] * 3,
        "fell": True,
        "sim_time_s": 3.2,
        "worst_zmp_margin_m": -0.01,
        "max_stance_slip_m": 0.05,
        "max_tilt_deg": 40.0,
    }
    pool = Pool(case, repeats=2, solve_ms=[1.0], cycle_ms=[2.0], iterations=[3])
    pool.feasible, pool.qp_variables, pool.summary = [True], [29], summary
    pool.fell, pool.realtime_factor, pool.ik_tick_us = [True, True], [2.0, 2.2], [80.0, 90.0]
    pool.velocity_error_pct = [summary["velocity_error_pct"]] * 2
    (row,) = build_rows([pool])
    assert row["fell"] and row["fell_at_s"] == 3.2 and row["falls"] == 2
    assert row["worst_zmp_margin_mm"] == pytest.approx(-10.0)
    assert row["realtime_factor_median"] == pytest.approx(2.1)
    assert "**yes, at 3.20 s**" in table_markdown("1", [row])


def test_a_run_over_its_time_limit_is_abandoned_and_reported():
    case = Case("scaling", "forward", "pulse", ("x", "y"), horizon=32)
    result = run_case(case, wall_limit_s=0.0)  # over it before the first solve ends
    assert result.end == WALL_LIMIT_END and len(result.plans) <= 1
    assert len(result.trajectory["t"]) == 100 * len(result.plans)
    haar = dataclasses.replace(case, family="haar")
    lines = []
    pools = measure([case, haar], repeats=2, timeout_s=0.0, progress=lines.append)
    assert all(pool.timed_out and pool.repeats == 0 for pool in pools.values())
    assert sum("skipped, timed out before" in line for line in lines) == 2  # not run again
    rows = {row["basis"]: row for row in build_rows(list(pools.values()))}
    for row in rows.values():
        assert row["status"].startswith("timed out") and row["solves"] == 0
        assert row["solve_ms_median"] is None and row["time_saving_pct"] is None
