"""The estimator's tick in C++ (``[control] ik_backend = "cpp"``): :class:`CompiledComEstimator`.

:class:`sim.controller.estimator.ComEstimator` is about 25 Pinocchio and NumPy calls a tick
(the forward kinematics of the measured q, two frames, the CoM, and a few dozen floats of
odometry, ZMP and filtering around them). The IK's compiled library
(``native/ik/estimator.hpp``) does the same calls of the same Pinocchio and the same
scalar maths in the same order in one ctypes call, reading and writing this estimator's
own NumPy buffers, so the estimate and every attribute read the same as the Python one's,
to the last bit (``tests/test_estimator_native.py``).
"""

from __future__ import annotations

import ctypes

import numpy as np

from sim.controller.estimator import ComEstimator, EstimatorConfig
from sim.controller.ik.native import load_library
from sim.errors import BadInput
from sim.robot.model import Robot

_KINEMATICS_SIZE = 15  # native/ik/estimator.hpp: kKinematicsSize
_ERROR_SIZE = 1024


class CompiledComEstimator(ComEstimator):
    """:class:`ComEstimator` with its tick in C++; the same arguments and attributes.

    Raises:
        BadInput: if the library is not built, or its model differs from the robot's.
    """

    def __init__(self, robot: Robot, dt_s: float, config: EstimatorConfig | None = None):
        # anchor side, anchor's world position (3), started: the library's state, here
        self._state = np.zeros(5)
        super().__init__(robot, dt_s, config)
        self._lib = lib = load_library()
        self._wrenches = np.zeros((2, 6))
        self._kinematics = np.zeros(_KINEMATICS_SIZE)
        lipm = self.lipm
        (a11, a12), (a21, a22) = lipm._a_scalars
        self._config_scalars = np.array(
            [dt_s, self._alpha, self.config.zmp_min_force_n,
             1.0 if self.config.velocity == "lipm_kalman" else 0.0,
             a11, a12, a21, a22, *lipm._b_scalars, *lipm._gain_scalars],
            dtype=float,
        )  # fmt: skip
        buffers = [
            self._q, self._wrenches, self._state, self.odometry_com, self.com,
            self.com_velocity, self.zmp, self.soles, self.sole_tilts, lipm.position,
            lipm.velocity, self._kinematics,
        ]  # fmt: skip
        for buffer in buffers:
            if not (buffer.dtype == np.float64 and buffer.flags.c_contiguous):
                raise BadInput("the estimator's buffers must be contiguous float64 arrays")
        self._buffers = buffers  # kept alive with the pointers the library holds
        pointers = (ctypes.c_void_p * len(buffers))(*[b.ctypes.data for b in buffers])
        frames = np.array(self._frames, dtype=np.int64)
        error = ctypes.create_string_buffer(_ERROR_SIZE)
        handle = lib.sim_estimator_create(
            self.model.saveToString().encode(),
            frames.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
            self._config_scalars.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
            pointers,
            error,
            _ERROR_SIZE,
        )
        if not handle:
            message = error.value.decode()
            raise BadInput(f"the C++ estimator cannot load the model: {message}")
        self._handle = ctypes.c_void_p(handle)
        sizes = np.zeros(2, dtype=np.int64)
        lib.sim_estimator_sizes(self._handle, sizes.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)))
        if tuple(sizes) != (self.model.nq, self.model.nframes):
            raise BadInput(f"the C++ estimator's model has sizes {tuple(sizes)}, not the robot's")
        self._update = lib.sim_estimator_update

    def __reduce__(self):
        raise TypeError("the C++ estimator is bound to its buffers: build a new one")

    def __del__(self):
        handle = getattr(self, "_handle", None)
        if handle is not None:
            self._lib.sim_estimator_destroy(handle)

    @property
    def anchor_side(self) -> int:
        """The foot the odometry stands on (0 left, 1 right)."""
        return int(self._state[0])

    @anchor_side.setter
    def anchor_side(self, side: int) -> None:
        self._state[0] = side

    def reset(
        self, anchor_side: int, anchor_world: np.ndarray, joints: np.ndarray, quat_wxyz: np.ndarray
    ) -> None:
        """Start at rest with foot ``anchor_side`` (0 left, 1 right) at ``anchor_world``."""
        self._state[:] = (anchor_side, *np.asarray(anchor_world, dtype=float).tolist(), 0.0)
        wrenches = np.zeros((2, 6))
        wrenches[anchor_side, 2] = 1.0
        self.update(joints, quat_wxyz, wrenches)

    def kinematics(self) -> list[float]:
        """:meth:`ComEstimator._python_kinematics` of the q now, in C++ (the same 15 floats)."""
        self._lib.sim_estimator_kinematics(self._handle)
        return self._kinematics.tolist()

    def update(self, joints: np.ndarray, quat_wxyz: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
        """:meth:`ComEstimator.update` in one call to the library."""
        q = self._q
        q[3:6] = quat_wxyz[1:]  # q[:3] stays 0: the odometry places the base
        q[6] = quat_wxyz[0]
        q[7:] = joints
        self._wrenches[:] = wrenches
        self._update(self._handle)
        return self.com
