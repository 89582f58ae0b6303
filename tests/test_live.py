"""The live package without a display: a scripted keyboard session walks, turns, stops, walks
on and is pushed, its record re-runs as a scenario file bit for bit, and the viewer's markers
are drawn where the plan and the measurements say."""

import mujoco
import numpy as np
import pytest

from sim.cli.main import main
from sim.live import markers, teleop
from sim.planner.basis_choice import BasisChoice
from sim.runs.observers import NoObserver
from sim.runs.simulate import simulate
from sim.scenario import load

#: (time [s], key): forward twice, turn left twice, a push, stop, forward again
SCRIPT = (
    (0.05, teleop.KEY_UP),
    (0.05, teleop.KEY_UP),
    (1.2, teleop.KEY_LEFT),
    (1.2, teleop.KEY_LEFT),
    (1.6, teleop.KEY_INSERT),
    (2.0, teleop.KEY_ENTER),
    (4.3, teleop.KEY_UP),
)
DURATION_S = 5.8


class ScriptedKeys(NoObserver):
    """Presses keys through the teleop's key callback at given simulated times."""

    def __init__(self, callback, script):
        self.callback = callback
        self.script = list(script)

    def after_step(self, n, physics, controller, log):
        t = (n + 1) * physics.config.control_period_s
        while self.script and self.script[0][0] <= t + 1e-9:
            self.callback(self.script.pop(0)[1])


class MarkerProbe(NoObserver):
    """Draws the viewer's markers into a scene of its own at given ticks, and keeps what it saw."""

    def __init__(self, ticks):
        self.ticks = set(ticks)
        self.seen = {}

    def after_step(self, n, physics, controller, log):
        if n in self.ticks:
            scene = mujoco.MjvScene(physics.model, maxgeom=100)
            count = markers.draw(scene, markers.shapes(physics, controller, (n + 1) * 1e-3))
            geoms = [(int(g.type), np.array(g.pos), np.array(g.rgba)) for g in scene.geoms[:count]]
            self.seen[n] = (
                geoms,
                physics.zmp().copy(),
                physics.com_position().copy(),
                physics.support_polygon().copy(),
            )


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    scenario = teleop.teleop_scenario(DURATION_S)
    keys = teleop.Teleop(scenario)
    probe = MarkerProbe((999, 1899))
    result = simulate(
        scenario,
        BasisChoice(),
        command=keys,
        observers=[ScriptedKeys(keys.key, SCRIPT), keys, probe],
    )
    path = tmp_path_factory.mktemp("teleop") / "session.toml"
    path.write_text(teleop.scenario_toml(keys.scenario(result.sim_time_s)))
    return keys, result, path, probe


def test_the_session_walks_turns_stops_and_walks_on(session):
    keys, result, _, _ = session
    assert result.end == "completed"
    traj = result.trajectory
    t, command = traj["t"], traj["command"]
    at = {s: int(round(s * 1000)) - 1 for s in (1.0, 1.9, 2.6, 3.3, 4.3, 5.8)}
    # forward at 0.1 m/s, ramped: reached in 0.4 s
    assert command[at[1.0], 0] == pytest.approx(0.1)
    assert command[at[1.9], 2] == pytest.approx(0.1)
    assert np.all(command[at[2.6]] == 0.0)  # stopped: zero at once (slowing is not ramped)
    assert command[at[5.8], 0] == pytest.approx(0.05)
    # the command never jumps by more than the ramp allows when it grows
    growth = np.diff(np.abs(command), axis=0)
    assert growth.max() <= 0.025 + 1e-12
    # it walked forward and turned left, and the push acted on the base
    assert traj["com"][at[1.9], 0] - traj["com"][0, 0] > 0.05
    assert traj["waist_yaw"][at[2.6]] > 0.02
    pushed = np.flatnonzero(traj["push_force"][:, 1] != 0.0)
    # 0.1 s; a float boundary may add a tick, as for a scenario's push (Push.active)
    assert len(pushed) in (100, 101) and t[pushed[0]] == pytest.approx(1.601)
    assert len(keys.pushes) == 1
    # stopped, it finished its step, closed and stood: both feet down and still, then on
    standing = slice(at[3.3], at[4.3])
    assert traj["contact"][standing].all()
    for sole in ("left_sole", "right_sole"):
        assert np.ptp(traj[sole][standing, :2], axis=0).max() < 1e-3, sole
    steps_after = traj["footsteps"][traj["footsteps"][:, 0] > 4.3]
    assert len(steps_after) == 1 and steps_after[0, 1] > traj["com"][at[4.3], 0]


def test_the_recorded_session_reruns_bit_for_bit(session):
    keys, result, path, _ = session
    replayed_scenario = load(str(path))
    assert replayed_scenario.control.stepping == "online"
    assert len(replayed_scenario.commands) == 3 and len(replayed_scenario.pushes) == 1
    replay = simulate(replayed_scenario, BasisChoice())
    assert replay.end == "completed"
    for key, values in result.trajectory.items():
        assert np.array_equal(replay.trajectory[key], values), key


def test_keys_stay_within_the_validated_limits():
    keys = teleop.Teleop(teleop.teleop_scenario(1.0))
    for _ in range(30):
        for code in (teleop.KEY_UP, teleop.KEY_PAGE_UP, teleop.KEY_LEFT):
            keys.key(code)
    keys.velocity_at(0.0)
    assert tuple(keys.target) == pytest.approx((0.25, 0.175, 0.5))
    # a scenario with that target validates (the limits are the parser's)
    end = keys.scenario(1.0)
    assert end.commands[0].velocity == tuple(keys.target)
    keys.key(teleop.KEY_ENTER)
    keys.key(12345)  # not a teleop key: ignored
    keys.velocity_at(0.1)
    assert not keys.target.any()


def test_the_markers_are_where_the_plan_and_the_measurements_are(session):
    *_, probe = session
    for n, (geoms, zmp, com, polygon) in probe.seen.items():
        by_colour = {}
        for kind, pos, rgba in geoms:
            by_colour.setdefault(tuple(np.round(rgba, 3)), []).append((kind, pos))
        zmp_marks = by_colour[tuple(np.round(np.float32(markers.ZMP), 3))]
        assert np.allclose(zmp_marks[0][1][:2], zmp), n
        com_marks = [p for k, p in by_colour[tuple(np.round(np.float32(markers.COM), 3))]]
        assert any(np.allclose(p, com) for p in com_marks), n  # the sphere on the CoM
        assert any(np.allclose(p[:2], com[:2]) and p[2] < 0.01 for p in com_marks), n  # disc
        # one edge per polygon vertex, and both feet's footholds ahead or under the robot
        assert len(by_colour[tuple(np.round(np.float32(markers.POLYGON), 3))]) == len(polygon)
        assert by_colour[tuple(np.round(np.float32(markers.LEFT_FOOTHOLD), 3))]
        assert by_colour[tuple(np.round(np.float32(markers.RIGHT_FOOTHOLD), 3))]


def test_without_a_display_the_viewer_is_one_line_and_exit_2(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["run", "forward", "--viewer", "--no-record"]) == 2
    assert main(["teleop", "--no-record"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("error: ") for line in err)
    assert "display" in err[0]


@pytest.mark.parametrize("speed", ["0", "-1", "fast", "nan"])
def test_a_bad_speed_is_bad_input(speed, capsys):
    assert main(["run", "forward", "--viewer", "--speed", speed, "--no-record"]) == 2
    assert "--speed" in capsys.readouterr().err
