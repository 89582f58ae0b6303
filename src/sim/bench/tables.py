"""``python -m sim bench``: the paper's Tables 1-4 and a horizon-scaling table, measured.

Everything runs in one process, the repeats interleaved across the bases
(``sim.bench.measure``), on the LIPM (``--model lipm``, the paper's own simulation)
or on Talos in MuJoCo (``--model full``: Tables 1-4 only, with the robot's own columns;
the horizon scaling is a property of the QP and is measured on the LIPM). Outputs: the
Bench JSON rows of docs/interfaces.md, a markdown report on stdout, and PNG figures next to the
markdown file (by default in ``recordings/bench/`` under the working directory; the full
model's named ``full_*``) when matplotlib is installed. The paper is described in
docs/model.md.
"""

import json
import os
import platform
import sys
import time
from pathlib import Path

from sim import files
from sim.bench import plots, report
from sim.bench.cases import HORIZONS, QUICK_HORIZONS, scaling_cases, table_cases
from sim.bench.measure import bench_task, measure
from sim.bench.rows import build_rows
from sim.errors import BadInput
from sim.progress import Lines
from sim.recording.outputs import output_dir

#: Where the plots go without ``--markdown``, under :func:`~sim.recording.outputs.output_dir`.
PLOT_SUBDIR = "bench"
TABLE_REPEATS = 20
SCALING_REPEATS = 10
SCALING_BUDGET_S = 8.0  # wall time after which a scaling case is not repeated
SCALING_TIMEOUT_S = 10.0  # a scaling run still going after this is abandoned
QUICK_TIMEOUT_S = 3.0
# full model: ~3 s wall per 6 s run, 12 runs per repeat (Table 4's two controllers share
# a run); the errors need one run (deterministic), the solve times get the repeats
FULL_TABLE_REPEATS = 10
FULL_BUDGET_S = 480.0  # no repeat is started that would end later (under 10 min in all)
FULL_QUICK_TABLES = ("4",)  # both controllers
FULL_QUICK_DURATION_S = 2.0
SCALING_NOTE_FULL = (
    "Not run on the full robot: the horizon scaling is a property of the QP, measured on the "
    "LIPM (`python -m sim bench --model lipm`)."
)


def _workers(workers: int) -> str:
    if workers == 1:
        return "the runs one after the other in one process"
    return f"the runs as sweep tasks on Ray, {workers} at a time (timings with them all busy)"


def _check_writable(path: Path | None) -> None:
    if path is not None:
        files.check_writable(Path(path))


def _machine() -> str:
    load = (
        f", load average {os.getloadavg()[0]:.1f} at the end" if hasattr(os, "getloadavg") else ""
    )
    return f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}{load}"


def _end_progress(progress) -> None:
    close = getattr(progress, "close", None)
    if close is not None:
        close()


def sweep_runner(workers: int | None = None, address: str | None = None):
    """How the full model's repeats run: through the sweep engine on Ray, or here.

    Args:
        workers: Ray tasks at a time (None: the CPUs Ray has; 1, or Ray not installed:
            in this process, one run after the other).
        address: a Ray cluster's address (None: start Ray on this machine).

    Returns:
        (run_batch, stop, workers): ``run_batch`` for :func:`sim.bench.measure.measure`
        (None: in this process); ``stop`` shuts down the Ray this started; ``workers``
        the tasks at a time (1 without Ray).
    """
    from sim.sweep import runner

    try:
        import ray
    except ImportError:
        ray = None
    if workers == 1 or ray is None:
        if address is not None:
            runner.import_ray()  # says how to install it
            raise BadInput("--address needs more than one worker")
        return None, lambda: None, 1
    started = runner.start_ray(address, workers)
    at_a_time = workers or int(ray.cluster_resources().get("CPU", 1))

    def run_batch(specs: list[dict]) -> list[dict]:
        return runner.run_specs(specs, workers=workers, task=bench_task)

    return run_batch, (ray.shutdown if started else lambda: None), at_a_time


def run_full(
    quick: bool = False,
    progress=None,
    workers: int | None = None,
    address: str | None = None,
) -> tuple[list, list[dict], dict]:
    """Tables 1-4 on Talos in MuJoCo; returns the pools, the rows and the run's settings.

    ``quick``: Table 4 only (both controllers), one run per basis of 2 s. ``workers`` and
    ``address``: see :func:`sweep_runner` (each repeat is one batch of sweep tasks).
    """
    cases = (
        table_cases("full", FULL_QUICK_TABLES, FULL_QUICK_DURATION_S)
        if quick
        else table_cases("full")
    )
    repeats = 1 if quick else FULL_TABLE_REPEATS
    progress = Lines("bench (full model)") if progress is None else progress
    start = time.perf_counter()
    run_batch, stop, at_a_time = sweep_runner(workers, address)
    try:
        pools = measure(
            cases, repeats, total_budget_s=FULL_BUDGET_S, progress=progress, run_batch=run_batch
        )
    finally:
        stop()
    pools = list(pools.values())
    _end_progress(progress)
    settings = {
        "model": "full",
        "table_repeats": min(p.repeats for p in pools),
        "requested_repeats": repeats,
        "budget_s": FULL_BUDGET_S,
        "duration_s": FULL_QUICK_DURATION_S if quick else None,
        "wall_time_s": time.perf_counter() - start,
        "workers": at_a_time,
        "machine": _machine(),
    }
    return pools, build_rows(pools), settings


def run(quick: bool = False, progress=None) -> tuple[list, list[dict], dict]:
    """Measure every table on the LIPM; returns the pools, the rows and the run's settings."""
    table_repeats = 1 if quick else TABLE_REPEATS
    scaling_repeats = 1 if quick else SCALING_REPEATS
    horizons = QUICK_HORIZONS if quick else HORIZONS
    progress = Lines("bench") if progress is None else progress
    start = time.perf_counter()
    tables = measure(table_cases(), table_repeats, progress=progress)
    scaling = measure(
        scaling_cases(horizons),
        scaling_repeats,
        budget_s=SCALING_BUDGET_S,
        keep_trajectories=False,
        timeout_s=QUICK_TIMEOUT_S if quick else SCALING_TIMEOUT_S,
        progress=progress,
    )
    _end_progress(progress)
    pools = list(tables.values()) + list(scaling.values())
    settings = {
        "model": "lipm",
        "table_repeats": table_repeats,
        "scaling_repeats": scaling_repeats,
        "scaling_budget_s": SCALING_BUDGET_S,
        "scaling_timeout_s": QUICK_TIMEOUT_S if quick else SCALING_TIMEOUT_S,
        "horizons": list(horizons),
        "wall_time_s": time.perf_counter() - start,
        "machine": _machine(),
    }
    return pools, build_rows(pools), settings


def _header(settings: dict, quick: bool) -> str:
    return (
        "## Benchmark: basis-function MPC on the LIPM (`python -m sim bench"
        + (" --quick" if quick else "")
        + "`)\n\n"
        f"Tables 1-4: {settings['table_repeats']} closed-loop runs per row, interleaved across "
        f"the bases, every solve pooled (60 per run). Scaling: up to {settings['scaling_repeats']} "
        f"runs per row (none after {settings['scaling_budget_s']:g} s of runs; a run is abandoned "
        f"after {settings['scaling_timeout_s']:g} s). Solve = proxsuite "
        "calls only (the position QP; for the orientation rows the yaw QP); cycle = build + both "
        "QPs, the whole MPC step. Time saving = (median - pulse median) / pulse median, from the "
        "medians shown. Error = velocity error in the steady window 1.6-4.0 s "
        "(docs/interfaces.md). "
        f"Machine: {settings['machine']}; wall time {settings['wall_time_s']:.1f} s."
    )


def _header_full(settings: dict, quick: bool) -> str:
    shortened = (
        f" Quick: Table 4 only, scenarios cut to {settings['duration_s']:g} s."
        if settings["duration_s"]
        else ""
    )
    return (
        "## Benchmark: basis-function MPC on the full robot, Talos in MuJoCo "
        "(`python -m sim bench --model full" + (" --quick" if quick else "") + "`)\n\n"
        f"Tables 1-4: {settings['table_repeats']} closed-loop runs per row (of "
        f"{settings['requested_repeats']} asked; none started past {settings['budget_s']:g} s), "
        "interleaved across the bases, every solve pooled (10 per simulated second); the "
        "orientation rows come from the Table 4 runs. The generator re-plans at 10 Hz from its own "
        "reference state, the stabiliser and the whole-body IK close the loop at 1 kHz. "
        "Solve = proxsuite calls only (the position QP; for the orientation rows the yaw QP); "
        "cycle = build + both QPs. Time saving = (median - pulse median) / pulse median. "
        "Error = velocity error of the measured CoM in the measured heading frame from 1.6 s "
        "to the command's end (docs/interfaces.md); it and the robot's columns come from the "
        "first run "
        "(runs are deterministic). "
        "Realtime × = simulated / wall time of the loop (median over runs); IK tick = "
        "whole-body IK per 1 kHz tick (median over all ticks); worst ZMP margin = least "
        "distance of the measured ZMP inside the support polygon (negative: outside); stance "
        "slip = largest drift of a planned-stance sole; tilt = largest base tilt."
        f"{shortened} Machine: {settings['machine']}; wall time {settings['wall_time_s']:.1f} s, "
        f"{_workers(settings['workers'])}."
    )


def main(
    model: str = "lipm",
    json_path: Path | str | None = None,
    markdown_path: Path | str | None = None,
    quick: bool = False,
    workers: int | None = None,
    address: str | None = None,
) -> int:
    """Run the benchmark and write its outputs; returns the exit code.

    Args:
        model: ``lipm`` (the paper's LIPM simulation) or ``full`` (Talos in MuJoCo; no
            scaling table).
        json_path: write the rows (a JSON list) here.
        markdown_path: write the markdown report here; the PNGs go beside it.
        quick: one repeat; lipm: horizons 16 and 32 only; full: Table 4 only, 2 s runs
            (checks the structure, seconds).
        workers: full model: sweep tasks at a time on Ray (None: the CPUs Ray has; 1, or
            Ray not installed: one run after the other in this process).
        address: full model: a running Ray cluster's address (None: start Ray here).

    A run in which the robot falls is reported in its row (``fell``); the exit code is
    still 0: the benchmark itself completed.
    """
    if model not in ("lipm", "full"):
        raise BadInput(f"unknown model {model!r}; choose from lipm, full")
    if model != "full" and (workers not in (None, 1) or address is not None):
        raise BadInput(
            "--workers and --address are for --model full (the LIPM rows time one process)"
        )
    if workers is not None and workers < 1:
        raise BadInput(f"--workers must be at least 1, got {workers}")
    json_path = None if json_path is None else Path(json_path)
    markdown_path = None if markdown_path is None else Path(markdown_path)
    for path in (json_path, markdown_path):
        _check_writable(path)

    if model == "full":
        pools, rows, settings = run_full(quick, workers=workers, address=address)
        text = report.markdown(rows, _header_full(settings, quick), SCALING_NOTE_FULL)
    else:
        pools, rows, settings = run(quick)
        text = report.markdown(rows, _header(settings, quick))
    print(text)
    if markdown_path is not None:
        markdown_path.write_text(text)
    if json_path is not None:
        json_path.write_text(json.dumps(rows, indent=2) + "\n")
    plot_dir = markdown_path.parent if markdown_path is not None else output_dir() / PLOT_SUBDIR
    if plots.available():
        written = plots.write_all(pools, rows, plot_dir, "full_" if model == "full" else "")
        print(f"plots: {', '.join(str(p) for p in written)}", file=sys.stderr)
    else:
        print(
            "plots skipped: matplotlib is not installed (pip install 'sim[plots]')", file=sys.stderr
        )
    return 0
