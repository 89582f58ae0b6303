"""``python -m sim robustness --matrix``: the push matrix's options, its run and its outputs.

The matrix (:mod:`sim.bench.push_matrix`) for one controller variant (``--control
KEY=VALUE``, repeated: ``[control]`` overrides) and sensor variant (``--noise``, or
``--model KEY=VALUE``), printed as a table; ``--json`` writes its cells, ``--picture``
its heat map (:mod:`sim.bench.matrix_plot`), ``--results`` is the sweep results CSV the
runs are appended to and resumed from.
"""

import argparse
import sys
import time
import tomllib
from pathlib import Path

from sim.bench import push_matrix as matrix
from sim.errors import BadInput


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The matrix's options on the robustness parser."""
    group = parser.add_argument_group("push matrix (--matrix)")
    group.add_argument("--matrix", action="store_true", help="measure the standard push matrix")
    group.add_argument(
        "--control",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a [control] override of the controller variant (repeat for more)",
    )
    group.add_argument(
        "--model",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a [model] override (sensor noise, delay, model errors; repeat for more)",
    )
    group.add_argument(
        "--noise",
        action="store_true",
        help="realistic sensing: " + ", ".join(f"{k} = {v:g}" for k, v in matrix.NOISE.items()),
    )
    group.add_argument(
        "--rows",
        default=",".join(matrix.TIMING_KEYS),
        help=f"timings measured, of {','.join(matrix.TIMING_KEYS)} (default all)",
    )
    group.add_argument(
        "--directions",
        default=",".join(matrix.DIRECTIONS),
        help="directions measured (default all eight)",
    )
    group.add_argument(
        "--high", type=float, default=1.2, help="first failed Δv assumed [m/s] (default 1.2)"
    )
    group.add_argument(
        "--weaker",
        default=",".join(f"{share:g}" for share in matrix.WEAKER_SHARES),
        help="shares of each largest Δv run after the bisection (default 0.5,0.75,0.9; "
        "none: no checks)",
    )
    group.add_argument(
        "--results",
        type=Path,
        default=Path("results/push-matrix.csv"),
        help="the sweep results CSV (appended, and resumed from)",
    )
    group.add_argument("--picture", type=Path, default=None, help="write the heat map (PNG)")
    group.add_argument("--label", default=None, help="the variant's name in tables and pictures")


def overrides(items: list[str], table: str) -> tuple[tuple[str, object], ...]:
    """``KEY=VALUE`` strings as (key, value); a value is TOML (``true``, ``2.5``) or text."""
    out = []
    for item in items:
        key, equals, text = item.partition("=")
        if not equals or not key.strip():
            raise BadInput(f"--{table} {item!r}: write KEY=VALUE")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        out.append((key.strip(), value))
    return tuple(out)


def variant_of(args: argparse.Namespace) -> matrix.Variant:
    """The controller and sensor variant the options ask for, checked like a scenario file."""
    from sim.sweep.task import build

    control = overrides(args.control, "control")
    model = dict(matrix.NOISE) if args.noise else {}
    model.update(overrides(args.model, "model"))
    parts = [", ".join(f"{k}={v}" for k, v in control) or "default controller"]
    if model:
        parts.append("noise" if args.noise and len(model) == len(matrix.NOISE) else str(model))
    variant = matrix.Variant(control, tuple(model.items()), args.label or "; ".join(parts))
    for timing in (matrix.TIMINGS[0], matrix.STANDING):
        build(matrix.cell_spec(timing, "forward", 0.1, 90.0, variant))  # a bad key: exit 2
    return variant


def weaker_shares(text: str) -> tuple[float, ...]:
    """``--weaker``: comma-separated shares in (0, 1), or ``none``."""
    if text.strip() in ("", "none"):
        return ()
    try:
        shares = tuple(float(part) for part in text.split(","))
    except ValueError:
        raise BadInput(f"--weaker {text!r}: give shares such as 0.5,0.75,0.9, or none") from None
    if not all(0.0 < share < 1.0 for share in shares):
        raise BadInput(f"--weaker {text!r}: each share must be in (0, 1)")
    return shares


def cells_of(args: argparse.Namespace) -> list[tuple[str, str]]:
    """The (timing, direction) cells the options ask for."""
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    directions = [d.strip() for d in args.directions.split(",") if d.strip()]
    for name, given, known in (
        ("--rows", rows, matrix.TIMING_KEYS),
        ("--directions", directions, matrix.DIRECTIONS),
    ):
        unknown = [g for g in given if g not in known]
        if unknown or not given:
            raise BadInput(f"{name}: unknown {unknown}; choose from {', '.join(known)}")
    return [(matrix.TIMING_KEYS[r], d) for r in rows for d in directions]


def main(args: argparse.Namespace, run) -> dict:
    """Measure the matrix with ``run`` (a batch runner); print it, write what was asked.

    Returns:
        The JSON object written by ``--json``: label, overrides, cells, wall time.
    """
    from sim.robot.model import load_robot

    variant = variant_of(args)
    cells = cells_of(args)
    if args.picture is not None:
        from sim.bench.plots import available

        if not available():
            raise BadInput("--picture needs matplotlib (pip install matplotlib)")
    weaker = weaker_shares(args.weaker)
    mass_kg = load_robot().mass_kg
    log = lambda line: print(f"[{time.strftime('%H:%M:%S')}] {line}", file=sys.stderr)  # noqa: E731
    log(
        f"push matrix, {variant.label}: {len(cells)} cells, {args.iterations} rounds; "
        f"rows to {args.results}"
    )
    start = time.perf_counter()
    runs = matrix.CachedRuns(run, args.results)
    try:
        rows = matrix.measure(
            cells, mass_kg, runs, variant, args.iterations, args.high, weaker, log=log
        )
    finally:
        runs.close()
    wall_s = time.perf_counter() - start
    print(matrix.markdown(rows, variant, args.high))
    print(f"\n({wall_s:.0f} s, {runs.ran} runs, the rest read from {args.results})")
    result = {
        "label": variant.label,
        "control": dict(variant.control),
        "model": dict(variant.model),
        "high_m_s": args.high,
        "iterations": args.iterations,
        "mass_kg": mass_kg,
        "wall_s": wall_s,
        "runs": runs.ran,
        "cells": rows,
    }
    if args.picture is not None:
        from sim.bench.matrix_plot import draw

        draw([(variant.label, rows, args.high)], args.picture)
    return result
