"""What can go wrong in the world, on purpose: pushes, model errors, sensor noise and delay.

A scenario schedules them (``[[push]]``, ``[model]``); the controller is never told. The
simulated robot changes (its torso mass, its friction) while the controller keeps the
nominal model, and what the controller measures is noisy and late.
"""

from collections import deque
from dataclasses import dataclass

import numpy as np

from sim.world.terrain import GEOM_PREFIX as TERRAIN_GEOM_PREFIX


@dataclass(frozen=True)
class Push:
    """An external force on the base.

    Attributes:
        time_s: when it starts [s].
        duration_s: how long it lasts [s].
        force_n: (f_x, f_y, f_z) in the world frame [N].
    """

    time_s: float
    duration_s: float
    force_n: tuple[float, float, float]

    @property
    def impulse_n_s(self) -> float:
        """|F| times the duration [N·s]."""
        return float(np.linalg.norm(self.force_n) * self.duration_s)

    def active(self, t: float) -> bool:
        """The push acts at time t."""
        return self.time_s <= t < self.time_s + self.duration_s


@dataclass(frozen=True)
class ModelErrors:
    """How the simulated robot and its sensors differ from what the controller assumes.

    Attributes:
        torso_mass_scale: the torso's mass is multiplied by this (1: nominal).
        friction: sole-floor friction coefficient (None: the model's, 1.0).
        imu_noise_rad: standard deviation of the IMU orientation noise, per axis [rad].
        force_noise_n: standard deviation of the F/T force noise, per axis [N]
            (torques get the same noise times 0.05 m).
        encoder_noise_rad: standard deviation of the joint encoder noise [rad].
        sensing_delay_ms: the controller sees the sensors this many ticks late [ms].
        noslip_iterations: iterations of MuJoCo's no-slip solver after the main one (0:
            off, the default). MuJoCo's contacts are soft: under a sustained tangential
            load a sole creeps, a few mm/s standing on a 5° slope (friction 1, where a
            real sole would hold); the no-slip solver removes that creep.
        friction_cone: MuJoCo's friction cone, ``pyramidal`` or ``elliptic`` (None: the
            scene's, pyramidal). Elliptic is the round cone of Coulomb's law; the pyramid
            approximates it with four edges.
        impratio: MuJoCo's ratio of frictional to normal constraint impedance, ≥ 1 (None:
            the scene's, 1). Above 1 (elliptic cones only) the soft contacts hold a
            sustained tangential load with less creep.
    """

    torso_mass_scale: float = 1.0
    friction: float | None = None
    imu_noise_rad: float = 0.0
    force_noise_n: float = 0.0
    encoder_noise_rad: float = 0.0
    sensing_delay_ms: int = 0
    noslip_iterations: int = 0
    friction_cone: str | None = None
    impratio: float | None = None

    @property
    def nominal(self) -> bool:
        """Nothing is perturbed."""
        return self == ModelErrors()


TORSO_BODY = "torso_2_link"
#: ``friction_cone``'s values, in the order of MuJoCo's ``mjtCone`` (0 pyramidal, 1 elliptic).
FRICTION_CONES = ("pyramidal", "elliptic")
#: the geoms whose friction ``friction`` sets (and the terrain's, ``terrain_<i>``)
FRICTION_GEOMS = ("floor", "left_sole_box", "right_sole_box")


def perturb_model(model, errors: ModelErrors) -> None:
    """Apply the model errors to a MuJoCo model in place (mass, friction, contact solver)."""
    if errors.torso_mass_scale != 1.0:
        body = model.body(TORSO_BODY).id
        model.body_mass[body] *= errors.torso_mass_scale
        model.body_inertia[body] *= errors.torso_mass_scale
    if errors.friction is not None:
        terrain = [
            i for i in range(model.ngeom) if model.geom(i).name.startswith(TERRAIN_GEOM_PREFIX)
        ]
        for geom in [*(model.geom(name).id for name in FRICTION_GEOMS), *terrain]:
            model.geom_friction[geom, 0] = errors.friction
    if errors.noslip_iterations:
        model.opt.noslip_iterations = errors.noslip_iterations
    if errors.friction_cone is not None:
        model.opt.cone = FRICTION_CONES.index(errors.friction_cone)
    if errors.impratio is not None:
        model.opt.impratio = errors.impratio


class SensorChannel:
    """What the controller reads of the sensors: noisy and delayed copies.

    Args:
        errors: noise levels and delay.
        seed: random seed (same seed, same noise).
    """

    def __init__(self, errors: ModelErrors, seed: int):
        self.errors = errors
        self.rng = np.random.default_rng(seed)
        self._buffer: deque = deque(maxlen=max(1, errors.sensing_delay_ms + 1))

    def read(self, joints: np.ndarray, quat_wxyz: np.ndarray, wrenches: np.ndarray):
        """Take this tick's true readings; return the ones the controller sees now.

        Returns:
            (joints, quat_wxyz, wrenches), copies, delayed by ``sensing_delay_ms`` ticks.
        """
        e = self.errors
        joints = joints.copy()
        quat = quat_wxyz.copy()
        wrenches = wrenches.copy()
        if e.encoder_noise_rad > 0.0:
            joints += self.rng.normal(0.0, e.encoder_noise_rad, joints.shape)
        if e.imu_noise_rad > 0.0:
            quat = _rotate_small(quat, self.rng.normal(0.0, e.imu_noise_rad, 3))
        if e.force_noise_n > 0.0:
            wrenches[:, :3] += self.rng.normal(0.0, e.force_noise_n, (2, 3))
            wrenches[:, 3:] += self.rng.normal(0.0, 0.05 * e.force_noise_n, (2, 3))
        self._buffer.append((joints, quat, wrenches))
        return self._buffer[0]


def _rotate_small(quat_wxyz: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """The orientation rotated by a small rotation vector (world frame)."""
    half = 0.5 * angles
    dq = np.array([1.0, half[0], half[1], half[2]])
    w1, x1, y1, z1 = dq
    w2, x2, y2, z2 = quat_wxyz
    out = np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    return out / np.linalg.norm(out)
