"""One run: load the scenario, build the bases, run the model, write what it produced."""

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from sim import files
from sim import scenario as scenarios
from sim.errors import BadInput
from sim.planner.basis_choice import BasisChoice
from sim.recording.outputs import output_dir
from sim.runs.results import RunResult, summarise, write_summary, write_trajectory
from sim.runs.simulate import check_model, simulate, with_horizon
from sim.scenario import Scenario

if TYPE_CHECKING:  # loaded with the full model only
    from sim.planner.command import CommandSource
    from sim.runs.observers import RunObserver


@dataclass(frozen=True)
class RunOptions:
    """What the user asked for on the command line.

    Attributes:
        scenario: a scenario name or a path to a TOML file.
        basis: the basis choice.
        model: ``lipm`` (the LIPM itself), ``full`` (the humanoid in MuJoCo), or None for
            ``full``.
        horizon: N_p, or None for the scenario's.
        out: the rerun recording to write; None for ``recordings/<scenario>-<basis>.rrd``
            under the working directory (``-lipm`` added on the LIPM).
        summary: where to write the summary JSON, if anywhere.
        trajectory: where to write the trajectory NPZ, if anywhere.
        record: write a rerun recording at all.
        seed: random seed (noise, pushes); runs are deterministic for a seed.
        stabiliser: close the balance loop (full model).
        progress: show a progress bar on long runs.
        live: a rerun viewer's gRPC URL to stream the run to while it goes
            (:mod:`sim.recording.live`), or None.
        live_batch_s: simulated time between two batches of the live stream [s].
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
    live: str | None = None
    live_batch_s: float = 0.02


def check_distinct(paths: dict[str, Path | None]) -> None:
    """Fail before simulating if two outputs would go to the same file.

    Args:
        paths: option name -> the file it writes (None: not written).
    """
    seen: dict[Path, str] = {}
    for option, path in paths.items():
        if path is None:
            continue
        resolved = Path(path).resolve()
        if resolved in seen:
            raise BadInput(
                f"{seen[resolved]} and {option} both write {str(path)!r}: give them different files"
            )
        seen[resolved] = option


def execute(
    options: RunOptions,
    observers: "Sequence[RunObserver]" = (),
    command: "CommandSource | None" = None,
    scenario: Scenario | None = None,
) -> tuple[RunResult, dict]:
    """Validate everything, run, and write the outputs; returns the result and summary.

    Every output is written under a temporary name and renamed into place
    (:mod:`sim.files`), so an interrupted write leaves the previous file, never half a new
    one. Once the command line has installed :mod:`sim.interrupts`, Ctrl-C or SIGTERM
    during the writes waits until they are done (``interrupts.pending()`` then says so).

    ``observers`` watch the run (a viewer), ``command`` replaces the scenario's command
    source (a keyboard), ``scenario`` the one ``options.scenario`` names; a command source
    that records (``recorded(result)``, the teleop) puts the scenario it recorded into the
    result before it is summarised and written.
    """
    model = check_model(options.model or "full")
    scenario = scenario or scenarios.load(options.scenario)
    if options.horizon is not None:
        scenario = with_horizon(scenario, options.horizon)
    out = options.out
    if options.record and out is None:
        # a LIPM run must not overwrite the robot's recording of the same scenario
        suffix = "-lipm" if model == "lipm" else ""
        out = output_dir() / f"{scenario.name}-{options.basis.label}{suffix}.rrd"
    if options.seed < 0:
        raise BadInput(f"--seed must be a non-negative integer, got {options.seed}")
    check_distinct(
        {
            "--out": out if options.record else None,
            "--summary": options.summary,
            "--trajectory": options.trajectory,
        }
    )
    for path in (out if options.record else None, options.summary, options.trajectory):
        if path is not None:
            files.check_writable(Path(path))

    observers = list(observers)
    if options.live is not None:
        from sim.recording.live import LiveStream

        name = f"{scenario.name}-{options.basis.label}"
        observers.append(LiveStream(options.live, name, options.live_batch_s))
    result = simulate(
        scenario,
        options.basis,
        model,
        stabiliser=options.stabiliser,
        seed=options.seed,
        progress=options.progress,
        command=command,
        observers=observers,
    )
    for observer in observers:
        lag = getattr(observer, "lag_summary", None)  # a live stream's: how far it fell behind
        if lag is not None:
            print(lag(), file=sys.stderr)
    recorded = getattr(command, "recorded", None)
    if recorded is not None:
        result = recorded(result)
    summary = summarise(result)
    if options.summary is not None:
        write_summary(summary, options.summary)
    if options.trajectory is not None:
        write_trajectory(result, options.trajectory)
    if options.record:
        from sim.recording import rrd as record

        record.write_recording(result, Path(out))
        summary["recording"] = str(out)
    if options.live is not None:  # the viewer gets the whole run too, after the file
        from sim.recording import rrd as record

        record.send_recording(result, options.live)
    return result, summary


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
    segments = summary.get("segments", [])
    if errors:
        # against several segments' commands at once the figure says little: say so
        together = f", {len(segments)} command segments together" if len(segments) > 1 else ""
        print(
            f"  velocity error over {summary['velocity_window_s'][0]:g}-"
            f"{summary['velocity_window_s'][1]:g} s{together}: {errors}",
            file=stream,
        )
    off = [
        (lab, e, seg["window_s"])
        for seg in segments
        for lab, e in zip(labels, seg["velocity_error_pct"], strict=True)
        if e is not None and abs(e) > COMMAND_MISSED_PCT
    ]
    if off and not summary["fell"]:
        lab, e, (t0, t1) = max(off, key=lambda item: abs(item[1]))
        if mpc["infeasible"]:
            why = f"{mpc['infeasible']} of {mpc['solves']} MPC solves were infeasible"
        else:
            why = (
                "the basis may be too coarse for this command (Laguerre on the y jerk, say), "
                "its speeds together may exceed what the gait and the foot hull allow "
                "(the validator checks each axis and turning while side-stepping, not every "
                "mix), or a push or ground the controller does not know of moved the robot"
            )
        print(
            f"  warning: {lab} missed its command by {e:+.0f} % over whole gait cycles "
            f"({t0:g}-{t1:g} s); {why}",
            file=stream,
        )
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
    if "recording" in summary:
        print(f"  recording: {summary['recording']}", file=stream)
