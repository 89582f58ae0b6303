"""The one trajectory schema: every array a run logs, its shape, unit and meaning.

The robot's loops (walking, standing) log tick by tick through a :class:`TrajectoryLog`; the
LIPM loop computes its series at once from the plans, under the same names and shapes
(:data:`LIPM_SERIES`); the results, the recording and the figure read these names. A run
logs the series its model has (the LIPM has no robot), and the trajectory NPZ holds exactly
those. Positions are world frame, SI units; quaternions w-x-y-z.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Series:
    """One logged array.

    Attributes:
        shape: the shape of one sample (``()`` for a scalar).
        unit: its unit.
        meaning: what it is.
        dtype: ``float`` or ``bool``.
    """

    shape: tuple[int, ...]
    unit: str
    meaning: str
    dtype: type = float


#: Per-tick series, (n, *shape), keyed as in the trajectory NPZ.
TICK_SERIES: dict[str, Series] = {
    "t": Series((), "s", "time at the end of the tick"),
    "base_pos": Series((3,), "m", "base (free-flyer) position, measured"),
    "base_quat": Series((4,), "1", "base orientation, w x y z, measured"),
    "com": Series((3,), "m", "CoM, measured (LIPM: the model's)"),
    "com_vel": Series((3,), "m/s", "CoM velocity, measured (LIPM: the model's)"),
    "com_ref": Series((3,), "m", "CoM reference of the plan"),
    "com_estimate": Series((3,), "m", "CoM estimated by the controller (leg odometry)"),
    "zmp": Series((2,), "m", "ZMP from the F/T sensors (LIPM: the model's CoP)"),
    "zmp_ref": Series((2,), "m", "ZMP reference of the plan"),
    "zmp_desired": Series((2,), "m", "ZMP the stabiliser asks for"),
    "left_sole": Series((3,), "m", "left sole frame origin, measured"),
    "right_sole": Series((3,), "m", "right sole frame origin, measured"),
    "left_sole_quat": Series((4,), "1", "left sole frame orientation, w x y z, measured"),
    "right_sole_quat": Series((4,), "1", "right sole frame orientation, w x y z, measured"),
    "left_sole_ref": Series((3,), "m", "left sole reference"),
    "right_sole_ref": Series((3,), "m", "right sole reference"),
    "left_force": Series((3,), "N", "ground force on the left foot, world frame"),
    "right_force": Series((3,), "N", "ground force on the right foot, world frame"),
    "contact": Series((2,), "1", "left, right foot in contact (measured; LIPM: planned)", bool),
    "contact_ref": Series((2,), "1", "left, right foot planned on the ground", bool),
    "waist_yaw": Series((), "rad", "heading: measured base yaw, unwrapped (LIPM: the plan's)"),
    "waist_yaw_ref": Series((), "rad", "waist yaw reference of the plan"),
    "dcm_error": Series((2,), "m", "estimated DCM minus the reference's"),
    "com_offset": Series((2,), "m", "stabiliser's CoM set-point offset"),
    "foot_tilt": Series((4,), "rad", "stabiliser's left roll, pitch, right roll, pitch"),
    "foot_height": Series((2,), "m", "stabiliser's left, right sole height offsets"),
    "zmp_margin": Series((), "m", "measured ZMP's distance inside the support polygon"),
    "push_force": Series((3,), "N", "external force on the base, world frame"),
    "command": Series((3,), "m/s, m/s, rad/s", "velocity command the walker planned for"),
    "drag_force": Series((3,), "N", "viewer mouse drag's force on drag_point, world frame"),
    "drag_point": Series((3,), "m", "CoM of the body the viewer drags (0 when none)"),
}

#: Per-run arrays that are not one row a tick.
RUN_ARRAYS: dict[str, str] = {
    "footsteps": "(k, 4) t_land [s], x [m], y [m], yaw [rad] of each landed foothold",
    "footstep_side": "(k,) 0 left, 1 right, of each landed foothold",
    "link_poses": "(n, bodies, 7) x y z [m], qw qx qy qz of every body (recording only)",
    "link_names": "(bodies,) the bodies of link_poses (recording only)",
}

#: The series each loop logs.
LIPM_SERIES = ("t", "com", "com_ref", "com_vel", "zmp", "zmp_ref", "waist_yaw", "contact")
STAND_SERIES = (
    "t", "base_pos", "base_quat", "com", "zmp", "left_sole", "right_sole", "contact",
)  # fmt: skip
WALK_SERIES = tuple(key for key in TICK_SERIES if key != "waist_yaw")


class TrajectoryLog:
    """Preallocated per-tick arrays of some of :data:`TICK_SERIES`; ``log[key][n] = value``.

    The float series are column blocks of one (n_samples, columns) matrix, so that
    :meth:`record` writes a tick's row in one call; the bool series are arrays of their own.

    Args:
        n_samples: the most samples the run can log.
        keys: the series to log.
    """

    def __init__(self, n_samples: int, keys: tuple[str, ...]):
        unknown = set(keys) - set(TICK_SERIES)
        if unknown:
            raise KeyError(f"not in the trajectory schema: {sorted(unknown)}")
        floats = [key for key in keys if TICK_SERIES[key].dtype is not bool]
        widths = {key: int(np.prod(TICK_SERIES[key].shape)) for key in floats}
        self._rows = np.zeros((n_samples, sum(widths.values())))
        self.arrays: dict[str, np.ndarray] = {}
        column = 0
        for key in keys:
            series = TICK_SERIES[key]
            if key in widths:
                block = self._rows[:, column : column + widths[key]]  # a view
                self.arrays[key] = block[:, 0] if series.shape == () else block
                column += widths[key]
            else:
                self.arrays[key] = np.zeros((n_samples, *series.shape), dtype=series.dtype)
        self._float_keys = floats
        self._float_sources: list[np.ndarray] = []
        self._bool_bound: list[tuple[np.ndarray, np.ndarray]] = []

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]

    def bind(self, sources: dict[str, np.ndarray]) -> None:
        """Log each series from a live buffer: :meth:`record` copies them all.

        Args:
            sources: for every series of the log, an array of the sample's shape that the
                loop updates in place (a view of the simulator's state, a controller's
                output buffer); it is read at every :meth:`record`, so it must never be
                replaced by a new array.

        Raises:
            KeyError: if a series has no source, or a source no series.
            ValueError: if a source's shape is not its series', or a float source is not
                an array that a flat view can read (a copy would not follow its updates).
        """
        if set(sources) != set(self.arrays):
            raise KeyError(
                f"sources differ from the log's series: {sorted(set(sources) ^ set(self.arrays))}"
            )
        for key, source in sources.items():
            if np.shape(source) != TICK_SERIES[key].shape:
                raise ValueError(
                    f"source {key!r}: shape {np.shape(source)}, expected {TICK_SERIES[key].shape}"
                )
        self._float_sources = [_flat_view(key, sources[key]) for key in self._float_keys]
        self._bool_bound = [
            (self.arrays[key], source)
            for key, source in sources.items()
            if key not in self._float_keys
        ]

    def record(self, n: int) -> None:
        """Copy every bound source into sample ``n``: the float row in one call."""
        if self._float_sources:
            np.concatenate(self._float_sources, out=self._rows[n])
        for series, source in self._bool_bound:
            series[n] = source

    def trimmed(self, n_logged: int) -> dict[str, np.ndarray]:
        """The first ``n_logged`` samples of every series (contiguous copies of the float ones)."""
        return {key: np.ascontiguousarray(values[:n_logged]) for key, values in self.arrays.items()}


def _flat_view(key: str, source: np.ndarray) -> np.ndarray:
    """``source`` as a 1-D view (a scalar's as one entry), for :meth:`TrajectoryLog.record`."""
    if not isinstance(source, np.ndarray):
        raise ValueError(f"source {key!r} is not an array updated in place")
    flat = source.view()
    try:
        flat.shape = (source.size,)  # raises where only a copy could be flat
    except AttributeError as error:
        raise ValueError(f"source {key!r} cannot be read through a flat view") from error
    return flat


def check(trajectory: dict[str, np.ndarray]) -> None:
    """Raise ``KeyError`` for an array the schema does not know, ``ValueError`` for a bad shape."""
    n = len(trajectory["t"])
    for key, values in trajectory.items():
        if key in TICK_SERIES:
            expected = (n, *TICK_SERIES[key].shape)
            if values.shape != expected:
                raise ValueError(f"trajectory {key!r}: shape {values.shape}, expected {expected}")
        elif key not in RUN_ARRAYS:
            raise KeyError(f"trajectory {key!r} is not in the trajectory schema")
