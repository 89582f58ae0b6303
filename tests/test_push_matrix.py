"""The standard push matrix: its cells' runs, a tiny bisection on the sweep engine, resuming."""

import json
import math

import pytest

from sim.bench import push_matrix as matrix
from sim.bench.robustness import sequential
from sim.sweep.task import build

MASS_KG = 90.27


def test_a_cell_is_a_0_05_s_push_of_its_velocity_change_in_the_stance_foot_frame():
    gait = build(matrix.cell_spec(matrix.TIMINGS[1], "outward", 0.5, MASS_KG))[0].config.timing
    single_start = gait.initial_double_support_s + 2 * gait.step_s  # the third step, left stance
    for timing, start in [
        ("20 % single support", single_start + 0.2 * gait.single_support_s),
        ("45 % single support", single_start + 0.45 * gait.single_support_s),
        ("70 % single support", single_start + 0.7 * gait.single_support_s),
        ("double support", single_start - gait.double_support_s + 0.025),
    ]:
        scenario, _ = build(matrix.cell_spec(timing, "outward", 0.5, MASS_KG))
        (push,) = scenario.pushes
        assert push.time_s == pytest.approx(start) and push.duration_s == 0.05
        assert push.impulse_n_s / MASS_KG == pytest.approx(0.5)
        assert push.force_n[1] < 0 and push.force_n[0] == 0.0  # away from the left foot
        assert scenario.name == "forward" and scenario.duration_s >= start + 2.0
        assert scenario.duration_s > scenario.walking_until_s  # past the command's end
    scenario, _ = build(matrix.cell_spec("standing", "forward-inward", 0.4, MASS_KG))
    (push,) = scenario.pushes
    assert scenario.name == "stand" and scenario.walking_until_s == 0.0
    fx, fy, _ = push.force_n
    assert fx > 0 and fy > 0 and fx == pytest.approx(fy)
    assert math.hypot(fx, fy) * 0.05 / MASS_KG == pytest.approx(0.4)


def test_a_variant_is_the_scenario_control_and_model_tables():
    variant = matrix.Variant(
        control=(("step_dcm_gain", 0.0),), model=tuple(matrix.NOISE.items()), label="x"
    )
    scenario, _ = build(matrix.cell_spec("standing", "inward", 0.1, MASS_KG, variant))
    assert scenario.control.step_dcm_gain == 0.0
    assert scenario.model_errors.imu_noise_rad == 0.002
    assert scenario.model_errors.sensing_delay_ms == 2


def test_a_tiny_matrix_on_the_sweep_engine_resumes_from_its_results_file(tmp_path):
    """One standing cell, one bisection round and one weaker check, runs cut short."""
    cells = [("standing", "forward")]
    settings = {"iterations": 1, "high_m_s": 0.2, "weaker_shares": (0.5,), "after_push_s": 0.3}
    runs = matrix.CachedRuns(sequential, tmp_path / "m.csv")
    rows = matrix.measure(cells, MASS_KG, runs, **settings)
    runs.close()
    (row,) = rows
    # 0.1 m/s, a push the feet hold standing, survived; then its half
    assert row["survived_dv_m_s"] == pytest.approx(0.1) and row["failed_dv_m_s"] == 0.2
    assert row["weaker_checked_dv_m_s"] == [0.05] and row["weaker_fell_dv_m_s"] == []
    assert runs.ran == 2

    def must_not_run(specs, on_row=None):
        raise AssertionError(f"ran {len(specs)} runs the results file holds")

    again = matrix.CachedRuns(must_not_run, tmp_path / "m.csv")
    assert matrix.measure(cells, MASS_KG, again, **settings) == rows
    assert again.ran == 0


def test_the_heat_map_draws_every_cell_of_two_matrices_side_by_side(tmp_path):
    pytest.importorskip("matplotlib")
    from sim.bench.matrix_plot import draw, grid

    rows = [
        {
            "timing": t,
            "direction": d,
            "survived_dv_m_s": 0.1 * i,
            "failed_dv_m_s": 0.1 * i + 0.1,
            "weaker_fell_dv_m_s": [],
        }
        for i, (t, d) in enumerate([("standing", "inward"), ("double support", "forward")])
    ]
    timings, directions, values = grid(rows)
    assert timings == ["double support", "standing"] and directions == ["forward", "inward"]
    assert values[1, 1] == 0.0 and values[0, 0] == pytest.approx(0.1)
    assert math.isnan(values[0, 1])  # a cell not measured
    out = draw([("today", rows, 1.2), ("new", rows, 1.2)], tmp_path / "m.png")
    assert out.stat().st_size > 1000


def test_the_heat_map_takes_one_label_per_matrix_file(tmp_path):
    pytest.importorskip("matplotlib")
    from sim.bench.matrix_plot import main

    cells = [{"timing": "standing", "direction": "inward", "survived_dv_m_s": 0.3,
              "failed_dv_m_s": 0.375, "weaker_fell_dv_m_s": []}]  # fmt: skip
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"label": "default controller", "cells": cells, "high_m_s": 1.2}))
    out = tmp_path / "m.png"
    assert main([str(path), str(path), "--out", str(out), "--label", "old", "--label", "new"]) == 0
    assert out.stat().st_size > 1000
    with pytest.raises(SystemExit) as refused:  # two files, one label: which panel is it?
        main([str(path), str(path), "--out", str(out), "--label", "old"])
    assert refused.value.code == 2
