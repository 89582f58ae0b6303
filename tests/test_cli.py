import io
import json
import subprocess
import sys

import numpy as np
import pytest

from sim.controller.ik.native import resolve_backend as resolve_ik_backend


def sim(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "sim", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def test_lipm_run_writes_the_summary_and_trajectory_of_design_md(tmp_path):
    summary_path, traj_path = tmp_path / "s.json", tmp_path / "t.npz"
    done = sim(
        "run",
        "forward",
        "--model",
        "lipm",
        "--no-record",
        "--summary",
        str(summary_path),
        "--trajectory",
        str(traj_path),
    )
    assert done.returncode == 0, done.stderr
    assert "velocity error" in done.stdout
    summary = json.loads(summary_path.read_text())
    for key in (
        "scenario",
        "basis",
        "model",
        "fell",
        "sim_time_s",
        "wall_time_s",
        "realtime_factor",
        "velocity_ref",
        "velocity_mean",
        "velocity_error_pct",
        "velocity_error_pct_whole",
        "mpc",
        "ik",
    ):
        assert key in summary
    assert summary["mpc"]["solves"] == 60 and summary["fell"] is False
    assert set(summary["mpc"]["solve_ms"]) == {"median", "p90", "max"}
    traj = np.load(traj_path)
    n = traj["t"].shape[0]
    assert traj["com"].shape == (n, 3) and traj["zmp"].shape == (n, 2)
    assert traj["zmp_ref"].shape == (n, 2) and traj["contact"].shape == (n, 2)
    assert traj["footsteps"].shape[1] == 4


@pytest.mark.parametrize(
    "args, message",
    [
        (("run", "moonwalk"), "unknown scenario"),
        (("run", "forward", "--basis", "foo"), "--basis"),
        (("run", "forward", "--basis", "laguerre", "--laguerre-a", "1.2"), "pole"),
        (("run", "forward", "--basis", "laguerre", "--laguerre-n", "40"), "Laguerre N"),
        (("run", "forward", "--basis-axes", "z"), "basis-axes"),
        (("run", "forward", "--model", "quantum"), "unknown model"),
        (("run", "forward", "--horizon", "200"), "--horizon"),
        (("run", "forward", "--horizon", "4"), "--horizon"),
        (("run", "forward", "--horizon", "8", "--basis", "laguerre"), "Laguerre N"),
        (("run", "forward", "--spawn"), "--spawn"),
        (("run", "forward", "--spawn", "--connect", "9876"), "--spawn"),
        (("run", "forward", "--connect", "nowhere"), "--connect"),
        (("run", "forward", "--connect", "9876", "--live-batch-ms", "0"), "--live-batch-ms"),
        (("run", "forward", "--summary", "/proc/forbidden/s.json"), "cannot write"),
        (("run", "forward", "--out", "/proc/forbidden/r.rrd"), "cannot write"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_traceback(args, message):
    # --no-record keeps the runs that would start from writing a recording; not with --out
    done = sim(*args) if "--out" in args else sim(*args, "--no-record")
    assert done.returncode == 2, (done.stdout, done.stderr)
    assert message in done.stderr
    assert "Traceback" not in done.stderr


def test_a_user_basis_from_a_file(tmp_path):
    rng = np.random.default_rng(3)
    phi = np.linalg.qr(rng.normal(size=(16, 12)))[0]
    np.save(tmp_path / "phi.npy", phi)
    done = sim(
        "run",
        "forward",
        "--basis",
        str(tmp_path / "phi.npy"),
        "--no-record",
        "--summary",
        str(tmp_path / "s.json"),
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["mpc"]["inputs"]["x"] == 12
    # the default tick (auto: the C++ one when it is built), named in the summary
    assert summary["ik"]["backend"] == resolve_ik_backend("auto")
    np.save(tmp_path / "bad.npy", np.ones((16, 3)))
    done = sim("run", "forward", "--basis", str(tmp_path / "bad.npy"), "--no-record")
    assert done.returncode == 2 and "rank" in done.stderr
    np.save(tmp_path / "short.npy", np.eye(12)[:, :5])
    done = sim("run", "forward", "--basis", str(tmp_path / "short.npy"), "--no-record")
    assert done.returncode == 2 and "12 rows" in done.stderr


def test_help_lists_the_commands():
    done = sim("--help")
    assert done.returncode == 0
    for command in ("run", "bench", "replay"):
        assert command in done.stdout


def test_a_run_plans_over_the_horizon_it_is_given(tmp_path):
    summary_path = tmp_path / "s.json"
    done = sim(
        "run", "forward", "--model", "lipm", "--horizon", "32", "--basis", "laguerre",
        "--basis-axes", "x,y", "--laguerre-a", "0.5", "--no-record", "--summary", str(summary_path),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    summary = json.loads(summary_path.read_text())
    assert summary["mpc"]["horizon"] == 32
    assert summary["mpc"]["inputs"] == {"x": 10, "y": 10, "yaw": 32}
    assert summary["mpc"]["infeasible"] == 0


def test_a_command_the_robot_falls_well_short_of_is_warned_about(tmp_path):
    # each axis is within its limit; together (fast, sideways and turning) they are not:
    # the validator refuses it (it walked 22 % slow when it was accepted)
    scenario = tmp_path / "greedy.toml"
    scenario.write_text(
        "duration_s = 8.0\n[[command]]\nstart_s = 0.0\nend_s = 6.0\nvelocity = [0.27, 0.15, 0.45]\n"
    )
    done = sim("run", str(scenario), "--model", "lipm", "--no-record")
    assert done.returncode == 2 and "does together" in done.stderr, done.stderr
    from sim import scenario as scenarios
    from sim import walk
    from sim.cli.run import print_summary

    summary = walk(scenarios.load("forward"), model="lipm").summary
    out = io.StringIO()
    print_summary(summary, out)
    assert "warning" not in out.getvalue()
    summary["segments"][0]["velocity_error_pct"][0] = -22.0  # as that command walked
    print_summary(summary, out)
    assert "warning: v_x missed its command by -22 %" in out.getvalue()


def test_the_default_recording_goes_under_the_working_directory(tmp_path):
    done = sim("run", "forward", "--model", "lipm", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    recording = tmp_path / "recordings" / "forward-pulse-lipm.rrd"
    assert recording.is_file() and recording.stat().st_size > 0
    assert f"recording: {recording}" in done.stdout


def test_outputs_follow_the_working_directory(tmp_path, monkeypatch):
    from sim.recording.outputs import output_dir

    monkeypatch.chdir(tmp_path)
    assert output_dir() == tmp_path / "recordings"


def test_delegated_commands_take_their_own_options(capsys):
    from sim.cli.main import main

    with pytest.raises(SystemExit) as done:
        main(["figure", "--help"])
    assert done.value.code == 0
    assert "python -m sim figure" in capsys.readouterr().out
    with pytest.raises(SystemExit) as done:
        main(["bench-physics", "--unknown"])
    assert done.value.code == 2
