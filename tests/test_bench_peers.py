"""`python -m sim bench-peers` and `bench-accuracy`: their rows and problems (not timings)."""

import dataclasses

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.bench import accuracy, peers
from sim.bench.cases import Case
from sim.bench.placo_peer import PLACO_FRAMES, placo_urdf
from sim.planner.basis_choice import BasisChoice
from sim.runs.lipm import simulate_lipm


@pytest.fixture(scope="module")
def short_run():
    scenario = dataclasses.replace(scenarios.load("forward").with_horizon(16), duration_s=2.0)
    return simulate_lipm(scenario, BasisChoice("pulse").build(16), "pulse")


def test_single_axis_problems_stand_on_the_plans_footholds(short_run):
    problems = peers.single_axis_problems(short_run)
    assert len(problems) == len(short_run.plans)
    for plan, (x_init, centres, command) in zip(short_run.plans, problems, strict=True):
        assert np.array_equal(x_init, plan.start_com[:, 0])
        assert centres.shape == command.shape == (16,)
        # every CoP box centre lies between the rearmost and the foremost foothold
        xs = plan.footholds[:, 0]
        assert np.all(centres >= xs.min() - 1e-12) and np.all(centres <= xs.max() + 1e-12)
        v_x = short_run.scenario.velocity_at(plan.k * short_run.scenario.config.period_s)[0]
        assert np.all(command == v_x)  # held over the horizon, as the walker holds it


def test_qpmpc_plans_keep_the_cop_in_its_boxes(short_run):
    pytest.importorskip("qpmpc")
    config = short_run.scenario.config
    peer = peers.QpmpcPeer(config.period_s, config.com_height_m)
    for problem in peers.single_axis_problems(short_run)[:5]:
        _, solved = peer.solve_mpc(*problem)
        assert solved
        _, solved = peer.solve_updated(*problem)
        assert solved


def test_a_missing_peer_is_a_skipped_row_in_the_table():
    rows = [
        {"peer": "ours", "problem": "p", "cycle_ms": {"median": 0.1, "p90": 0.2}},
        {"peer": "placo", "skipped": "no --placo-python given"},
    ]
    rows[0]["ratio_to_ours"] = 1.0
    text = peers.markdown(rows)
    assert "| ours | p | 0.100 | 0.200 | 1.0 |" in text
    assert "skipped: no --placo-python given" in text


def test_placo_urdf_adds_placos_frames_and_drops_the_meshes():
    text = "<robot><link name='a'><visual>v</visual><collision>c</collision></link></robot>"
    out = placo_urdf(text)
    for name, parent in PLACO_FRAMES:
        assert f'<link name="{name}"/>' in out and f'<parent link="{parent}"/>' in out
    assert "<visual>" not in out and "<collision>" not in out


def test_weight_sets_change_only_their_fields():
    scenario = scenarios.load("forward")
    changed = accuracy.with_weights(scenario, accuracy.WEIGHT_SETS["cop1"])
    assert changed.config.weights.cop == 1.0
    assert dataclasses.replace(changed.config.weights, cop=scenario.config.weights.cop) == (
        scenario.config.weights
    )
    assert changed.config.horizon == scenario.config.horizon


def test_weights_reach_the_generator():
    case = dataclasses.replace(Case("1", "forward", "pulse", ("x",)), duration_s=None)
    scenario = accuracy.with_weights(scenarios.load("forward"), {"cop": 1.0})
    short = dataclasses.replace(scenario, duration_s=1.0)
    result = simulate_lipm(short, case.choice().build(16), "pulse")
    assert result.scenario.config.weights.cop == 1.0


def test_spread_is_the_range_of_the_bases_errors():
    rows = [
        {
            "weights": "w",
            "table": "1",
            "scenario": "forward",
            "basis": b,
            "velocity_error_pct": e,
            "infeasible": i,
            "fell": False,
        }
        for b, e, i in (("pulse", 1.0, 0), ("haar", 1.4, 1), ("laguerre", 0.7, 2))
    ]
    (summary,) = accuracy.spreads(rows)
    assert summary["spread_points"] == pytest.approx(0.7)
    assert summary["infeasible"] == 3 and summary["fell"] == []
    assert "| w | 1 | forward | +1.00 | +1.40 | +0.70 | 0.70 | 3 | none | — |" in (
        accuracy.markdown([summary])
    )
