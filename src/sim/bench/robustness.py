"""``python -m sim robustness``: the pushes Talos survives and the model errors it walks with.

Pushes: walking forward at 0.2 m/s, a 0.1 s push on the base at mid single support of
the third step (t = 2.75 s, standing on the left foot). For each direction the largest
force survived is found by bisection, with the stabiliser alone, with the stabiliser and
the step adjustment (the swing foot moved by the DCM error, the default), with the
stabiliser and re-planning from the measured state, and without the stabiliser.
Survival is not monotonic in the force, so half, three quarters and 90 % of each
largest force are run too, and a row says when one of them fell. Model errors: the
forward walk with a heavier or lighter torso, less friction, noisy and late sensors.
Runs go two at a time (this machine has two cores).
"""

import argparse
import dataclasses
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from sim import scenario as scenarios
from sim.controller.config import ControlConfig
from sim.planner.basis_choice import BasisChoice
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


def largest_push(
    direction: str, controller: str, high_n: float = 800.0, iterations: int = 6
) -> dict:
    """Bisection on the force magnitude; returns the largest survived and the first failed."""
    dx, dy = DIRECTIONS[direction]
    survived, failed = 0.0, high_n
    for _ in range(iterations):
        force = 0.5 * (survived + failed)
        summary = walk((dx * force, dy * force, 0.0), controller, ModelErrors())
        if summary["fell"]:
            failed = force
        else:
            survived = force
    # survival is not monotonic in the force: check that weaker pushes are survived too
    weaker = [round(share * survived, 1) for share in WEAKER_SHARES] if survived else []
    falls_below = [
        force
        for force in weaker
        if walk((dx * force, dy * force, 0.0), controller, ModelErrors())["fell"]
    ]
    return {
        "direction": direction,
        "controller": controller,
        "survived_n": survived,
        "survived_impulse_n_s": survived * PUSH_DURATION_S,
        "failed_n": failed,
        "weaker_checked_n": weaker,
        "weaker_fell_n": falls_below,
    }


def model_error_row(label: str) -> dict:
    """The forward walk under one model error."""
    summary = walk((0.0, 0.0, 0.0), "stabiliser", MODEL_ERRORS[label])
    return {
        "case": label,
        "walks": not summary["fell"],
        "end": summary["end"],
        "fell_at_s": summary.get("fell_at_s"),
        "velocity_error_pct": summary["velocity_error_pct"][0],
        "max_stance_slip_mm": 1e3 * summary["max_stance_slip_m"],
        "max_tilt_deg": summary["max_tilt_deg"],
    }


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


def main(argv: list[str] | None = None) -> int:
    """Run everything; print the tables (and write JSON)."""
    parser = argparse.ArgumentParser(prog="python -m sim robustness", description=__doc__)
    parser.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    parser.add_argument("--iterations", type=int, default=6, help="bisection steps per push")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=2) as pool:
        push_jobs = [
            pool.submit(largest_push, d, c, iterations=args.iterations)
            for d in DIRECTIONS
            for c in CONTROLLERS
        ]
        error_jobs = [pool.submit(model_error_row, label) for label in MODEL_ERRORS]
        pushes, errors = [], []
        for i, job in enumerate(push_jobs + error_jobs):
            (pushes if i < len(push_jobs) else errors).append(job.result())
            print(f"[{i + 1}/{len(push_jobs) + len(error_jobs)}] done", file=sys.stderr)
    print(markdown(pushes, errors))
    print(f"\n({time.perf_counter() - start:.0f} s)")
    if args.json is not None:
        args.json.write_text(
            json.dumps({"pushes": pushes, "model_errors": errors}, indent=2) + "\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
