"""The rerun recording of a run (``.rrd``), and opening one again.

``write_recording`` logs a :class:`~sim.runs.results.RunResult` on two timelines:
``sim_time`` (the 1 kHz trajectory) and ``mpc_time`` (the 10 Hz solves). Every series
is sent as whole columns (``send_columns``), never one call per tick. What is logged
where is in :mod:`sim.recording.paths`; the layout the viewer opens on in
:mod:`sim.recording.layout`.

The recording goes through an explicit ``rr.RecordingStream`` (no global state), so the
same :func:`log_run` can feed a live sink (``rec.spawn()``, ``rec.connect_grpc()``)
instead of a file. Nothing here opens a network port; :func:`send_recording` connects to a
viewer given its URL (a separate stream from the file's: a slow viewer must not hold up
the ``.rrd``).
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import rerun as rr

from sim import files
from sim.recording import layout, paths, readback, scene, series
from sim.runs.results import RunResult


def log_run(rec: rr.RecordingStream, result: RunResult) -> None:
    """Log everything of ``result`` onto ``rec``, whatever its sink.

    Args:
        rec: an open recording stream.
        result: the run; its trajectory's robot arrays are logged if present.
    """
    series.log_run_info(rec, result)
    if not len(result.trajectory.get("t", ())):
        return  # stopped before its first tick (Ctrl-C, SIGTERM): nothing more to show
    scene.log_scene(rec, result)
    series.log_trajectory_series(rec, result)
    series.log_solves(rec, result)


def recording_name(result: RunResult) -> str:
    """``<scenario>-<basis>-<model>``, the recording's name in the viewer."""
    scenario = getattr(result.scenario, "name", str(result.scenario))
    return f"{scenario}-{result.basis}-{result.model}"


def log_end(rec: rr.RecordingStream, result: RunResult) -> None:
    """Log how the run ended at :data:`~sim.recording.paths.RUN_END`, after everything else.

    It is the recording's last entry: a file without it was cut short (see
    :func:`sim.recording.readback.summary_lines`).
    """
    text = f"{result.end} after {result.sim_time_s:.3f} s simulated"
    rec.log(paths.RUN_END, rr.TextDocument(text, media_type="text/plain"), static=True)


def blueprint_of(result: RunResult):
    """The layout a run's recording opens on (:func:`sim.recording.layout.for_trajectory`)."""
    solve_ms = [plan.stats.cycle_ms for plan in result.plans or ()]
    return layout.for_trajectory(result.trajectory, solve_ms)


def write_recording(result: RunResult, path: Path) -> None:
    """Write the run's recording, with its default blueprint, to an ``.rrd`` file.

    The file is written under a temporary name beside ``path`` and renamed into place
    once rerun has closed it (:func:`sim.files.replacing`): a reader never sees half a
    recording, and a failed or interrupted write leaves the previous file.

    Args:
        result: the run.
        path: the file to write (its folder is created).
    """
    with files.replacing(path) as temporary:
        rec = rr.RecordingStream(paths.APPLICATION_ID, send_properties=True)
        try:
            rec.save(temporary, default_blueprint=blueprint_of(result))
            rec.send_recording_name(recording_name(result))
            log_run(rec, result)
            rec.flush()
            log_end(rec, result)
            rec.flush()
        finally:
            rec.disconnect()  # closes the file sink and writes the footer


def send_recording(result: RunResult, url: str, timeout_s: float = 30.0) -> bool:
    """Send the run's whole recording to the viewer at ``url`` (rerun gRPC).

    Waits at most ``timeout_s`` for the viewer to take it; a viewer that is gone or too
    slow gets a one-line warning on stderr, never an error.

    Returns:
        Whether the viewer took all of it in time.
    """
    rec = rr.RecordingStream(paths.APPLICATION_ID, send_properties=True)
    try:
        rec.set_sinks(rr.GrpcSink(url), default_blueprint=blueprint_of(result))
        rec.send_recording_name(recording_name(result))
        log_run(rec, result)
        log_end(rec, result)
        rec.flush(timeout_sec=timeout_s)
        return True
    except Exception as error:  # noqa: BLE001 - the viewer's trouble is not the run's
        print(f"the recording did not all reach {url}: {error}", file=sys.stderr)
        return False
    finally:
        rec.disconnect()


def has_display() -> bool:
    """A graphical session is there to show a viewer window."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_executable() -> str | None:
    """The ``rerun`` viewer of this environment, else the one on PATH."""
    beside = Path(sys.executable).parent / "rerun"
    if beside.is_file() and os.access(beside, os.X_OK):
        return str(beside)
    return shutil.which("rerun")


def replay(path: Path) -> int:
    """Open a recording: in the viewer if there is a display, else print its summary.

    The file is read first in both cases, so a bad file fails the same way everywhere.
    The viewer's own server is bound to 127.0.0.1 on a free port.

    Returns:
        The exit code: 0, or 1 when the recording holds no end marker (it was cut short,
        or written before markers existed).

    Raises:
        BadInput: the file is missing, not ``.rrd`` or not a readable recording.
    """
    path = Path(path)
    contents = readback.read_recording(path)
    status = 0 if readback.run_end(contents) is not None else 1
    if status:
        print(f"warning: {path} is incomplete: {readback.INCOMPLETE}", file=sys.stderr)
    viewer = viewer_executable() if has_display() else None
    if viewer is not None:
        subprocess.Popen(
            [viewer, "--bind", "127.0.0.1", "--new", str(path)], start_new_session=True
        )
        print(f"opened {path} in the rerun viewer")
        return status
    if has_display():
        print("no rerun viewer found; the recording's summary instead:", file=sys.stderr)
    print("\n".join(readback.summary_lines(path, contents)))
    return status
