"""Cost of one 1 kHz physics tick while Talos stands: ``python -m sim bench-physics``."""

from __future__ import annotations

import time

import numpy as np

from sim.bench.timing_cli import timing_main
from sim.world.physics import Physics


def measure_tick_us(n_ticks: int = 2000, repeats: int = 5) -> dict:
    """Time :meth:`Physics.step` (all its physics substeps) holding half-sitting.

    Each repeat resets to half-sitting and times ``n_ticks`` ticks one by one; its median
    tick is one sample. Model loading is not timed.

    Args:
        n_ticks: ticks per repeat.
        repeats: number of repeats.

    Returns:
        ``{"tick_us": {"median", "p90"}}`` over the repeats' median ticks, plus
        ``per_repeat_median_us``, ``timestep_s``, ``substeps``, ``n_ticks``, ``repeats``.
    """
    physics = Physics()
    targets = physics.robot.q_half_sitting[7:].copy()
    durations_ns = np.zeros(n_ticks)
    medians_us = np.zeros(repeats)
    clock = time.perf_counter_ns
    for r in range(repeats):
        physics.reset()
        for i in range(n_ticks):
            start = clock()
            physics.step(targets)
            durations_ns[i] = clock() - start
        medians_us[r] = np.median(durations_ns) / 1e3
    return {
        "tick_us": {
            "median": float(np.median(medians_us)),
            "p90": float(np.percentile(medians_us, 90)),
        },
        "per_repeat_median_us": [round(float(m), 2) for m in medians_us],
        "timestep_s": float(physics.model.opt.timestep),
        "substeps": physics.substeps,
        "n_ticks": n_ticks,
        "repeats": repeats,
    }


def main(argv: list[str] | None = None) -> int:
    """Print the measurement as JSON."""
    return timing_main(
        argv,
        "python -m sim bench-physics",
        "Time one MuJoCo control tick (its physics substeps) alone; prints JSON.",
        measure_tick_us,
    )


if __name__ == "__main__":
    main()
