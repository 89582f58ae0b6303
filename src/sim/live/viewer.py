"""A run shown in MuJoCo's passive viewer as it is computed, paced, with the plan drawn in.

:class:`ViewerObserver` is a :class:`sim.runs.observers.RunObserver`: it opens the viewer
when the run starts, draws the markers (:mod:`sim.live.markers`) and syncs about 60 times a
wall-clock second (fewer when the viewer is slow to draw: :data:`FRAME_SHARE`), sleeps so
that the simulated time keeps to the wall clock times the speed, and ends the run
(``KeyboardInterrupt``, outputs kept) when the window is closed.

The viewer's mouse drag (double-click a body, then Ctrl + right-drag to pull it) acts on the
robot: the viewer writes its spring force into ``xfrc_applied`` when it syncs; the observer
takes it from there, clears it, and applies it on every tick until the next sync, logging it
as ``drag_force`` on ``drag_point`` (the body's CoM). Only the force is logged; a rotational
drag's torque acts but is not logged.
"""

import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim.errors import BadInput
from sim.live import markers
from sim.runs.observers import NoObserver

#: Frames a wall-clock second the viewer is synced at (at most).
FRAME_RATE_HZ = 60.0
#: The largest share of the wall time the loop spends waiting for the viewer: a sync waits
#: for the frame being drawn, which takes tens of ms with software OpenGL (Xvfb); frames are
#: then spaced out rather than slowing the run down.
FRAME_SHARE = 0.1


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
    """Shows a run in MuJoCo's passive viewer; see the module's docstring.

    Args:
        speed: simulated seconds per wall-clock second (1 real time, 0.25 slow motion,
            ``inf`` as fast as possible).
        key_callback: called with each key's GLFW code (the teleop's keys).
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
        self.viewer = None
        self._drag = None  # (bodies, wrenches) the viewer's drag put on them at the last sync
        self._wall_start = 0.0
        self._next_frame = -np.inf

    def started(self, physics, controller) -> None:
        """Open the window, the camera tracking the base."""
        import mujoco
        import mujoco.viewer

        self.viewer = mujoco.viewer.launch_passive(
            physics.model,
            physics.data,
            key_callback=self.key_callback,
            show_left_ui=self.show_ui,
            show_right_ui=self.show_ui,
        )
        with self.viewer.lock():
            cam = self.viewer.cam
            cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            cam.trackbodyid = physics.model.body("base_link").id
            cam.distance, cam.azimuth, cam.elevation = 3.2, 120.0, -28.0
        self._overlay = _Overlay(self.viewer)
        self._frame(physics, controller, 0.0)
        self._wall_start = time.perf_counter()

    def before_step(self, n, physics, controller) -> None:
        """The viewer's drag acts on its body, on top of the run's own pushes."""
        if self._drag is not None:
            bodies, wrenches = self._drag
            physics.data.xfrc_applied[bodies] += wrenches

    def after_step(self, n, physics, controller, log) -> None:
        """Log the drag; pace; draw and sync a frame when one is due; stop if closed."""
        if self._drag is not None:
            bodies, wrenches = self._drag
            log["drag_force"][n] = wrenches[:, :3].sum(axis=0)
            log["drag_point"][n] = physics.data.xipos[bodies[0]]
        viewer = self.viewer
        if viewer is None or not viewer.is_running():
            raise KeyboardInterrupt  # the window was closed: end like Ctrl-C
        t_s = (n + 1) * physics.config.control_period_s
        now = time.perf_counter()
        if np.isfinite(self.speed):
            due = self._wall_start + t_s / self.speed
            if now < due:
                time.sleep(due - now)
                now = due
        if now >= self._next_frame:
            if np.isfinite(self.speed):
                self.pace.behind_s.append(max(0.0, now - (self._wall_start + t_s / self.speed)))
            self._frame(physics, controller, t_s)
            # waiting for the viewer (its lock, the sync) takes at most FRAME_SHARE of the time
            cost = time.perf_counter() - now
            self._next_frame = now + max(1.0 / FRAME_RATE_HZ, cost / FRAME_SHARE)

    def finished(self, end: str) -> None:
        """Close the window; say how well it kept the pace."""
        if self.viewer is not None:
            self._overlay.stop()
            self.viewer.close()
        print(f"  {self.pace.summary()}", file=sys.stderr)

    def _frame(self, physics, controller, t_s: float) -> None:
        viewer = self.viewer
        data = physics.data
        # what acts before the sync (the run's pushes) is set again by the loop every tick
        data.xfrc_applied[:] = 0.0
        with viewer.lock():
            markers.draw(viewer.user_scn, physics, controller, t_s)
        v = controller.velocity_command
        text = f"command v_x {v[0]:+.2f} m/s  v_y {v[1]:+.3f} m/s  w_z {v[2]:+.2f} rad/s"
        if self.status is not None:
            text = self.status()
        self._overlay.show(f"t = {t_s:5.1f} s", text)
        viewer.sync()
        # the viewer's drag, if any, is what the sync wrote
        bodies = np.flatnonzero(data.xfrc_applied.any(axis=1))
        self._drag = (bodies, data.xfrc_applied[bodies].copy()) if len(bodies) else None
        data.xfrc_applied[:] = 0.0


class _Overlay:
    """The text top left, set from a thread of its own.

    ``Handle.set_texts`` waits for the viewer to draw the text (about a second a call under
    Xvfb's software OpenGL), so the simulation only hands over the latest text and goes on.
    """

    def __init__(self, viewer):
        self._viewer = viewer
        self._text: tuple[str, str] | None = None
        self._changed = threading.Condition()
        self._running = True
        self._thread = threading.Thread(target=self._loop, name="viewer-overlay", daemon=True)
        self._thread.start()

    def show(self, left: str, right: str) -> None:
        """Show this text next (the previous one if it has not been shown yet is dropped)."""
        with self._changed:
            self._text = (left, right)
            self._changed.notify()

    def stop(self) -> None:
        """End the thread (it may finish a call under way)."""
        with self._changed:
            self._running = False
            self._changed.notify()
        self._thread.join(timeout=2.0)

    def _loop(self) -> None:
        shown = None
        while True:
            with self._changed:
                while self._running and self._text == shown:
                    self._changed.wait()
                if not self._running:
                    return
                shown = self._text
            if self._viewer.is_running():
                self._viewer.set_texts((None, None, *shown))
