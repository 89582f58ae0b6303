"""One run: load the scenario, build the bases, run the model, write what it produced."""

import sys
from dataclasses import dataclass
from pathlib import Path

from sim import scenario as scenarios
from sim.errors import BadInput
from sim.runs.lipm import simulate_lipm
from sim.planner.basis_choice import BasisChoice
from sim.planner.config import MAX_HORIZON, MIN_HORIZON
from sim.recording.outputs import output_dir
from sim.runs.results import RunResult, summarise, write_summary, write_trajectory

MODELS = ("lipm", "full")


def default_model(scenario: scenarios.Scenario) -> str:
    """The model a run uses unless told otherwise: the full robot."""
    return "full"


@dataclass(frozen=True)
class RunOptions:
    """What the user asked for on the command line.

    Attributes:
        scenario: a scenario name or a path to a TOML file.
        basis: the basis choice.
        model: ``lipm`` (the LIPM itself), ``full`` (the humanoid in MuJoCo), or None for
            :func:`default_model`.
        horizon: N_p, or None for the scenario's.
        out: the rerun recording to write; None for ``recordings/<scenario>-<basis>.rrd``
            under the working directory (``-lipm`` added on the LIPM).
        summary: where to write the summary JSON, if anywhere.
        trajectory: where to write the trajectory NPZ, if anywhere.
        record: write a rerun recording at all.
        seed: random seed (noise, pushes); runs are deterministic for a seed.
        stabiliser: close the balance loop (full model).
        progress: print progress lines on long runs.
    """

    scenario: str
    basis: BasisChoice
    model: str | None = None
    horizon: int | None = None
    out: Path | None = None
    summary: Path | None = None
    trajectory: Path | None = None
    record: bool = True
    seed: int = 0
    stabiliser: bool = True
    progress: bool = False


def with_horizon(scenario: scenarios.Scenario, horizon: int) -> scenarios.Scenario:
    """The scenario planned over ``horizon`` samples."""
    if not MIN_HORIZON <= horizon <= MAX_HORIZON:
        raise BadInput(f"--horizon must be in {MIN_HORIZON}..{MAX_HORIZON}, got {horizon}")
    return scenario.with_horizon(horizon)


def check_writable(path: Path) -> None:
    """Fail before simulating if an output file cannot be written."""
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise BadInput(f"output path {str(path)!r} is a directory")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = parent / f".{path.name}.probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise BadInput(f"cannot write {str(path)!r}: {err.strerror or err}") from None


def execute(options: RunOptions) -> tuple[RunResult, dict]:
    """Validate everything, run, and write the outputs; returns the result and summary."""
    if options.model is not None and options.model not in MODELS:
        raise BadInput(f"unknown model {options.model!r}; choose from {', '.join(MODELS)}")
    scenario = scenarios.load(options.scenario)
    if options.horizon is not None:
        scenario = with_horizon(scenario, options.horizon)
    model = options.model or default_model(scenario)
    bases = options.basis.build(scenario.config.horizon)
    out = options.out
    if options.record and out is None:
        # a LIPM run must not overwrite the robot's recording of the same scenario
        suffix = "-lipm" if model == "lipm" else ""
        out = output_dir() / f"{scenario.name}-{options.basis.label}{suffix}.rrd"
    for path in (out if options.record else None, options.summary, options.trajectory):
        if path is not None:
            check_writable(Path(path))

    if model == "lipm":
        result = simulate_lipm(scenario, bases, options.basis.label)
    else:
        result = _run_full(scenario, bases, options)

    summary = summarise(result)
    if options.summary is not None:
        write_summary(summary, options.summary)
    if options.trajectory is not None:
        write_trajectory(result, options.trajectory)
    if options.record:
        from sim.recording import rrd as record

        record.write_recording(result, Path(out))
        summary["recording"] = str(out)
    return result, summary


def _run_full(scenario, bases, options: RunOptions) -> RunResult:
    perturbed = bool(scenario.pushes) or not scenario.model_errors.nominal
    if scenario.walking_until_s > 0.0 or perturbed:
        # walking, or standing while pushed or perturbed: the walking controller balances
        from sim.runs.full import simulate_full
        from sim.controller.stabiliser import StabiliserConfig

        return simulate_full(
            scenario,
            bases,
            options.basis.label,
            StabiliserConfig(enabled=options.stabiliser),
            progress=options.progress,
            seed=options.seed,
        )
    from sim.runs.stand import run_stand

    stand = run_stand(scenario.duration_s)
    return RunResult(
        scenario=scenario,
        basis=options.basis.label,
        model="full",
        fell=stand.fell,
        end="fell" if stand.fell else "completed",
        sim_time_s=stand.sim_time_s,
        wall_time_s=stand.wall_time_s,
        trajectory=stand.trajectory,
        bases=bases,
        extra={
            "max_tilt_deg": stand.max_tilt_deg,
            "force_sum_error_pct": stand.force_sum_error_pct,
            "zmp_margin_m": stand.cop_margin_m,
            "foot_cop_margin_m": stand.foot_cop_margin_m,
        },
    )


#: A steady velocity further than this from its command gets a warning [%].
COMMAND_MISSED_PCT = 15.0


def print_summary(summary: dict, stream=sys.stdout) -> None:
    """A few human lines about a run."""
    mpc = summary["mpc"]
    err = summary["velocity_error_pct"]
    labels = ("v_x", "v_y", "ω_z")
    errors = ", ".join(
        f"{lab} {e:+.1f} %" for lab, e in zip(labels, err, strict=True) if e is not None
    )
    print(
        f"{summary['scenario']} [{summary['model']}, {summary['basis']}]: "
        f"{summary['end']} after {summary['sim_time_s']:.1f} s simulated "
        f"({summary['realtime_factor']:.1f}x real time)",
        file=stream,
    )
    if errors:
        print(
            f"  velocity error over {summary['velocity_window_s'][0]:g}-"
            f"{summary['velocity_window_s'][1]:g} s: {errors}",
            file=stream,
        )
    segments = summary.get("segments", [])
    off = [
        (lab, e)
        for seg in segments
        for lab, e in zip(labels, seg["velocity_error_pct"], strict=True)
        if e is not None and abs(e) > COMMAND_MISSED_PCT
    ]
    if off and not summary["fell"]:
        lab, e = max(off, key=lambda item: abs(item[1]))
        if mpc["infeasible"]:
            why = f"{mpc['infeasible']} of {mpc['solves']} MPC solves were infeasible"
        else:
            why = (
                "the basis may be too coarse for this command (Laguerre on the y jerk, say), "
                "or its speeds together may exceed what the gait and the foot hull allow "
                "(the limits are checked one axis at a time)"
            )
        print(f"  warning: {lab} missed its command by {e:+.0f} %; {why}", file=stream)
    if len(segments) > 1:
        for seg in segments:
            seg_errors = ", ".join(
                f"{lab} {e:+.1f} %"
                for lab, e in zip(labels, seg["velocity_error_pct"], strict=True)
                if e is not None
            )
            start, end = seg["window_s"]
            print(f"    command segment, over {start:g}-{end:g} s: {seg_errors}", file=stream)
    if mpc["solves"]:
        solve = mpc["solve_ms"]
        print(
            f"  MPC: {mpc['solves']} solves, {mpc['infeasible']} infeasible, inputs "
            f"{mpc['inputs']}, cycle {solve['median']:.2f} ms median / {solve['p90']:.2f} p90",
            file=stream,
        )
    if "max_stance_slip_m" in summary:
        print(
            f"  robot: max tilt {summary['max_tilt_deg']:.1f} deg, worst ZMP margin "
            f"{summary['worst_zmp_margin_m'] * 1e3:+.1f} mm, max stance slip "
            f"{summary['max_stance_slip_m'] * 1e3:.1f} mm, IK tick "
            f"{summary['ik']['tick_us']['median']:.0f} us median",
            file=stream,
        )
    elif "max_tilt_deg" in summary:
        print(
            f"  standing: max tilt {summary['max_tilt_deg']:.2f} deg, contact forces vs m g "
            f"{summary['force_sum_error_pct']:.3f} %, ZMP {summary['zmp_margin_m'] * 1e3:.0f} mm "
            "inside the support polygon",
            file=stream,
        )
    for key in ("recording",):
        if key in summary:
            print(f"  {key}: {summary[key]}", file=stream)
