"""The 1 kHz tick of a walk, stage by stage: ``python -m sim bench-tick [SCENARIO]``.

Runs one headless walk (full model, pulse) with a timer around each stage's method, then
times bare MuJoCo ticks (:func:`sim.bench.physics.measure_tick_us`) in the same process, so
the loop's cost can be read against the physics floor. Each stage's figure is its median
call times its calls per tick (medians: on a shared machine a preempted call takes
milliseconds, and means follow the machine's load); the loop's tick is the median interval
between two MuJoCo steps. The timers add about 0.3 µs a call.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

from sim.controller.contact import ContactDetector
from sim.controller.estimator import ComEstimator
from sim.controller.estimator_native import CompiledComEstimator
from sim.controller.ik import WholeBodyIk
from sim.controller.references import ReferenceInterpolator
from sim.controller.stabiliser import Stabiliser
from sim.controller.stabiliser_native import CompiledStabiliser
from sim.controller.walking import WalkingController
from sim.runs import full
from sim.runs.trajectory import TrajectoryLog
from sim.world.physics import Physics

#: stage -> the methods it times (class, method name)
STAGES: dict[str, tuple[tuple[type, str], ...]] = {
    "MPC (amortised)": ((WalkingController, "plan"),),
    "estimator": ((ComEstimator, "update"), (CompiledComEstimator, "update")),
    "contact detector": ((ContactDetector, "update"),),
    "references": ((ReferenceInterpolator, "at"),),
    "stabiliser": ((Stabiliser, "update"), (CompiledStabiliser, "update")),
    "IK targets": ((WalkingController, "_set_targets"),),
    "IK": ((WholeBodyIk, "solve"), (WholeBodyIk, "solve_flat")),
    "controller tick (all of the above)": ((WalkingController, "tick"),),
    "MuJoCo step": ((Physics, "step"),),
    "logging": ((full._TickBuffers, "update"), (TrajectoryLog, "record")),
}


@contextmanager
def _timed(stages: dict[str, tuple[tuple[type, str], ...]], calls_ns: dict) -> Iterator[None]:
    """Wrap every stage's methods with a timer appending to ``calls_ns[stage]``; restore after."""
    originals = []
    clock = time.perf_counter_ns
    for stage, methods in stages.items():
        for owner, name in methods:
            method = owner.__dict__[name]
            originals.append((owner, name, method))
            durations = calls_ns.setdefault((stage, name), [])

            def timed(*args, _method=method, _durations=durations, **kwargs):
                start = clock()
                try:
                    return _method(*args, **kwargs)
                finally:
                    _durations.append(clock() - start)

            setattr(owner, name, timed)
    try:
        yield
    finally:
        for owner, name, method in originals:
            setattr(owner, name, method)


def measure_stages_us(scenario: str = "forward", physics_ticks: int = 2000) -> dict:
    """µs per tick of each stage over one walk, and of a bare MuJoCo tick after it.

    Returns:
        ``stages_us`` (stage -> median µs per tick), ``loop_tick_us`` (the median interval
        between MuJoCo steps: one whole tick), ``bare_physics_us`` (bench-physics' median
        tick), ``loop_over_physics``, ``mean_loop_tick_us`` (the loop's wall time per tick,
        timers included) and ``n_ticks``.
    """
    from sim.bench.physics import measure_tick_us
    from sim.runs.simulate import walk

    calls_ns: dict[tuple[str, str], list[int]] = {}
    with _timed(STAGES, calls_ns):
        starts_ns: list[int] = []
        step = Physics.step

        def stamped(self, *args, **kwargs):
            starts_ns.append(time.perf_counter_ns())
            return step(self, *args, **kwargs)

        Physics.step = stamped
        try:
            result = walk(scenario, "pulse", "full")
        finally:
            Physics.step = step
    n = len(result.trajectory["t"])
    stages_us: dict[str, float] = {}
    for (stage, _), durations in calls_ns.items():
        if durations:
            per_tick = np.median(durations) * len(durations) / n / 1e3
            stages_us[stage] = stages_us.get(stage, 0.0) + float(per_tick)
    loop_tick_us = float(np.median(np.diff(starts_ns))) / 1e3
    bare_us = measure_tick_us(n_ticks=physics_ticks, repeats=3)["tick_us"]["median"]
    return {
        "scenario": scenario,
        "stages_us": {stage: round(us, 2) for stage, us in stages_us.items()},
        "loop_tick_us": round(loop_tick_us, 2),
        "bare_physics_us": round(bare_us, 2),
        "loop_over_physics": round(loop_tick_us / bare_us, 2),
        "mean_loop_tick_us": round(result.wall_time_s / n * 1e6, 2),
        "n_ticks": n,
    }


def main(argv: list[str] | None = None) -> int:
    """Print the measurement as JSON."""
    parser = argparse.ArgumentParser(
        prog="python -m sim bench-tick",
        description="Time each stage of the 1 kHz tick over one headless walk, and a bare "
        "MuJoCo tick after it; prints JSON.",
    )
    parser.add_argument("scenario", nargs="?", default="forward", help="default: forward")
    args = parser.parse_args(argv)
    print(json.dumps(measure_stages_us(args.scenario), indent=2))
    return 0


if __name__ == "__main__":
    main()
