"""The run observer seam: observers see every tick, change nothing, and can end a run."""

import dataclasses

import numpy as np

from sim import scenario as scenarios
from sim.planner.basis_choice import BasisChoice
from sim.runs.full import simulate_full
from sim.runs.observers import NoObserver

PULSE = BasisChoice("pulse")


def short(duration_s: float):
    return dataclasses.replace(scenarios.load("forward"), duration_s=duration_s)


class Counting(NoObserver):
    def __init__(self, stop_after: int | None = None):
        self.calls = {"started": 0, "before_step": 0, "after_step": 0}
        self.ends: list[str] = []
        self.com_seen: list[np.ndarray] = []
        self.stop_after = stop_after

    def started(self, physics, controller):
        self.calls["started"] += 1

    def before_step(self, n, physics, controller):
        self.calls["before_step"] += 1

    def after_step(self, n, physics, controller, log):
        self.calls["after_step"] += 1
        self.com_seen.append(log["com"][n].copy())
        if self.stop_after is not None and n + 1 == self.stop_after:
            raise KeyboardInterrupt

    def finished(self, end):
        self.ends.append(end)


def test_an_observer_sees_every_tick_and_changes_nothing():
    bases = PULSE.build(16)
    plain = simulate_full(short(0.3), bases)
    observer = Counting()
    watched = simulate_full(short(0.3), bases, observers=[observer])
    assert observer.calls == {"started": 1, "before_step": 300, "after_step": 300}
    assert observer.ends == ["completed"]
    np.testing.assert_array_equal(np.array(observer.com_seen), watched.trajectory["com"])
    for name, array in plain.trajectory.items():
        np.testing.assert_array_equal(array, watched.trajectory[name], err_msg=name)


def test_an_observer_ends_a_run_like_ctrl_c():
    observer = Counting(stop_after=120)
    result = simulate_full(short(1.0), PULSE.build(16), observers=[observer])
    assert result.end == "interrupted"
    assert observer.ends == ["interrupted"]
    assert len(result.trajectory["t"]) == 120


def test_a_command_source_replaces_the_scenario_command():
    class Backwards:
        def velocity_at(self, t_s):
            return (-0.1 * min(t_s, 1.0), 0.0, 0.0)

    result = simulate_full(short(2.0), PULSE.build(16), command=Backwards())
    assert result.trajectory["com"][-1, 0] < result.trajectory["com"][0, 0] - 0.02
