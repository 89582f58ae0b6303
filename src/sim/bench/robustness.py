"""``python -m sim robustness``: the pushes Talos survives and the model errors it walks with.

Pushes: walking forward at 0.2 m/s, a 0.1 s push on the base at mid single support of
the third step (t = 2.75 s, standing on the left foot). For each direction the largest
force survived is found by bisection, with the stabiliser alone, with the stabiliser and
the step adjustment (the swing foot moved by the DCM error, the default), with the
stabiliser and re-planning from the measured state, and without the stabiliser.
Survival is not monotonic in the force, so half, three quarters and 90 % of each
largest force are run too, and a row says when one of them fell. Model errors: the
forward walk with a heavier or lighter torso, less friction, noisy and late sensors.
Each bisection round (one force per direction and controller), the weaker checks and the
model errors are one batch each of sweep runs (sim.sweep.runner.run_specs): Ray tasks
when Ray is installed (``--workers``, ``--address``), else one after the other here.
The runs are deterministic: the tables are the same either way.
"""

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from sim import scenario as scenarios
from sim.bench import matrix_cli
from sim.controller.config import ControlConfig
from sim.errors import BadInput
from sim.planner.basis_choice import BasisChoice
from sim.progress import Lines
from sim.runs.results import summarise
from sim.world.perturbations import ModelErrors, Push

PUSH_TIME_S = 2.75
PUSH_DURATION_S = 0.1
#: after the bisection, these shares of the largest force survived are run as well
WEAKER_SHARES = (0.5, 0.75, 0.9)
DIRECTIONS = {
    "left": (0.0, 1.0),
    "right": (0.0, -1.0),
    "forward": (1.0, 0.0),
    "backward": (-1.0, 0.0),
}
CONTROLLERS = {
    "stabiliser": (True, ControlConfig(step_dcm_gain=0.0)),
    "stabiliser + step adjustment": (True, ControlConfig()),
    "stabiliser + re-planning": (
        True,
        ControlConfig(replan_dcm_threshold_m=0.05, step_dcm_gain=0.0),
    ),
    "no stabiliser": (False, ControlConfig(step_dcm_gain=0.0)),
}
MODEL_ERRORS = {
    "nominal": ModelErrors(),
    "torso mass +10 %": ModelErrors(torso_mass_scale=1.1),
    "torso mass -10 %": ModelErrors(torso_mass_scale=0.9),
    "friction 0.5": ModelErrors(friction=0.5),
    "IMU 0.002 rad + F/T 5 N noise": ModelErrors(imu_noise_rad=0.002, force_noise_n=5.0),
    "encoder noise 0.001 rad": ModelErrors(encoder_noise_rad=0.001),
    "sensing delay 1 ms": ModelErrors(sensing_delay_ms=1),
    "sensing delay 2 ms": ModelErrors(sensing_delay_ms=2),
}


def walk(force_n: tuple[float, float, float], controller: str, errors: ModelErrors) -> dict:
    """One forward walk with a push (zero force: none) and model errors; its summary."""
    from sim.controller.stabiliser import StabiliserConfig
    from sim.runs.full import simulate_full

    stabilised, control = CONTROLLERS[controller]
    scenario = dataclasses.replace(
        scenarios.load("forward"),
        pushes=(Push(PUSH_TIME_S, PUSH_DURATION_S, force_n),) if any(force_n) else (),
        model_errors=errors,
        control=control,
    )
    result = simulate_full(
        scenario, BasisChoice("pulse").build(16), "pulse", StabiliserConfig(enabled=stabilised)
    )
    return summarise(result)


def walk_spec(
    force_n: tuple[float, float, float],
    controller: str,
    errors: ModelErrors,
    duration_s: float | None = None,
) -> dict:
    """The sweep run spec of :func:`walk`: the same scenario, built from TOML edits.

    Args:
        force_n: the push [N] (zero: none).
        controller: a key of :data:`CONTROLLERS`.
        errors: the model errors.
        duration_s: simulated time [s] (None: the forward scenario's).
    """
    stabilised, control = CONTROLLERS[controller]
    spec = {"scenario": "forward", "model": "full", "seed": 0, "basis": "pulse"}
    spec["stabiliser"] = stabilised
    default_control, default_errors = ControlConfig(), ModelErrors()
    for field in dataclasses.fields(ControlConfig):
        if getattr(control, field.name) != getattr(default_control, field.name):
            spec[f"control.{field.name}"] = getattr(control, field.name)
    for field in dataclasses.fields(ModelErrors):
        if getattr(errors, field.name) != getattr(default_errors, field.name):
            spec[f"model.{field.name}"] = getattr(errors, field.name)
    if any(force_n):
        spec["push.time_s"] = PUSH_TIME_S
        spec["push.duration_s"] = PUSH_DURATION_S
        spec["push.force_n"] = list(force_n)
    if duration_s is not None:
        spec["duration_s"] = duration_s
    return spec


def sequential(specs: list[dict], on_row=None) -> list[dict]:
    """Run specs one after the other in this process (the default ``run`` below).

    ``on_row(index, row)`` is called as each run ends (:func:`sim.sweep.runner.run_specs`).
    """
    from sim.sweep.runner import run_specs

    return run_specs(specs, use_ray=False, on_row=on_row)


def _summaries(specs: list[dict], run) -> list[dict]:
    """The summaries of a batch of specs run by ``run``; a run with none is an error."""
    rows = run(specs)
    for spec, row in zip(specs, rows, strict=True):
        if row.get("summary") is None:
            raise RuntimeError(f"run {spec} ended {row['end']}: {row.get('error', '')}")
    return [row["summary"] for row in rows]


def bisect(
    pairs: list[tuple[str, str]],
    iterations: int = 6,
    high_n: float = 800.0,
    run=sequential,
    duration_s: float | None = None,
    log=lambda line: None,
) -> list[dict]:
    """Largest push survived per (direction, controller), all pairs bisected together.

    Each round runs one candidate force per pair as one batch (the pairs are
    independent); the next round's forces follow from that batch's falls. The weaker
    checks (:data:`WEAKER_SHARES` of each largest force) are one more batch.

    Args:
        pairs: (a key of :data:`DIRECTIONS`, a key of :data:`CONTROLLERS`) each.
        iterations: bisection rounds.
        high_n: the first failed force assumed [N].
        run: runs a list of specs, returns their rows in order
            (:func:`sim.sweep.runner.run_specs`).
        duration_s: simulated time of each run [s] (None: the forward scenario's).
        log: where progress lines go.

    Returns:
        One row per pair, in order: the largest force survived, the first failed, and the
        weaker forces checked and fallen at.
    """
    bounds = [[0.0, high_n] for _ in pairs]  # survived, failed

    def specs(forces: list[tuple[int, float]]) -> list[dict]:
        out = []
        for i, force in forces:
            dx, dy = DIRECTIONS[pairs[i][0]]
            out.append(
                walk_spec((dx * force, dy * force, 0.0), pairs[i][1], ModelErrors(), duration_s)
            )
        return out

    for round_ in range(iterations):
        forces = [(i, 0.5 * (s + f)) for i, (s, f) in enumerate(bounds)]
        for (i, force), summary in zip(forces, _summaries(specs(forces), run), strict=True):
            bounds[i][1 if summary["fell"] else 0] = force
        log(f"[{round_ + 1}/{iterations}] bisection rounds: {len(forces)} runs done")
    # survival is not monotonic in the force: check that weaker pushes are survived too
    weaker = [[round(share * s, 1) for share in WEAKER_SHARES] if s else [] for s, _ in bounds]
    checks = [(i, force) for i, forces in enumerate(weaker) for force in forces]
    fell = [summary["fell"] for summary in _summaries(specs(checks), run)]
    log(f"weaker pushes: {len(checks)} runs done")
    rows = []
    for i, ((direction, controller), (survived, failed)) in enumerate(
        zip(pairs, bounds, strict=True)
    ):
        rows.append(
            {
                "direction": direction,
                "controller": controller,
                "survived_n": survived,
                "survived_impulse_n_s": survived * PUSH_DURATION_S,
                "failed_n": failed,
                "weaker_checked_n": weaker[i],
                "weaker_fell_n": [
                    force for (j, force), f in zip(checks, fell, strict=True) if j == i and f
                ],
            }
        )
    return rows


def largest_push(
    direction: str, controller: str, high_n: float = 800.0, iterations: int = 6
) -> dict:
    """Bisection on the force magnitude; returns the largest survived and the first failed."""
    return bisect([(direction, controller)], iterations, high_n)[0]


def model_error_rows(labels: list[str], run=sequential) -> list[dict]:
    """The forward walk under each model error of ``labels`` (keys of :data:`MODEL_ERRORS`).

    Args:
        labels: the cases.
        run: runs a list of specs, returns their rows in order (one batch).
    """
    specs = [walk_spec((0.0, 0.0, 0.0), "stabiliser", MODEL_ERRORS[label]) for label in labels]
    return [
        {
            "case": label,
            "walks": not summary["fell"],
            "end": summary["end"],
            "fell_at_s": summary.get("fell_at_s"),
            "velocity_error_pct": summary["velocity_error_pct"][0],
            "max_stance_slip_mm": 1e3 * summary["max_stance_slip_m"],
            "max_tilt_deg": summary["max_tilt_deg"],
        }
        for label, summary in zip(labels, _summaries(specs, run), strict=True)
    ]


def model_error_row(label: str) -> dict:
    """The forward walk under one model error."""
    return model_error_rows([label])[0]


def markdown(pushes: list[dict], errors: list[dict]) -> str:
    """The two tables."""
    lines = [
        f"Pushes: {PUSH_DURATION_S:g} s on the base at t = {PUSH_TIME_S:g} s (mid single "
        "support, on the left foot), walking forward at 0.2 m/s. Largest impulse survived "
        "(N·s; the force in N):",
        "",
        "| direction | " + " | ".join(CONTROLLERS) + " |",
        "|---|" + "---|" * len(CONTROLLERS),
    ]
    for direction in DIRECTIONS:
        cells = []
        for controller in CONTROLLERS:
            row = next(
                r for r in pushes if r["direction"] == direction and r["controller"] == controller
            )
            mark = " †" if row["weaker_fell_n"] else ""
            cells.append(f"{row['survived_impulse_n_s']:.1f} ({row['survived_n']:.0f} N){mark}")
        lines.append(f"| {direction} | " + " | ".join(cells) + " |")
    shares = ", ".join(f"{share:g}" for share in WEAKER_SHARES)
    lines += [
        "",
        f"Each largest force was checked by running {shares} of it as well; † marks a row "
        "where one of those weaker pushes was a fall (survival is not monotonic in force).",
    ]
    lines += [
        "",
        "Model errors (forward, stabiliser on):",
        "",
        "| case | walks | v_x error % | max stance slip mm | max tilt deg |",
        "|---|---|---|---|---|",
    ]
    for row in errors:
        walks = "yes" if row["walks"] else f"no (fell at {row['fell_at_s']:.2f} s)"
        lines.append(
            f"| {row['case']} | {walks} | {row['velocity_error_pct']:+.1f} | "
            f"{row['max_stance_slip_mm']:.1f} | {row['max_tilt_deg']:.1f} |"
        )
    return "\n".join(lines)


def batch_runner(workers: int | None = None, address: str | None = None):
    """How :func:`main` runs a batch: Ray tasks when Ray is importable and ``workers`` != 1.

    Args:
        workers: tasks at a time (None: the CPUs Ray has; 1: in-process, no Ray).
        address: a Ray cluster's address (None: start Ray on this machine).

    Returns:
        (run, stop): ``run`` takes a list of specs (and ``on_row``, called with each row
        as it arrives) and returns their rows in order;
        ``stop`` shuts down the Ray this started (a no-op otherwise).
    """
    from sim.sweep import runner

    try:
        import ray  # noqa: F401
    except ImportError:
        ray = None
    if workers == 1 or ray is None:
        if address is not None:
            raise BadInput("--address needs Ray (and more than one worker)")
        return sequential, lambda: None
    started = runner.start_ray(address, workers)

    def run(specs: list[dict], on_row=None) -> list[dict]:
        return runner.run_specs(specs, workers=workers, on_row=on_row)

    return run, (ray.shutdown if started else lambda: None)


def main(argv: list[str] | None = None) -> int:
    """Run everything; print the tables (and write JSON)."""
    parser = argparse.ArgumentParser(prog="python -m sim robustness", description=__doc__)
    parser.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    parser.add_argument(
        "--iterations", type=int, default=None, help="bisection steps per push (6; matrix: 4)"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        help="Ray tasks at a time (default: the CPUs Ray has; 1: in-process, without Ray)",
    )
    parser.add_argument(
        "--address", default=None, help="a running Ray cluster's address (default: start Ray here)"
    )
    matrix_cli.add_arguments(parser)
    args = parser.parse_args(argv)
    if args.iterations is None:
        args.iterations = 4 if args.matrix else 6
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be at least 1, got {args.workers}")
    start = time.perf_counter()
    run, stop = batch_runner(args.workers, args.address)
    log = Lines("robustness")
    if args.matrix:
        try:
            result = matrix_cli.main(args, run)
        finally:
            stop()
        if args.json is not None:
            args.json.write_text(json.dumps(result, indent=2) + "\n")
        return 0
    try:
        pairs = [(d, c) for d in DIRECTIONS for c in CONTROLLERS]
        pushes = bisect(pairs, args.iterations, run=run, log=log)
        errors = model_error_rows(list(MODEL_ERRORS), run=run)
        log(f"model errors: {len(errors)} runs done")
    finally:
        log.close()
        stop()
    print(markdown(pushes, errors))
    print(f"\n({time.perf_counter() - start:.0f} s)")
    if args.json is not None:
        args.json.write_text(
            json.dumps({"pushes": pushes, "model_errors": errors}, indent=2) + "\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
