"""The standard push matrix: the largest velocity change survived per push timing and direction.

A 0.05 s push on the base, walking forward at 0.2 m/s during the third step (standing on
the left foot, the right foot swinging): starting at 20, 45 and 70 % of its single
support, or in the middle of the double support before it; and standing still (the
``stand`` scenario, the walking controller balancing). Eight directions in the stance
foot's frame: outward (away from the stance foot, towards the swing side: the robot's
right), inward (towards the stance foot, where the swing leg would have to cross: its
left), forward, backward and the diagonals between them. The standing row uses the same
world directions (its feet are side by side; there is no swing leg).

Each cell's value is the largest Δv = impulse / robot mass survived, found by bisection
over all cells at once (one batch of sweep runs a round, :func:`sim.sweep.runner.run_specs`),
then checked at :data:`WEAKER_SHARES` of it (survival is not monotonic in the push).
Survived: the run completes, no fall, to its end: 2 s after the push, which is past the
end of the walking command (4 s) for the walking rows. The runs' rows go to a sweep
results CSV as they arrive; running the same matrix again reads them back instead of
running them again (the runs are deterministic).

A controller variant is a set of ``[control]`` overrides (``--control KEY=VALUE``), a
sensor variant a set of ``[model]`` overrides (``--noise`` is the realistic set of
:data:`NOISE`).
"""

import math
from collections.abc import Callable
from dataclasses import dataclass

from sim.planner.steps import GaitTiming
from sim.sweep.keys import run_key
from sim.sweep.results import ResultsFile
from sim.sweep.spec import Sweep

PUSH_DURATION_S = 0.05
#: after the bisection, these shares of each largest Δv survived are run as well
WEAKER_SHARES = (0.5, 0.75, 0.9)
#: a run ends this long after its push starts [s]
AFTER_PUSH_S = 2.0
#: the standing row's push starts here [s] (the walking controller has settled by then)
STANDING_PUSH_S = 1.0
#: the step pushed: the third, the first two have settled the walk (its stance: left)
PUSHED_STEP = 3
#: single-support shares at which the walking rows' pushes start
SINGLE_SUPPORT_SHARES = {
    "20 % single support": 0.20,
    "45 % single support": 0.45,
    "70 % single support": 0.70,
}
DOUBLE_SUPPORT = "double support"
STANDING = "standing"
TIMINGS = (*SINGLE_SUPPORT_SHARES, DOUBLE_SUPPORT, STANDING)
#: short names for --rows
TIMING_KEYS = {
    "ss20": TIMINGS[0],
    "ss45": TIMINGS[1],
    "ss70": TIMINGS[2],
    "ds": DOUBLE_SUPPORT,
    "stand": STANDING,
}
#: directions in the stance foot's frame: (forward, outward) components, unit length
_D = math.sqrt(0.5)
DIRECTIONS = {
    "outward": (0.0, 1.0),
    "forward-outward": (_D, _D),
    "forward": (1.0, 0.0),
    "forward-inward": (_D, -_D),
    "inward": (0.0, -1.0),
    "backward-inward": (-_D, -_D),
    "backward": (-1.0, 0.0),
    "backward-outward": (-_D, _D),
}
#: realistic sensing (the previous issue's noise figures): the ``[model]`` keys of --noise
NOISE = {
    "imu_noise_rad": 0.002,
    "force_noise_n": 5.0,
    "encoder_noise_rad": 0.001,
    "sensing_delay_ms": 2,
}
#: the results CSV's swept columns (every run's full spec is in its row too)
COLUMNS = ("scenario", "push.time_s", "push.force_n", "duration_s")
OUTPUTS = ("max_stance_slip_m", "steps")


@dataclass(frozen=True)
class Variant:
    """What the matrix is measured with.

    Attributes:
        control: ``[control]`` overrides (key -> value): the controller variant.
        model: ``[model]`` overrides: sensor noise, delay, model errors.
        label: a name for tables and pictures.
    """

    control: tuple[tuple[str, object], ...] = ()
    model: tuple[tuple[str, object], ...] = ()
    label: str = "default controller"


def push_start_s(timing: str, gait: GaitTiming | None = None) -> float:
    """When a push of the row ``timing`` starts [s], on the 1 ms tick grid.

    The third step's single support starts after the initial double support and two
    whole steps; the double-support push is centred in the double support before it.
    """
    if timing == STANDING:
        return STANDING_PUSH_S
    gait = gait or GaitTiming()
    single_start = gait.initial_double_support_s + (PUSHED_STEP - 1) * gait.step_s
    if timing == DOUBLE_SUPPORT:
        start = single_start - 0.5 * (gait.double_support_s + PUSH_DURATION_S)
    else:
        start = single_start + SINGLE_SUPPORT_SHARES[timing] * gait.single_support_s
    return round(start, 3)


def world_direction(direction: str) -> tuple[float, float]:
    """The direction's world (x, y) unit vector, the stance foot (left) facing +x.

    Outward from a left stance foot is the robot's right (-y); inward its left (+y).
    """
    forward, outward = DIRECTIONS[direction]
    return forward, -outward


def cell_spec(
    timing: str,
    direction: str,
    dv_m_s: float,
    mass_kg: float,
    variant: Variant = Variant(),
    after_push_s: float = AFTER_PUSH_S,
) -> dict:
    """The sweep run spec of one push: Δv ``dv_m_s`` in ``direction`` at ``timing``.

    Args:
        timing: a row, one of :data:`TIMINGS`.
        direction: a column, a key of :data:`DIRECTIONS`.
        dv_m_s: velocity change of the push, impulse / mass [m/s].
        mass_kg: the robot's mass [kg].
        variant: the controller and sensor overrides.
        after_push_s: the run ends this long after the push starts [s].
    """
    start = push_start_s(timing)
    force = dv_m_s * mass_kg / PUSH_DURATION_S
    x, y = world_direction(direction)
    spec = {
        "scenario": "stand" if timing == STANDING else "forward",
        "model": "full",
        "seed": 0,
        "basis": "pulse",
        # whole MPC periods: the scenario's duration must be a multiple of T = 0.1 s
        "duration_s": math.ceil(round((start + after_push_s) * 10.0, 6)) / 10.0,
        "push.time_s": start,
        "push.duration_s": PUSH_DURATION_S,
        "push.force_n": [round(force * x, 6) + 0.0, round(force * y, 6) + 0.0, 0.0],
    }
    spec.update({f"control.{key}": value for key, value in variant.control})
    spec.update({f"model.{key}": value for key, value in variant.model})
    return spec


def survived(summary: dict) -> bool:
    """The run completed without falling (to its end, past the walking command's)."""
    return summary["end"] == "completed" and not summary["fell"]


class CachedRuns:
    """Runs batches of specs, reading the rows of runs done before from a results CSV.

    Args:
        run: runs a list of specs, returns their rows in order, and calls its ``on_row``
            argument with (index, row) as each run ends (:func:`sim.sweep.runner.run_specs`).
        path: the results CSV (None: no file, nothing resumed); a row is written to it
            as its run ends, so a matrix stopped midway resumes from every finished run.
    """

    def __init__(self, run: Callable[[list[dict]], list[dict]], path=None):
        self.run = run
        self.ran = 0
        self.file = None
        self.done: dict[str, dict] = {}
        if path is not None:
            sweep = Sweep("push-matrix", "push matrix cells", (), COLUMNS, OUTPUTS)
            self.file = ResultsFile(path, sweep)
            for row in self.file.rows():
                if isinstance(row.get("summary"), dict):
                    self.done[str(row["key"])] = row

    def __call__(self, specs: list[dict]) -> list[dict]:
        """The summaries of ``specs``, in order; a run with none is an error."""
        todo = {}
        for spec in specs:
            key = run_key(spec)
            if key not in self.done:
                todo.setdefault(key, spec)
        batch = list(todo.values())

        failed = {}

        def keep(index: int, row: dict) -> None:
            if row.get("summary") is None:  # not kept: a resume runs it again
                failed[run_key(batch[index])] = row
                return
            if self.file is not None:
                self.file.append(row, batch[index], index)
            self.done[run_key(batch[index])] = row
            self.ran += 1

        if batch:
            self.run(batch, on_row=keep)
        for spec in batch:
            row = failed.get(run_key(spec), {"end": "lost", "error": "no row"})
            if run_key(spec) not in self.done:
                raise RuntimeError(f"run {spec} ended {row['end']}: {row.get('error', '')}")
        return [self.done[run_key(spec)]["summary"] for spec in specs]

    def close(self) -> None:
        """Close the results file."""
        if self.file is not None:
            self.file.close()


def measure(
    cells: list[tuple[str, str]],
    mass_kg: float,
    run: CachedRuns,
    variant: Variant = Variant(),
    iterations: int = 4,
    high_m_s: float = 1.2,
    weaker_shares: tuple[float, ...] = WEAKER_SHARES,
    after_push_s: float = AFTER_PUSH_S,
    log: Callable[[str], None] = lambda line: None,
) -> list[dict]:
    """Largest Δv survived per cell, every cell bisected in the same batches.

    Args:
        cells: (timing, direction) pairs.
        mass_kg: the robot's mass [kg] (Δv = impulse / mass).
        run: runs a batch of specs and returns their summaries.
        variant: controller and sensor overrides.
        iterations: bisection rounds (resolution ``high_m_s`` / 2^iterations).
        high_m_s: the first failed Δv assumed [m/s].
        weaker_shares: shares of each largest Δv run after the bisection.
        after_push_s: each run ends this long after its push starts [s].
        log: where progress lines go.

    Returns:
        One row per cell, in order: ``survived_dv_m_s``, ``failed_dv_m_s`` (the smallest
        fall found; ``high_m_s`` if none), ``weaker_checked_dv_m_s``, ``weaker_fell_dv_m_s``.
    """
    bounds = [[0.0, high_m_s] for _ in cells]  # survived, failed

    def specs(pushes: list[tuple[int, float]]) -> list[dict]:
        return [cell_spec(*cells[i], dv, mass_kg, variant, after_push_s) for i, dv in pushes]

    for round_ in range(iterations):
        pushes = [(i, 0.5 * (s + f)) for i, (s, f) in enumerate(bounds)]
        before = run.ran
        for (i, dv), summary in zip(pushes, run(specs(pushes)), strict=True):
            bounds[i][0 if survived(summary) else 1] = dv
        log(
            f"round {round_ + 1}/{iterations}: {len(pushes)} cells, "
            f"{run.ran - before} runs ({len(pushes) - run.ran + before} from the results file)"
        )
    weaker = [[round(share * s, 4) for share in weaker_shares] if s else [] for s, _ in bounds]
    checks = [(i, dv) for i, dvs in enumerate(weaker) for dv in dvs]
    before = run.ran
    outcomes = [survived(summary) for summary in run(specs(checks))] if checks else []
    log(f"weaker pushes: {len(checks)} checks, {run.ran - before} runs")
    rows = []
    for i, ((timing, direction), (ok, failed)) in enumerate(zip(cells, bounds, strict=True)):
        rows.append(
            {
                "timing": timing,
                "direction": direction,
                "push_time_s": push_start_s(timing),
                "survived_dv_m_s": round(ok, 6),
                "survived_impulse_n_s": round(ok * mass_kg, 3),
                "failed_dv_m_s": round(failed, 6),
                "weaker_checked_dv_m_s": weaker[i],
                "weaker_fell_dv_m_s": [
                    dv
                    for (j, dv), good in zip(checks, outcomes, strict=True)
                    if j == i and not good
                ],
            }
        )
    return rows


def markdown(rows: list[dict], variant: Variant, high_m_s: float) -> str:
    """The matrix as a table: rows the timings, columns the directions, Δv in m/s."""
    timings = [t for t in TIMINGS if any(r["timing"] == t for r in rows)]
    directions = [d for d in DIRECTIONS if any(r["direction"] == d for r in rows)]
    lines = [
        f"Push matrix, {variant.label}: largest Δv survived [m/s] (impulse / mass), "
        f"{PUSH_DURATION_S:g} s pushes on the base; † a weaker check fell, ≥ the top tried.",
        "",
        "| timing | " + " | ".join(directions) + " |",
        "|---|" + "---|" * len(directions),
    ]
    for timing in timings:
        cells = []
        for direction in directions:
            row = next(
                (r for r in rows if r["timing"] == timing and r["direction"] == direction), None
            )
            if row is None:
                cells.append("")
                continue
            top = "≥ " if row["failed_dv_m_s"] >= high_m_s else ""
            mark = " †" if row["weaker_fell_dv_m_s"] else ""
            cells.append(f"{top}{row['survived_dv_m_s']:.3f}{mark}")
        lines.append(f"| {timing} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
