"""A run shown in MuJoCo's passive viewer as it is computed, paced, with the plan drawn in.

:class:`ViewerObserver` is a :class:`sim.runs.observers.RunObserver`: it starts the window's
process (:mod:`sim.live.window`) when the run starts, sends it a frame (the robot's pose, the
markers of :mod:`sim.live.markers`, the text) at most 60 times a wall-clock second and only
once the previous one is drawn (a slow window gets fewer frames, the run does not wait),
sleeps so that the simulated time keeps to the wall clock times the speed, and ends the run
(``KeyboardInterrupt``, outputs kept) when the window is closed.

The viewer's mouse drag (double-click a body, then Ctrl + right-drag to pull it) acts on the
robot: at each frame the window's viewer computes its spring force on the body (into the
window's copy of ``xfrc_applied``) and sends it back; the run applies it on every tick until
the next frame and logs it as ``drag_force`` on ``drag_point`` (the body's CoM). Only the
force is logged; a rotational drag's torque acts but is not logged.
"""

import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim.errors import BadInput
from sim.live import markers
from sim.runs.observers import NoObserver

#: Frames a wall-clock second the viewer is synced at (at most).
FRAME_RATE_HZ = 60.0
#: How long the window may take to open [s] (about 10 s on a loaded 2-core machine).
OPEN_TIMEOUT_S = 300.0


def check_display() -> None:
    """Raise :class:`BadInput` (one line, exit 2) if no window can be opened here."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise BadInput(
            "--viewer and teleop need a display (DISPLAY is not set); on a headless machine "
            "run under a virtual one: xvfb-run -a python -m sim ..."
        )
    try:
        import glfw
    except ImportError as error:
        raise BadInput(f"MuJoCo's viewer needs the glfw package: {error}") from None
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        usable = glfw.init()
    if not usable:
        raise BadInput(
            f"cannot open a window on display {os.environ.get('DISPLAY', '')!r} "
            "(GLFW could not initialise): is the X server running?"
        )


@dataclass
class PaceLog:
    """How far the simulated clock fell behind the wall clock, sampled at every frame.

    Attributes:
        speed: simulated seconds per wall-clock second (``inf``: as fast as it goes).
        behind_s: per frame, wall time minus the wall time the simulated time was due [s]
            (0 when on time: the loop slept).
    """

    speed: float
    behind_s: list[float] = field(default_factory=list)

    def summary(self) -> str:
        """One line: median, 90th percentile and largest lag."""
        if not self.behind_s or not np.isfinite(self.speed):
            return "viewer: as fast as it goes (no pacing)"
        lag = np.array(self.behind_s) * 1e3
        return (
            f"viewer: {len(lag)} frames at {self.speed:g}x real time; the simulated clock was "
            f"behind the wall clock by {np.median(lag):.0f} ms median, "
            f"{np.percentile(lag, 90):.0f} ms p90, {lag.max():.0f} ms at most "
            f"({np.mean(lag > 20.0) * 100:.0f} % of frames more than 20 ms late)"
        )


class ViewerObserver(NoObserver):
    """Shows a run in MuJoCo's viewer, in a process of its own; see the module's docstring.

    Args:
        speed: simulated seconds per wall-clock second (1 real time, 0.25 slow motion,
            ``inf`` as fast as possible).
        key_callback: called with each key's GLFW code (the teleop's keys), in the run's
            thread, after the tick during which the window reported it.
        status: returns the text shown top left (the teleop's target and command); by
            default the command the walker plans for.
        show_ui: MuJoCo's side panels.
    """

    def __init__(
        self,
        speed: float = 1.0,
        key_callback: Callable[[int], None] | None = None,
        status: Callable[[], str] | None = None,
        show_ui: bool = False,
    ):
        if not speed > 0:
            raise BadInput(f"--speed must be positive (or max), got {speed:g}")
        self.speed = speed
        self.key_callback = key_callback
        self.status = status
        self.show_ui = show_ui
        self.pace = PaceLog(speed)
        self.frames = 0
        #: wall time the window took to open, and the run took once it was open [s]
        self.open_s = self.shown_s = 0.0
        self._conn = None
        self._process = None
        self._ready = False  # the window has drawn the last frame sent
        self._drag = None  # (bodies, wrenches) of the viewer's drag at its last frame
        self._wall_start = 0.0
        self._next_frame = -np.inf

    def started(self, physics, controller) -> None:
        """Start the window's process and wait until it shows the scene."""
        import multiprocessing

        from sim.live import window

        opening = time.perf_counter()
        context = multiprocessing.get_context("spawn")  # no fork of a process with threads
        self._conn, child = context.Pipe()
        self._process = context.Process(
            target=window.serve,
            args=(child, str(physics.config.scene_path), self.show_ui),
            name="sim-viewer",
            daemon=True,
        )
        self._process.start()
        child.close()
        while not self._conn.poll(1.0):
            if not self._process.is_alive():
                raise RuntimeError("the viewer's process ended before its window opened")
            if time.perf_counter() - opening > OPEN_TIMEOUT_S:
                raise RuntimeError(f"the viewer did not open within {OPEN_TIMEOUT_S:g} s")
        reply = self._conn.recv()
        if reply[0] != "ready":
            raise RuntimeError(f"the viewer did not open: {reply[-1]}")
        self._ready = True
        self._send_frame(physics, controller, 0.0)
        self._wall_start = time.perf_counter()
        self.open_s = self._wall_start - opening

    def before_step(self, n, physics, controller) -> None:
        """The viewer's drag acts on its body, on top of the run's own pushes."""
        if self._drag is not None:
            bodies, wrenches = self._drag
            physics.data.xfrc_applied[bodies] += wrenches

    def after_step(self, n, physics, controller, log) -> None:
        """Log the drag; take the window's reply; pace; send a frame when one is due."""
        if self._drag is not None:
            bodies, wrenches = self._drag
            log["drag_force"][n] = wrenches[:, :3].sum(axis=0)
            log["drag_point"][n] = physics.data.xipos[bodies[0]]
        self._take_replies()
        t_s = (n + 1) * physics.config.control_period_s
        now = time.perf_counter()
        if np.isfinite(self.speed):
            due = self._wall_start + t_s / self.speed
            if now < due:
                time.sleep(due - now)
                now = due
        if self._ready and now >= self._next_frame:
            if np.isfinite(self.speed):
                self.pace.behind_s.append(max(0.0, now - (self._wall_start + t_s / self.speed)))
            self._send_frame(physics, controller, t_s)
            self._next_frame = now + 1.0 / FRAME_RATE_HZ

    def finished(self, end: str) -> None:
        """Close the window; say how well it kept the pace."""
        if self._process is not None:
            try:
                self._conn.send(("close",))
            except (BrokenPipeError, OSError):
                pass
            self._process.join(timeout=5.0)
            if self._process.is_alive():
                self._process.terminate()
        if not self._wall_start:
            return  # it never opened
        self.shown_s = time.perf_counter() - self._wall_start
        print(
            f"  {self.pace.summary()}; {self.frames} frames drawn in {self.shown_s:.1f} s "
            f"(the window took {self.open_s:.1f} s to open)",
            file=sys.stderr,
        )

    def _take_replies(self) -> None:
        conn = self._conn
        while conn.poll():
            reply = conn.recv()
            if reply[0] == "done":
                _, keys, bodies, wrenches = reply
                self._ready = True
                self.frames += 1
                self._drag = (bodies, wrenches) if len(bodies) else None
                if self.key_callback is not None:
                    for key in keys:
                        self.key_callback(key)
            else:  # closed (or failed): end like Ctrl-C
                raise KeyboardInterrupt

    def _send_frame(self, physics, controller, t_s: float) -> None:
        v = controller.velocity_command
        text = f"command v_x {v[0]:+.2f} m/s  v_y {v[1]:+.3f} m/s  w_z {v[2]:+.2f} rad/s"
        if self.status is not None:
            text = self.status()
        shapes = markers.shapes(physics, controller, t_s)
        self._conn.send(("frame", physics.data.qpos.copy(), shapes, f"t = {t_s:5.2f} s", text))
        self._ready = False
