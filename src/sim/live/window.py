"""The viewer's own process: MuJoCo's passive viewer on a copy of the scene, fed frame by frame.

MuJoCo's viewer draws in a thread of the process that opens it, and that thread shares the
interpreter with the run: in one process, the run's loop went three times slower with a
window open under Xvfb. Here the window lives in a process of its own (:func:`serve`),
which the run sends frames (the robot's ``qpos``, the markers, the text) and which sends back
the keys pressed and the viewer's drag, one reply a frame: the run never waits for it.

Messages, run to window: ``("frame", qpos, shapes, left_text, right_text)``, ``("close",)``.
Window to run: ``("ready",)`` once open, ``("done", keys, bodies, wrenches)`` after each
frame (the keys pressed since the last reply; the drag's wrench on each body the viewer
pulls), ``("closed",)`` when the user closed the window, ``("failed", message)``.
"""

import os
import threading

import mujoco
import numpy as np

from sim.live import markers

#: The camera (tracking the base): distance [m], azimuth [deg], elevation [deg].
CAMERA = (3.2, 120.0, -28.0)
#: Over its first frames the window puts the camera back on the base if it is not there
#: (the viewer resets it when it has loaded the scene); later, the user's camera is kept.
TRACK_FRAMES = 100


#: The window's process runs this much nicer than the run: MuJoCo's viewer draws as often as
#: it can, and with software OpenGL (Xvfb) that takes CPU from the run it shows. Not more:
#: at 10, on a machine loaded by other jobs, the window took minutes to load the scene.
NICENESS = 3


def serve(conn, scene_path: str, show_ui: bool = False) -> None:
    """Open the viewer on ``scene_path`` and draw the frames that ``conn`` brings."""
    if hasattr(os, "nice"):
        os.nice(NICENESS)
    try:
        from mujoco import viewer as mujoco_viewer

        model = mujoco.MjModel.from_xml_path(scene_path)
        data = mujoco.MjData(model)
        keys: list[int] = []
        lock = threading.Lock()

        def pressed(keycode: int) -> None:
            with lock:
                keys.append(int(keycode))

        viewer = mujoco_viewer.launch_passive(
            model, data, key_callback=pressed, show_left_ui=show_ui, show_right_ui=show_ui
        )
        base = model.body("base_link").id
    except Exception as error:  # noqa: BLE001 - reported to the run, which says it in one line
        conn.send(("failed", f"{type(error).__name__}: {error}"))
        return
    conn.send(("ready",))
    overlay = _Overlay(viewer)
    frames = 0
    while True:
        if not viewer.is_running():
            overlay.stop()
            conn.send(("closed",))
            return
        if not conn.poll(0.05):
            continue
        message = conn.recv()
        if message[0] == "close":
            overlay.stop()
            viewer.close()
            return
        _, qpos, shapes, left, right = message
        data.qpos[:] = qpos
        mujoco.mj_forward(model, data)
        with viewer.lock():
            markers.draw(viewer.user_scn, shapes)
            cam = viewer.cam
            if cam.type != mujoco.mjtCamera.mjCAMERA_TRACKING and frames < TRACK_FRAMES:
                # again until the viewer has loaded the scene (it resets the camera then)
                cam.type, cam.trackbodyid = mujoco.mjtCamera.mjCAMERA_TRACKING, base
                cam.distance, cam.azimuth, cam.elevation = CAMERA
            frames += 1
        overlay.show(left, right)
        data.xfrc_applied[:] = 0.0
        viewer.sync()
        # the viewer's drag, if any, is what the sync wrote
        bodies = np.flatnonzero(data.xfrc_applied.any(axis=1))
        with lock:
            pressed_keys, keys[:] = list(keys), []
        conn.send(("done", pressed_keys, bodies, data.xfrc_applied[bodies].copy()))


class _Overlay:
    """The text top left, set from a thread of its own.

    ``Handle.set_texts`` waits for the viewer to draw the text (about a second a call under
    Xvfb's software OpenGL), so the window only hands over the latest text and goes on.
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
