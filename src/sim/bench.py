"""``python -m sim bench``: the paper's Tables 1-4 and a horizon-scaling table, measured.

Everything runs in one process on the LIPM (the paper's own simulation), the repeats
interleaved across the bases (``sim.benchmark.measure``). Outputs: the Bench JSON rows
of DESIGN.md, a markdown report on stdout, and PNG figures next to the markdown file
(``recordings/bench/`` by default) when matplotlib is installed.
"""

import json
import os
import platform
import sys
import time
from pathlib import Path

from sim.benchmark import plots, report
from sim.benchmark.cases import HORIZONS, QUICK_HORIZONS, scaling_cases, table_cases
from sim.benchmark.measure import measure, stderr_progress
from sim.benchmark.rows import build_rows
from sim.errors import BadInput, NotAvailable

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_PLOT_DIR = REPO_ROOT / "recordings" / "bench"
TABLE_REPEATS = 20
SCALING_REPEATS = 5
SCALING_BUDGET_S = 8.0  # wall time after which a scaling case is not repeated
SCALING_TIMEOUT_S = 10.0  # a scaling run still going after this is abandoned
QUICK_TIMEOUT_S = 3.0


def _check_writable(path: Path | None) -> None:
    if path is not None:
        from sim.run import check_writable

        check_writable(Path(path))


def run(quick: bool = False, progress=stderr_progress) -> tuple[list, list[dict], dict]:
    """Measure every table; returns the pools, the rows and the run's settings."""
    table_repeats = 1 if quick else TABLE_REPEATS
    scaling_repeats = 1 if quick else SCALING_REPEATS
    horizons = QUICK_HORIZONS if quick else HORIZONS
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
    if progress is stderr_progress and sys.stderr.isatty():
        sys.stderr.write("\n")
    pools = list(tables.values()) + list(scaling.values())
    settings = {
        "table_repeats": table_repeats,
        "scaling_repeats": scaling_repeats,
        "scaling_budget_s": SCALING_BUDGET_S,
        "scaling_timeout_s": QUICK_TIMEOUT_S if quick else SCALING_TIMEOUT_S,
        "horizons": list(horizons),
        "wall_time_s": time.perf_counter() - start,
        "machine": (
            f"{platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}"
        ),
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
        "medians shown. Error = velocity error in the steady window 1.6-4.0 s (DESIGN.md). "
        f"Machine: {settings['machine']}; wall time {settings['wall_time_s']:.1f} s."
    )


def main(
    model: str = "lipm",
    json_path: Path | str | None = None,
    markdown_path: Path | str | None = None,
    quick: bool = False,
) -> int:
    """Run the benchmark and write its outputs; returns the exit code.

    Args:
        model: ``lipm``; ``full`` is not available yet.
        json_path: write the rows (a JSON list) here.
        markdown_path: write the markdown report here; the PNGs go beside it.
        quick: one repeat, horizons 16 and 32 only (checks the structure, seconds).
    """
    if model == "full":
        raise NotAvailable(
            "bench --model full: the full robot does not walk yet; run `python -m sim bench "
            "--model lipm` (the paper's own LIPM simulation)"
        )
    if model != "lipm":
        raise BadInput(f"unknown model {model!r}; choose from lipm, full")
    json_path = None if json_path is None else Path(json_path)
    markdown_path = None if markdown_path is None else Path(markdown_path)
    for path in (json_path, markdown_path):
        _check_writable(path)

    pools, rows, settings = run(quick)
    text = report.markdown(rows, _header(settings, quick))
    print(text)
    if markdown_path is not None:
        markdown_path.write_text(text)
    if json_path is not None:
        json_path.write_text(json.dumps(rows, indent=2) + "\n")
    plot_dir = markdown_path.parent if markdown_path is not None else DEFAULT_PLOT_DIR
    if plots.available():
        written = plots.write_all(pools, rows, plot_dir)
        print(f"plots: {', '.join(str(p) for p in written)}", file=sys.stderr)
    else:
        print(
            "plots skipped: matplotlib is not installed (pip install 'sim[plots]')", file=sys.stderr
        )
    return 0
