"""``python -m sim sweep SPEC.toml``: run a sweep on Ray, resume it, write its report.

Exit codes: 0 every run has a row and completed; 1 some run fell, failed or timed out
(their rows say how), or the sweep was interrupted; 2 bad input, or Ray is not
installed.
"""

import argparse
from pathlib import Path

from sim.errors import BadInput
from sim.progress import Lines


def parser() -> argparse.ArgumentParser:
    """The sweep command's options."""
    p = argparse.ArgumentParser(
        prog="python -m sim sweep",
        description="Run many scenario variants as Ray tasks; rows go to a CSV file as they "
        "end, and running the same command again resumes (runs are keyed by their spec).",
    )
    p.add_argument("spec", type=Path, help="the sweep file (TOML; see sweeps/*.toml)")
    p.add_argument(
        "--address",
        default=None,
        help="join this Ray cluster (auto, host:6379, ray://host:10001); default: start Ray "
        "here with one worker a core",
    )
    p.add_argument("--workers", type=int, default=None, help="runs at a time (default: CPUs)")
    p.add_argument(
        "--results",
        type=Path,
        default=None,
        help="the results CSV (default results/<spec name>.csv); the report goes beside it",
    )
    p.add_argument(
        "--timeout-s", type=float, default=None, help="per-run time limit [s] (default the spec's)"
    )
    p.add_argument("--dry-run", action="store_true", help="list the runs and their keys only")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    args = parser().parse_args(argv)
    from sim.sweep import report, runner
    from sim.sweep import spec as specs
    from sim.sweep.keys import run_key
    from sim.sweep.results import ResultsFile

    sweep = specs.load(args.spec)
    if args.workers is not None and args.workers < 1:
        raise BadInput("--workers must be at least 1")
    if args.timeout_s is not None and args.timeout_s <= 0:
        raise BadInput("--timeout-s must be positive")
    if args.dry_run:
        for index, run in enumerate(sweep.runs):
            print(index, run_key(run), {f: run.get(f) for f in sweep.varied})
        return 0
    runner.import_ray()  # before anything is written: exit 2 if Ray is missing
    path = args.results or Path("results") / f"{sweep.name}.csv"
    results = ResultsFile(path, sweep)
    outcome = None
    log = Lines("sweep")
    try:
        outcome = runner.run_sweep(
            sweep,
            results,
            address=args.address,
            workers=args.workers,
            timeout_s=args.timeout_s,
            log=log,
        )
    finally:
        log.close()
        md, png = report.write(sweep, results.rows(), path)
        print(f"results: {path}; summary: {md}" + (f"; plot: {png}" if png else ""))
    rows = report.sweep_rows(sweep, results.rows())
    failed = sum(r["end"] != "completed" for r in rows)
    print(
        f"{len(rows)} of {outcome.total} runs have a row ({outcome.skipped} from before, "
        f"{outcome.ran} now in {outcome.wall_s:.1f} s on {outcome.workers} workers); "
        f"{failed} did not complete"
    )
    return 0 if failed == 0 and len(rows) == outcome.total else 1
