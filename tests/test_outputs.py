"""Issue 13: outputs are whole or absent, runs end honestly, every bad input exits 2."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sim import files, interrupts
from sim.cli.main import main
from sim.runs.full import falling_at_end

SRC = Path(__file__).resolve().parents[1] / "src"
GOOD = "duration_s = 6.0\n[[command]]\nstart_s = 0.0\nend_s = 4.0\nvelocity = [0.2, 0.0, 0.0]\n"
PUSH = "[[push]]\ntime_s = {t}\nduration_s = 0.1\nforce_n = [0.0, {f}, 0.0]\n"


@pytest.fixture(autouse=True)
def _default_signals():
    """``main(["run", ...])`` installs the handlers; each test leaves them as it found them."""
    yield
    interrupts.uninstall()


def _user_bases(folder: Path) -> dict[str, Path]:
    phi = np.linalg.qr(np.random.default_rng(3).normal(size=(16, 12)))[0]
    matrices = {
        "strings": np.array([["a"] * 3] * 16),
        "tiny": phi * 1e-200,
        "huge": phi * 1e200,
        "ill": np.vander(np.linspace(0.0, 1.0, 16), 12, increasing=True),
        "nan": np.where(np.eye(16, 12) > 0, np.nan, phi),
    }
    for name, matrix in matrices.items():
        np.save(folder / f"{name}.npy", matrix)
    return {name: folder / f"{name}.npy" for name in matrices}


BAD_SCENARIOS = {
    "duration": (GOOD.replace("6.0", "1e9"), "600 s"),
    "delay": (GOOD + "[model]\nsensing_delay_ms = 9223372036854775807\n", "sensing_delay_ms"),
    "accel negative": (GOOD + "[command_limits]\nlinear_accel_m_s2 = -1\n", "must be positive"),
    "accel zero": (GOOD + "[command_limits]\nlinear_accel_m_s2 = 0\n", "must be positive"),
    "cop margin": (GOOD + "[polygon]\nmargin_m = -0.01\n", "margin_m"),
    "late push": (GOOD + PUSH.format(t=7.0, f=100.0), "after the run's end"),
    "late command": (
        GOOD + "[[command]]\nstart_s = 6.5\nend_s = 7.0\nvelocity = [0.1, 0.0, 0.0]\n",
        "after the run's end",
    ),
    "dcm gain": (GOOD + "[control]\nstep_dcm_gain = -1.0\n", "step_dcm_gain"),
    "lipm push": (GOOD + PUSH.format(t=2.0, f=100.0), "LIPM cannot be pushed"),
    "lipm model": (GOOD + "[model]\nimu_noise_rad = 0.002\n", "full model only"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_a_bad_scenario_exits_2_with_one_line(case, tmp_path, capsys):
    text, message = BAD_SCENARIOS[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", str(path), "--model", "lipm", "--no-record"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err


@pytest.mark.parametrize(
    "options, message",
    [
        (["--seed", "-1"], "--seed"),
        (["--out", "x.json", "--summary", "x.json"], "--out and --summary"),
        (["--no-record", "--summary", "a/x", "--trajectory", "a/../a/x"], "--summary and --traj"),
        (["--no-record", "--basis", "{strings}"], "real numbers"),
        (["--no-record", "--basis", "{tiny}"], "norm 1e-200"),
        (["--no-record", "--basis", "{huge}"], "norm 1e+200"),
        (["--no-record", "--basis", "{ill}"], "nearly dependent"),
        (["--no-record", "--basis", "{nan}"], "NaN"),
    ],
)
def test_a_bad_option_or_basis_exits_2_with_one_line(
    options, message, tmp_path, capsys, monkeypatch
):
    bases = {name: str(path) for name, path in _user_bases(tmp_path).items()}
    options = [o.format(**bases) for o in options]
    monkeypatch.chdir(tmp_path)
    assert main(["run", "forward", "--model", "lipm", *options]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
    assert not list(tmp_path.glob("x*")) and not (tmp_path / "a").exists()


def test_the_atomic_writer_leaves_the_old_file_when_interrupted(tmp_path):
    target = tmp_path / "t.npz"
    np.savez(target, a=np.arange(3))
    with pytest.raises(KeyboardInterrupt), files.replacing(target) as temporary:
        temporary.write_bytes(b"half an npz")
        raise KeyboardInterrupt
    with np.load(target) as old:
        assert old["a"].tolist() == [0, 1, 2]
    assert [p.name for p in tmp_path.iterdir()] == ["t.npz"]  # no temporary left
    files.write_text(target, "new")
    assert target.read_text() == "new" and len(list(tmp_path.iterdir())) == 1


def test_a_signal_outside_the_loop_waits_and_one_inside_stops_it():
    interrupts.install()
    os.kill(os.getpid(), signal.SIGTERM)  # e.g. while the outputs are written
    assert interrupts.pending() is interrupts.Terminated
    with pytest.raises(interrupts.Terminated), interrupts.interruptible():
        pass  # a run starting after it ends at once
    assert interrupts.pending() is None
    with pytest.raises(KeyboardInterrupt) as stopped, interrupts.interruptible():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)
    assert interrupts.end_of(stopped.value) == "interrupted"


def _handler_installed(pid: int) -> bool:
    status = Path(f"/proc/{pid}/status").read_text()
    caught = next(line for line in status.splitlines() if line.startswith("SigCgt"))
    return bool(int(caught.split()[1], 16) & (1 << (signal.SIGTERM - 1)))


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
@pytest.mark.parametrize("model, wait_s", [("lipm", 0.0), ("full", 1.0)])
def test_sigterm_ends_a_run_with_its_outputs_complete(model, wait_s, tmp_path):
    scenario = tmp_path / "walk.toml"
    scenario.write_text(GOOD.replace("6.0", "8.0").replace("4.0", "6.0"))
    out = {"--out": tmp_path / "r.rrd", "--summary": tmp_path / "s.json",
           "--trajectory": tmp_path / "t.npz"}  # fmt: skip
    run = subprocess.Popen(
        [sys.executable, "-m", "sim", "run", str(scenario), "--model", model]
        + [str(x) for item in out.items() for x in item],
        env={**os.environ, "PYTHONPATH": str(SRC)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60.0
    while not _handler_installed(run.pid) and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(wait_s)
    run.send_signal(signal.SIGTERM)
    _, err = run.communicate(timeout=120)
    assert run.returncode == 1, err
    summary = json.loads(out["--summary"].read_text())
    assert summary["end"] == "terminated" and summary["sim_time_s"] < 8.0
    with np.load(out["--trajectory"]) as arrays:
        assert all(arrays[name].shape[0] >= 0 for name in arrays.files)
        assert arrays["t"].shape[0] == round(summary["sim_time_s"] * 1000)
    replay = subprocess.run(
        [sys.executable, "-m", "sim", "replay", str(out["--out"])],
        env={**os.environ, "PYTHONPATH": str(SRC), "DISPLAY": "", "WAYLAND_DISPLAY": ""},
        capture_output=True,
        text=True,
    )
    assert replay.returncode == 0 and "end: terminated after" in replay.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.rrd", "s.json", "t.npz", "walk.toml"]


@pytest.mark.parametrize("repeat", range(3))
def test_a_sigterm_after_the_outputs_never_kills_the_process(repeat, tmp_path):
    """A signal once the summary is printed: the run still exits 0 or 1, never by SIGTERM."""
    out = {"--out": tmp_path / "r.rrd", "--summary": tmp_path / "s.json"}
    run = subprocess.Popen(
        [sys.executable, "-u", "-m", "sim", "run", "forward", "--model", "lipm"]
        + [str(x) for item in out.items() for x in item],
        env={**os.environ, "PYTHONPATH": str(SRC)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    for line in run.stdout:
        if "velocity error" in line:  # the summary: every output is written
            break
    time.sleep(0.02 * repeat)
    run.send_signal(signal.SIGTERM)
    _, err = run.communicate(timeout=60)
    assert run.returncode in (0, 1), (run.returncode, err)
    assert json.loads(out["--summary"].read_text())["end"] == "completed"
    assert out["--out"].stat().st_size > 0


def test_replay_of_a_truncated_recording_says_so(tmp_path, capsys):
    from sim.recording import rrd
    from sim.runs.simulate import walk

    path = tmp_path / "r.rrd"
    rrd.write_recording(walk("forward", model="lipm"), path)
    data = path.read_bytes()
    half = tmp_path / "half.rrd"
    half.write_bytes(data[: len(data) // 2])
    code = main(["replay", str(half)])
    captured = capsys.readouterr()
    assert code == 1 and "incomplete" in captured.err
    assert main(["replay", str(path)]) == 0
    assert "end: completed after 6.000 s simulated" in capsys.readouterr().out


def test_falling_at_the_end_rule():
    n = 200
    upright = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    base = np.tile([0.0, 0.0, 1.0], (n, 1))
    assert not falling_at_end({"base_quat": upright, "base_pos": base}, 0.001)
    angle = np.radians(np.linspace(10.0, 30.0, n))  # tipping over about x
    tipping = np.column_stack([np.cos(angle / 2), np.sin(angle / 2), 0 * angle, 0 * angle])
    assert falling_at_end({"base_quat": tipping, "base_pos": base}, 0.001)
    assert not falling_at_end({"base_quat": tipping[::-1], "base_pos": base}, 0.001)  # righting
    sinking = base.copy()
    sinking[:, 2] = np.linspace(0.9, 0.8, n)  # 0.5 m/s down
    assert falling_at_end({"base_quat": upright, "base_pos": sinking}, 0.001)


def test_a_robot_falling_when_the_run_ends_ends_fell(tmp_path):
    from sim.runs.simulate import walk
    from sim.scenario import load

    path = tmp_path / "late_push.toml"
    # the ankles alone (no recovery steps): the robot is still tipping over at 1.5 s
    control = "[control]\nrecovery_from_standing = false\n"
    path.write_text("duration_s = 1.5\n" + PUSH.format(t=1.2, f=1500.0) + control)
    result = walk(load(str(path)))
    assert result.end == "fell" and result.fell
    summary = result.summary
    assert summary["fell_at_s"] == pytest.approx(1.5)
    assert 15.0 < summary["max_tilt_deg"] < 45.0  # the end rule, not the 45 deg fall tilt


def test_a_run_stopped_before_its_first_tick_still_writes_every_output(tmp_path):
    from sim.recording import readback, rrd
    from sim.runs.results import write_summary, write_trajectory
    from sim.runs.simulate import walk
    from sim.scenario import load

    path = tmp_path / "walk.toml"
    path.write_text(GOOD)
    interrupts.install()
    os.kill(os.getpid(), signal.SIGTERM)  # during the setup: the loop stops on entry
    result = walk(load(str(path)))
    assert result.end == "terminated" and result.sim_time_s == 0.0
    write_summary(result.summary, tmp_path / "s.json")
    write_trajectory(result, tmp_path / "t.npz")
    rrd.write_recording(result, tmp_path / "r.rrd")
    assert json.loads((tmp_path / "s.json").read_text())["end"] == "terminated"
    with np.load(tmp_path / "t.npz") as arrays:
        assert arrays["t"].shape == (0,)
    contents = readback.read_recording(tmp_path / "r.rrd")
    assert readback.run_end(contents) == "terminated after 0.000 s simulated"
