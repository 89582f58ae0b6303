"""The live rerun stream: a run streamed to a rerun server on loopback, read back."""

import dataclasses
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sim import scenario as scenarios
from sim.errors import BadInput
from sim.planner.basis_choice import BasisChoice
from sim.recording import live
from sim.recording import paths as p
from sim.recording import rrd as record
from sim.recording.readback import read_recording
from sim.runs.full import simulate_full

RERUN = Path(sys.executable).parent / "rerun"


def test_addresses_become_grpc_urls_on_loopback_by_default():
    assert live.grpc_url("9877") == "rerun+http://127.0.0.1:9877/proxy"
    assert live.grpc_url("10.0.0.2:9876") == "rerun+http://10.0.0.2:9876/proxy"
    url = "rerun+http://127.0.0.1:1234/proxy"
    assert live.grpc_url(url) == url
    with pytest.raises(BadInput):
        live.grpc_url("somewhere")


@pytest.fixture(scope="module")
def streamed(tmp_path_factory):
    """A 0.3 s walk streamed to ``rerun --save`` on 127.0.0.1, and its .rrd written too."""
    if not RERUN.is_file():
        pytest.skip("no rerun executable beside the interpreter")
    folder = tmp_path_factory.mktemp("live")
    received = folder / "received.rrd"
    port = live.free_port()
    server = subprocess.Popen(
        [str(RERUN), "--bind", "127.0.0.1", "--port", str(port), "--save", str(received)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # the venv's rerun is a wrapper: end its whole group
    )
    try:
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        assert live.wait_for_port(url, timeout_s=30.0), "the rerun server did not listen"
        scenario = dataclasses.replace(scenarios.load("forward"), duration_s=0.3)
        stream = live.LiveStream(url, "forward-pulse", copy_to=folder / "copy.rrd")
        result = simulate_full(scenario, BasisChoice("pulse").build(16), observers=[stream])
        record.write_recording(result, folder / "forward-pulse.rrd")
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not _has_end(received):
            time.sleep(0.2)
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)
    return result, stream, read_recording(received), folder / "forward-pulse.rrd", folder


def _has_end(path: Path) -> bool:
    try:
        return path.stat().st_size > 0 and read_recording(path).texts.get("/" + p.RUN_END)
    except Exception:  # noqa: BLE001 - not written yet, or still being written
        return False


def test_the_server_receives_the_run_as_it_was_simulated(streamed):
    result, stream, contents, _, _ = streamed
    traj = result.trajectory
    assert len(stream.lags_s) == 15  # 300 ticks in batches of 20
    for a, axis in enumerate("xy"):
        com = contents.scalars(f"{p.COM_SERIES}/{axis}", 0)
        np.testing.assert_allclose(com, traj["com"][:, a], rtol=0, atol=1e-9)
    np.testing.assert_allclose(contents.times_s(f"{p.COM_SERIES}/x"), traj["t"], atol=1e-9)
    solves = contents.scalars(p.SOLVE_MS, 0)
    np.testing.assert_allclose(solves, [plan.stats.cycle_ms for plan in result.plans])
    for entity in (p.COM, p.ZMP, p.COM_GROUND, p.BASE):
        assert "/" + entity in contents.entity_paths, entity
    assert "completed" in contents.texts["/" + p.RUN_END]


def test_the_second_sink_holds_what_the_server_got(streamed):
    _, _, received, _, folder = streamed
    copy = read_recording(folder / "copy.rrd")
    for entity in (f"{p.COM_SERIES}/x", p.SOLVE_MS):
        np.testing.assert_array_equal(copy.scalars(entity, 0), received.scalars(entity, 0))


def test_a_viewer_that_is_not_there_does_not_break_the_run(monkeypatch, capsys):
    monkeypatch.setattr(live, "FLUSH_TIMEOUT_S", 0.5)
    url = f"rerun+http://127.0.0.1:{live.free_port()}/proxy"  # nothing listens there
    scenario = dataclasses.replace(scenarios.load("forward"), duration_s=0.05)
    result = simulate_full(
        scenario, BasisChoice("pulse").build(16), observers=[live.LiveStream(url)]
    )
    assert result.end == "completed" and len(result.trajectory["t"]) == 50
    assert "live stream to" in capsys.readouterr().err


def test_the_recording_of_a_streamed_run_verifies(streamed):
    path = streamed[3]
    done = subprocess.run(
        [str(RERUN), "rrd", "verify", str(path)], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
