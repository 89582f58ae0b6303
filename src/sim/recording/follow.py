"""The frame the recording's 3D views follow, so the robot stays in view as it walks.

An entity, :data:`sim.recording.paths.FOLLOW`, is moved with the walk, and the 3D views
render in its frame (``SpatialInformation.target_frame``): their eyes, fixed in that frame,
move with the robot. (rerun's ``tracking_entity`` would put the eye on the entity itself,
inside the pelvis.) The frame is the base's ground point averaged over one gait cycle, so
it moves at the walking speed without the sway of each step; a live stream, which cannot
look ahead, low-passes it instead.
"""

import numpy as np
import rerun as rr

from sim.recording import paths as p

#: The frame the 3D views render in: the implicit frame of :data:`paths.FOLLOW`.
TARGET_FRAME = f"tf#/{p.FOLLOW}"
#: The averaging window of a recording's follow point: one gait cycle, two 0.8 s steps [s].
WINDOW_S = 1.6
#: The time constant of a live stream's low-pass [s].
LIVE_TIME_CONSTANT_S = 0.8


def centred_average(xy: np.ndarray, dt_s: float, window_s: float = WINDOW_S) -> np.ndarray:
    """(n, 3) the points ``xy`` (n, >= 2) averaged over ``window_s`` around each, on z = 0.

    The ends repeat the first and last point, so the average stays within the path.
    """
    xy = np.asarray(xy, dtype=float)[:, :2]
    half = max(0, int(round(window_s / dt_s / 2.0)))
    padded = np.pad(xy, ((half, half), (0, 0)), mode="edge")
    kernel = np.full(2 * half + 1, 1.0 / (2 * half + 1))
    mean = np.column_stack([np.convolve(padded[:, a], kernel, mode="valid") for a in (0, 1)])
    return np.column_stack([mean, np.zeros(len(mean))])


class LowPass:
    """A live stream's follow point: the base's ground point, low-passed as it comes."""

    def __init__(self, time_constant_s: float = LIVE_TIME_CONSTANT_S):
        self.time_constant_s = time_constant_s
        self._state: np.ndarray | None = None
        self._t_s = 0.0

    def __call__(self, t_s: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """(n, 3) the follow points at times ``t_s`` [s] for ground points ``xy`` (n, >= 2)."""
        out = np.zeros((len(t_s), 3))
        for i, (t, point) in enumerate(zip(t_s, np.asarray(xy, dtype=float)[:, :2], strict=True)):
            if self._state is None:
                self._state = point.copy()
            else:
                gain = 1.0 - np.exp(-max(0.0, t - self._t_s) / self.time_constant_s)
                self._state += gain * (point - self._state)
            self._t_s = float(t)
            out[i, :2] = self._state
        return out


def send(rec, sim, points: np.ndarray) -> None:
    """Log the follow frame's translations ``points`` (n, 3) on the time column ``sim``."""
    rec.send_columns(p.FOLLOW, indexes=[sim], columns=rr.Transform3D.columns(translation=points))
