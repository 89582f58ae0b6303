"""A scripted keyboard session, without a display: it walks, turns, stops, walks on, is pushed,
and its record re-runs as a scenario file to the same trajectory bit for bit."""

import numpy as np
import pytest

from sim.live import teleop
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
    (2.7, teleop.KEY_UP),
)
DURATION_S = 3.5


class ScriptedKeys(NoObserver):
    """Presses keys through the teleop's key callback at given simulated times."""

    def __init__(self, callback, script):
        self.callback = callback
        self.script = list(script)

    def after_step(self, n, physics, controller, log):
        t = (n + 1) * physics.config.control_period_s
        while self.script and self.script[0][0] <= t + 1e-9:
            self.callback(self.script.pop(0)[1])


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    scenario = teleop.teleop_scenario(DURATION_S)
    keys = teleop.Teleop(scenario)
    result = simulate(
        scenario,
        BasisChoice(),
        command=keys,
        observers=[ScriptedKeys(keys.key, SCRIPT), keys],
    )
    path = tmp_path_factory.mktemp("teleop") / "session.toml"
    path.write_text(teleop.scenario_toml(keys.scenario(result.sim_time_s)))
    return keys, result, path


def test_the_session_walks_turns_stops_and_walks_on(session):
    keys, result, _ = session
    assert result.end == "completed"
    traj = result.trajectory
    t, command = traj["t"], traj["command"]
    at = {s: int(round(s * 1000)) - 1 for s in (1.0, 1.9, 2.6, 3.5)}
    # forward at 0.1 m/s, ramped: reached in 0.4 s
    assert command[at[1.0], 0] == pytest.approx(0.1)
    assert command[at[1.9], 2] == pytest.approx(0.1)
    assert np.all(command[at[2.6]] == 0.0)  # stopped: zero at once (slowing is not ramped)
    assert command[at[3.5], 0] == pytest.approx(0.05)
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


def test_the_recorded_session_reruns_bit_for_bit(session):
    keys, result, path = session
    replayed_scenario = load(str(path))
    assert replayed_scenario.control.stepping == "throughout"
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
