"""Tests of sim.runs.trajectory: every loop logs the one schema."""

import numpy as np
import pytest

import sim
from sim.runs import trajectory
from sim.runs.trajectory import LIPM_SERIES, TICK_SERIES, TrajectoryLog


def test_the_lipm_run_logs_the_lipm_series_and_its_footsteps():
    result = sim.walk("forward", model="lipm")
    traj = result.trajectory
    assert set(traj) == set(LIPM_SERIES) | {"footsteps", "footstep_side"}
    trajectory.check(traj)
    assert traj["contact"].dtype == bool


def test_check_refuses_unknown_arrays_and_bad_shapes():
    traj = {"t": np.zeros(4), "com": np.zeros((4, 3))}
    trajectory.check(traj)
    with pytest.raises(KeyError):
        trajectory.check({**traj, "comm": np.zeros((4, 3))})
    with pytest.raises(ValueError):
        trajectory.check({**traj, "com": np.zeros((4, 2))})


def test_a_log_holds_only_schema_series_with_their_shapes_and_types():
    log = TrajectoryLog(10, ("t", "contact", "foot_tilt"))
    assert log["foot_tilt"].shape == (10, *TICK_SERIES["foot_tilt"].shape)
    assert log["contact"].dtype == bool
    log["t"][:3] = (0.001, 0.002, 0.003)
    assert log.trimmed(3)["t"].tolist() == [0.001, 0.002, 0.003]
    with pytest.raises(KeyError):
        TrajectoryLog(10, ("t", "velocity"))


def test_a_bound_log_records_its_live_sources_each_tick():
    log = TrajectoryLog(3, ("t", "com", "contact"))
    clock, com, contact = np.zeros(()), np.zeros(3), np.zeros(2, dtype=bool)
    log.bind({"t": clock, "com": com, "contact": contact})
    for n in range(3):
        clock[()] = 0.001 * (n + 1)
        com[:] = (n, 2.0 * n, 1.0)  # updated in place, as the loop's buffers are
        contact[n % 2] = True
        log.record(n)
    assert log["t"].tolist() == [0.001, 0.002, 0.003]
    assert log["com"][:, 1].tolist() == [0.0, 2.0, 4.0]
    assert log["contact"].tolist() == [[True, False], [True, True], [True, True]]


def test_bind_refuses_missing_or_unknown_sources_and_bad_shapes():
    log = TrajectoryLog(3, ("t", "com"))
    with pytest.raises(KeyError):
        log.bind({"t": np.zeros(())})
    with pytest.raises(KeyError):
        log.bind({"t": np.zeros(()), "com": np.zeros(3), "zmp": np.zeros(2)})
    with pytest.raises(ValueError):
        log.bind({"t": np.zeros(()), "com": np.zeros(2)})


def test_bind_refuses_sources_it_could_only_copy():
    log = TrajectoryLog(3, ("t", "com"))
    with pytest.raises(ValueError):
        log.bind({"t": 0.0, "com": np.zeros(3)})  # a float is not updated in place
    with pytest.raises(ValueError):
        log.bind({"t": np.zeros(()), "com": [0.0, 0.0, 0.0]})


def test_a_log_records_strided_views_and_trims_to_contiguous_arrays():
    log = TrajectoryLog(2, ("t", "com", "foot_tilt"))
    state = np.arange(12.0).reshape(3, 4)
    tilt = np.zeros((2, 2))
    clock = state[0, :1].reshape(())  # a 0-d view
    log.bind({"t": clock, "com": state[:, 1], "foot_tilt": tilt.reshape(4)})
    for n in range(2):
        state += 1.0
        tilt[1, 0] = n
        log.record(n)
    trimmed = log.trimmed(2)
    assert trimmed["com"].tolist() == [[2.0, 6.0, 10.0], [3.0, 7.0, 11.0]]
    assert trimmed["t"].tolist() == [1.0, 2.0]
    assert trimmed["foot_tilt"][:, 2].tolist() == [0.0, 1.0]
    assert all(values.flags.c_contiguous for values in trimmed.values())
