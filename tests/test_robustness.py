"""What goes wrong: interrupted and failing runs, pushes, model errors, noise, infeasible QPs."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.cli.run import RunOptions, execute
from sim.controller.config import ControlConfig
from sim.controller.ik import WholeBodyIk
from sim.planner.basis_choice import BasisChoice
from sim.planner.qp import DenseQpSolver
from sim.runs.full import simulate_full
from sim.runs.results import summarise
from sim.world.perturbations import ModelErrors, Push, perturb_model
from sim.world.physics import Physics

RERUN = Path(sys.executable).parent / "rerun"
PULSE = BasisChoice("pulse")


def short(name="forward", duration_s=2.0, **changes):
    return dataclasses.replace(scenarios.load(name), duration_s=duration_s, **changes)


def sim_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sim", *args], capture_output=True, text=True, timeout=300
    )


def verify(path: Path) -> None:
    if not RERUN.exists():
        pytest.skip("no rerun executable beside the interpreter")
    done = subprocess.run([str(RERUN), "rrd", "verify", str(path)], capture_output=True, timeout=60)
    assert done.returncode == 0, done.stderr


def test_an_interrupted_run_keeps_a_valid_recording_and_says_how_it_ended(tmp_path, monkeypatch):
    step = Physics.step
    calls = {"n": 0}

    def interrupt_at_one_second(self, q_joints=None):
        calls["n"] += 1
        if calls["n"] > 1000:
            raise KeyboardInterrupt
        step(self, q_joints)

    monkeypatch.setattr(Physics, "step", interrupt_at_one_second)
    options = RunOptions(
        "forward",
        PULSE,
        out=tmp_path / "r.rrd",
        summary=tmp_path / "s.json",
        trajectory=tmp_path / "t.npz",
    )
    result, summary = execute(options)
    assert result.end == "interrupted" and summary["end"] == "interrupted"
    assert json.loads((tmp_path / "s.json").read_text())["sim_time_s"] == pytest.approx(1.0)
    assert np.load(tmp_path / "t.npz")["t"].shape == (1000,)
    verify(tmp_path / "r.rrd")


def test_an_exception_inside_the_loop_is_reported_and_the_data_kept(monkeypatch):
    solve = WholeBodyIk.solve
    calls = {"n": 0}

    solve_flat = WholeBodyIk.solve_flat

    def explode_after_500_ticks():
        calls["n"] += 1
        if calls["n"] > 500:
            raise RuntimeError("IK exploded")

    def fail_after_500_ticks(self, targets):
        explode_after_500_ticks()
        return solve(self, targets)

    def flat_fail_after_500_ticks(self, *args, **kwargs):  # the C++ tick's entry
        explode_after_500_ticks()
        return solve_flat(self, *args, **kwargs)

    monkeypatch.setattr(WholeBodyIk, "solve", fail_after_500_ticks)
    monkeypatch.setattr(WholeBodyIk, "solve_flat", flat_fail_after_500_ticks)
    result = simulate_full(short(duration_s=1.0), PULSE.build(16))
    assert result.end == "error: RuntimeError: IK exploded"
    assert result.trajectory["t"].shape == (500,)


def test_an_injected_infeasible_qp_is_counted_and_walking_goes_on(monkeypatch):
    solve = DenseQpSolver.solve
    calls = {"n": 0}

    def fail_one(self, *args, **kwargs):
        calls["n"] += 1
        result = solve(self, *args, **kwargs)
        if calls["n"] == 12:
            result.solved = False
        return result

    monkeypatch.setattr(DenseQpSolver, "solve", fail_one)
    result = simulate_full(short(duration_s=2.5), PULSE.build(16))
    summary = summarise(result)
    assert summary["mpc"]["infeasible"] == 1
    assert not result.fell and result.end == "completed"


def test_a_lateral_push_at_mid_single_support_is_survived_and_a_big_one_is_not():
    push = Push(time_s=2.75, duration_s=0.1, force_n=(0.0, 100.0, 0.0))
    survived = simulate_full(short(duration_s=4.5, pushes=(push,)), PULSE.build(16))
    assert survived.end == "completed"
    peak = np.abs(survived.trajectory["push_force"][:, 1]).max()
    assert peak == pytest.approx(100.0)
    big = dataclasses.replace(push, force_n=(0.0, 1500.0, 0.0))
    fell = simulate_full(short(duration_s=4.5, pushes=(big,)), PULSE.build(16))
    assert fell.fell and 2.75 < summarise(fell)["fell_at_s"] < 4.5


def test_model_errors_change_the_simulated_robot_only():
    physics = Physics()
    mass = physics.model.body_mass.sum()
    perturb_model(physics.model, ModelErrors(torso_mass_scale=1.1, friction=0.5))
    assert physics.model.body_mass.sum() > mass + 1.0
    assert physics.model.geom_friction[physics.model.geom("floor").id, 0] == 0.5
    assert physics.robot.mass_kg == pytest.approx(mass, abs=1e-3)  # the controller's model


def test_a_noisy_run_repeats_with_its_seed_and_not_with_another(tmp_path):
    """Same seed, same run, bit for bit, in two processes; another seed, another run.

    Two processes lay out their heaps differently; proxsuite's AVX builds then rounded
    the same QP differently and runs drifted apart by 1e-14 m (sim.proxsuite_build).
    """
    scenario = tmp_path / "noisy.toml"
    scenario.write_text(
        "duration_s = 1.5\n[[command]]\nstart_s = 0.0\nend_s = 1.5\nvelocity = [0.2, 0.0, 0.0]\n"
        "[model]\nimu_noise_rad = 0.002\nforce_noise_n = 5.0\n"
    )

    def run(seed: int, name: str) -> dict:
        out = tmp_path / f"{name}.npz"
        done = sim_cli(
            "run", str(scenario), "--no-record", "--seed", str(seed), "--trajectory", str(out)
        )
        assert done.returncode == 0, done.stderr
        return dict(np.load(out))

    a, b, c = run(1, "a"), run(1, "b"), run(2, "c")
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    assert np.max(np.abs(a["com"] - c["com"])) > 1e-6


def test_the_cli_exits_1_and_says_so_when_the_robot_falls(tmp_path):
    scenario = tmp_path / "shove.toml"
    scenario.write_text(
        scenarios.library_path("forward").read_text()
        + "\n[[push]]\ntime_s = 1.0\nduration_s = 0.2\nforce_n = [0.0, 1500.0, 0.0]\n"
    )
    out, summary_path = tmp_path / "f.rrd", tmp_path / "s.json"
    done = sim_cli("run", str(scenario), "--out", str(out), "--summary", str(summary_path))
    assert done.returncode == 1, done.stdout + done.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["fell"] is True and summary["end"] == "fell"
    verify(tmp_path / "f.rrd")


def test_moving_the_swing_foot_with_the_dcm_error_survives_a_push_the_stabiliser_cannot():
    """300 N for 0.1 s to the right at mid single support (on the left foot).

    Bisection (python -m sim.bench.robustness): the stabiliser alone fell from 262 N on, with
    the step adjustment the robot survived every force tried from 200 N to 362 N but 375 N.
    """
    push = Push(time_s=2.75, duration_s=0.1, force_n=(0.0, -300.0, 0.0))
    scenario = short(duration_s=6.0, pushes=(push,))
    alone = dataclasses.replace(scenario, control=ControlConfig(step_dcm_gain=0.0))
    assert simulate_full(alone, PULSE.build(16)).fell
    adjusted = simulate_full(scenario, PULSE.build(16))  # the default: step adjustment on
    assert adjusted.end == "completed"
    assert adjusted.extra["step_adjustments"] > 0


def test_a_robustness_run_spec_builds_the_scenario_robustness_walks():
    from sim.bench import robustness
    from sim.sweep.task import build

    for controller, (_, control) in robustness.CONTROLLERS.items():
        for errors in robustness.MODEL_ERRORS.values():
            spec = robustness.walk_spec((0.0, -250.0, 0.0), controller, errors)
            expected = dataclasses.replace(
                scenarios.load("forward"),
                pushes=(Push(2.75, 0.1, (0.0, -250.0, 0.0)),),
                model_errors=errors,
                control=control,
            )
            assert build(spec)[0] == expected, (controller, errors)
    assert "push.force_n" not in robustness.walk_spec((0.0, 0.0, 0.0), "stabiliser", ModelErrors())


def test_a_bisection_through_ray_on_two_workers_gives_the_rows_run_in_process():
    ray = pytest.importorskip("ray")
    from sim.bench import robustness
    from sim.sweep.runner import run_specs

    pairs = [("right", "stabiliser")]
    settings = {"iterations": 2, "high_n": 800.0, "duration_s": 3.5}
    in_process = robustness.bisect(pairs, **settings)
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    try:
        through_ray = robustness.bisect(
            pairs, run=lambda specs: run_specs(specs, workers=2), **settings
        )
    finally:
        ray.shutdown()
    assert through_ray == in_process
    assert in_process[0]["survived_n"] in (0.0, 200.0, 400.0, 600.0)
    assert len(in_process[0]["weaker_checked_n"]) == (3 if in_process[0]["survived_n"] else 0)
