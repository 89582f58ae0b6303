"""What a run produced, and its summary (JSON) and trajectory (NPZ) files.

The summary's keys and the trajectory's arrays are interfaces other tools rely on
(docs/interfaces.md); more keys are welcome, none may change meaning.
"""

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from sim import files
from sim.maths import yaw_rad
from sim.planner.qp import resolve_backend
from sim.runs import trajectory

STEADY_WINDOW_S = 1.6  # two steps in: the steady window starts this long after the command


@dataclass
class RunResult:
    """Everything one run leaves behind.

    Attributes:
        scenario: the scenario run.
        basis: the basis family's name.
        model: ``lipm`` or ``full``.
        fell: the robot fell.
        end: how the run ended: ``completed``, ``fell``, ``interrupted`` (Ctrl-C),
            ``terminated`` (SIGTERM) or ``error: ...``.
        sim_time_s: simulated time [s].
        wall_time_s: wall time of the loop [s].
        trajectory: arrays of the trajectory NPZ (docs/interfaces.md), world frame, SI units.
        plans: every MPC plan, in order.
        schedule: the support sequence.
        bases: the bases used.
        ik_tick_us: per-tick IK times (full model only) [µs].
        ik_backend: the IK's tick that ran, ``cpp`` or ``python`` (full model only).
        extra: more summary keys from the model (e.g. standing tilt).
        link_meshes: per ``link_names`` body, its visual mesh in the body frame
            (:class:`sim.world.meshes.BodyMesh`), for the recording only; none on the LIPM.
    """

    scenario: object
    basis: str
    model: str
    fell: bool
    end: str
    sim_time_s: float
    wall_time_s: float
    trajectory: dict[str, np.ndarray]
    plans: list = field(default_factory=list)
    schedule: object = None
    bases: object = None
    ik_tick_us: np.ndarray | None = None
    ik_backend: str | None = None
    extra: dict = field(default_factory=dict)
    link_meshes: dict | None = None

    @cached_property
    def summary(self) -> dict:
        """The run's summary (:func:`summarise`): the keys of the summary JSON (computed once)."""
        return summarise(self)


def heading_velocity(trajectory: dict[str, np.ndarray]) -> np.ndarray:
    """(n, 3) CoM velocity (v_x, v_y) in the heading frame and the yaw rate [m/s, rad/s]."""
    t = trajectory["t"]
    if "com_vel" in trajectory:
        vel = trajectory["com_vel"][:, :2]
    else:
        vel = np.gradient(trajectory["com"][:, :2], t, axis=0)
    yaw = trajectory["waist_yaw"] if "waist_yaw" in trajectory else yaw_rad(trajectory["base_quat"])
    cos, sin = np.cos(yaw), np.sin(yaw)
    forward = cos * vel[:, 0] + sin * vel[:, 1]
    lateral = -sin * vel[:, 0] + cos * vel[:, 1]
    return np.column_stack([forward, lateral, np.gradient(np.unwrap(yaw), t)])


def velocity_errors(result: RunResult, start_s: float, end_s: float) -> dict:
    """Mean velocity and signed error % over [start_s, end_s) against the command's mean."""
    t = result.trajectory["t"]
    window = (t >= start_s - 1e-9) & (t < end_s - 1e-9)
    if not np.any(window):
        return {"ref": [0.0, 0.0, 0.0], "mean": [0.0, 0.0, 0.0], "error_pct": [None] * 3}
    commands = result.scenario.command_at(t[window])
    ref = commands.mean(axis=0)
    peak = np.abs(commands).max(axis=0)
    mean = heading_velocity(result.trajectory)[window].mean(axis=0)
    # no error where the axis is not commanded, or its commands cancel out over the window
    error = [
        None if abs(r) < 1e-12 or abs(r) < 0.1 * p else float((m - r) / r * 100.0)
        for m, r, p in zip(mean, ref, peak, strict=True)
    ]
    return {"ref": ref.tolist(), "mean": mean.tolist(), "error_pct": error}


def segment_errors(result: RunResult) -> list[dict]:
    """Velocity error of each walking command segment, over its own steady part.

    A segment's steady part starts at least ``STEADY_WINDOW_S`` after it (or halfway
    through a shorter segment), the time the ramped command and two steps take to
    settle, and spans whole gait cycles (two steps) up to its end, so the sway averages
    out. The whole-run error averages over all segments, which means little when they
    differ.
    """
    cycle = 2.0 * result.scenario.config.timing.step_s
    rows = []
    for segment in result.scenario.commands:
        if not any(segment.velocity):
            continue
        length = segment.end_s - segment.start_s
        settled = length - min(STEADY_WINDOW_S, length / 2.0)
        cycles = math.floor(settled / cycle + 1e-9)
        start = segment.end_s - (cycles * cycle if cycles else settled)
        errors = velocity_errors(result, start, segment.end_s)
        rows.append(
            {
                "command_s": [segment.start_s, segment.end_s],
                "window_s": [start, segment.end_s],
                "velocity_ref": errors["ref"],
                "velocity_mean": errors["mean"],
                "velocity_error_pct": errors["error_pct"],
            }
        )
    return rows


def _stats_ms(values: np.ndarray) -> dict:
    if values.size == 0:
        return {"median": None, "p90": None, "max": None}
    return {
        "median": float(np.median(values)),
        "p90": float(np.percentile(values, 90)),
        "max": float(values.max()),
    }


def summarise(result: RunResult) -> dict:
    """The summary JSON object of docs/interfaces.md (plus a few more keys)."""
    scenario = result.scenario
    command_start = scenario.walking_from_s
    command_end = scenario.walking_until_s or scenario.duration_s
    steady_start = command_start + STEADY_WINDOW_S
    steady = velocity_errors(result, steady_start, command_end)
    whole = velocity_errors(result, command_start, command_end)
    stats = [p.stats for p in result.plans]
    cycle = np.array([s.cycle_ms for s in stats])
    solver = np.array([s.solver_ms for s in stats])
    bases = result.bases
    traj = result.trajectory
    summary = {
        "scenario": scenario.name,
        "basis": result.basis,
        "model": result.model,
        "fell": bool(result.fell),
        "end": result.end,
        "sim_time_s": float(result.sim_time_s),
        "wall_time_s": float(result.wall_time_s),
        "realtime_factor": float(result.sim_time_s / result.wall_time_s)
        if result.wall_time_s > 0
        else None,
        "velocity_ref": steady["ref"],
        "velocity_mean": steady["mean"],
        "velocity_error_pct": steady["error_pct"],
        "velocity_error_pct_whole": whole["error_pct"],
        "velocity_window_s": [steady_start, command_end],
        "segments": segment_errors(result),
        "mpc": {
            "horizon": scenario.config.horizon,
            "inputs": {
                "x": bases.x.n_inputs,
                "y": bases.y.n_inputs,
                "yaw": bases.yaw.n_inputs,
            }
            if bases is not None
            else None,
            "bases": {"x": bases.x.name, "y": bases.y.name, "yaw": bases.yaw.name}
            if bases is not None
            else None,
            "solves": len(stats),
            "infeasible": int(sum(not s.feasible for s in stats)),
            "solve_ms": _stats_ms(cycle),
            "solver_only_ms": _stats_ms(solver),
            "iterations_median": float(np.median([s.iterations for s in stats])) if stats else None,
            # the C and Python passes agree to round-off (~1e-9 on the jerks), not to the bit
            "active_set_backend": resolve_backend(scenario.config.solver.active_set_backend),
        },
        "ik": {"tick_us": None},
        "steps": max(0, len(traj.get("footsteps", [])) - 2),
    }
    if result.ik_tick_us is not None and result.ik_tick_us.size:
        summary["ik"] = {
            "tick_us": {
                "median": float(np.median(result.ik_tick_us)),
                "p90": float(np.percentile(result.ik_tick_us, 90)),
            },
            # the C++ and Python ticks agree to ~1e-12 rad, not to the last bit
            "backend": result.ik_backend,
        }
    summary.update(result.extra)
    if "com_vel" in traj and len(traj["com_vel"]):
        summary["final_com_speed_m_s"] = float(np.linalg.norm(traj["com_vel"][-1, :2]))
    return summary


def write_summary(summary: dict, path: str | Path) -> None:
    """Write the summary as one JSON object, atomically (:func:`sim.files.replacing`)."""
    files.write_text(path, json.dumps(summary, indent=2) + "\n")


#: Arrays kept for the recording only: too large for the trajectory file.
RECORDING_ONLY = ("link_poses", "link_names")


def write_trajectory(result: RunResult, path: str | Path) -> None:
    """Write the trajectory arrays as an NPZ file, atomically (:func:`sim.files.replacing`)."""
    trajectory.check(result.trajectory)
    arrays = {k: v for k, v in result.trajectory.items() if k not in RECORDING_ONLY}
    with files.replacing(path) as temporary:
        np.savez_compressed(temporary, **arrays)
