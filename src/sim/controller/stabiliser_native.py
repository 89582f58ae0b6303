"""The stabiliser's tick in C++ (``[control] ik_backend = "cpp"``): :class:`CompiledStabiliser`.

:meth:`sim.controller.stabiliser.Stabiliser.update` is a few hundred float operations on
2-vectors in Python. The IK's compiled library (``native/ik/stabiliser.cpp``, no Pinocchio
in it) does its steps 1-4 with the same operations in the same order, reading the walk
reference, the estimate and the wrenches from their NumPy buffers and writing the
stabiliser's output in place, so the output is the Python one to the last bit
(``tests/test_stabiliser_native.py``); the CoM admittance (step 5, off by default) stays
in Python.
"""

from __future__ import annotations

import ctypes

import numpy as np

from sim.controller.estimator import ComEstimate
from sim.controller.ik.native import load_library
from sim.controller.references import WalkReference
from sim.controller.stabiliser import Stabiliser, StabiliserConfig, StabiliserOutput
from sim.errors import BadInput


class CompiledStabiliser(Stabiliser):
    """:class:`Stabiliser` with its tick in C++; the same arguments and output.

    The library holds the reference's, the estimate's and the output's buffers: it binds to
    the reference and estimate of the first :meth:`update`, and again when they change.

    Raises:
        BadInput: if the library is not built.
    """

    def __init__(
        self,
        config: StabiliserConfig,
        dt_s: float,
        mass_kg: float,
        com_height_m: float,
        sole_half_extents_m: tuple[float, float],
    ):
        super().__init__(config, dt_s, mass_kg, com_height_m, sole_half_extents_m)
        self._lib = load_library()
        self._update = self._lib.sim_stabiliser_update
        c = config
        self._config_scalars = np.array(
            [dt_s, self.omega, 1.0 if c.enabled else 0.0, c.dcm_gain, c.dcm_integral_gain,
             c.dcm_integral_leak_s, c.dcm_integral_max_m, *self._inner_half, c.foot_damping,
             c.foot_tilt_rate_max, c.foot_tilt_max_rad, c.foot_tilt_leak_s,
             c.force_difference_gain, c.force_difference_leak_s, c.force_difference_max_m,
             c.contact_force_n, self.weight_n, 1.0 if c.hold_edge_cop else 0.0],
            dtype=float,
        )  # fmt: skip
        self._wrenches = np.zeros((2, 6))
        self._load_ratio = np.array([self.out.left_load_ratio])
        # the planned contacts (1 or 0) and the foot that landed last (-1: none yet)
        self._state = np.array([1.0, 1.0, -1.0])
        self._handle = None
        self._bound: tuple[WalkReference, ComEstimate] | None = None

    def __reduce__(self):
        raise TypeError("the C++ stabiliser is bound to its buffers: build a new one")

    def __del__(self):
        self._release()

    def _release(self) -> None:
        handle = getattr(self, "_handle", None)
        if handle is not None:
            self._lib.sim_stabiliser_destroy(handle)
            self._handle = None

    def _bind(self, reference: WalkReference, estimate: ComEstimate) -> None:
        """Hand the library this reference's, estimate's and output's buffers."""
        out: StabiliserOutput = self.out
        buffers = [
            estimate.position_m, estimate.velocity_m_s, reference.com, reference.zmp,
            reference.sole_pose, self._wrenches, self.dcm_integral, out.dcm_error,
            out.zmp_desired, out.foot_tilt, out.foot_height, self._load_ratio, self._state,
        ]  # fmt: skip
        flags = [reference.in_contact, reference.scheduled_contact]
        for buffer in buffers:
            if not (buffer.dtype == np.float64 and buffer.flags.c_contiguous):
                raise BadInput("the stabiliser's buffers must be contiguous float64 arrays")
        for flag in flags:
            if not (flag.dtype == np.bool_ and flag.flags.c_contiguous and flag.size == 2):
                raise BadInput("the reference's contacts must be two contiguous booleans")
        self._release()
        self._buffers = buffers + flags  # kept alive with the pointers the library holds
        pointers = (ctypes.c_void_p * len(buffers))(*[b.ctypes.data for b in buffers])
        flag_pointers = (ctypes.c_void_p * len(flags))(*[f.ctypes.data for f in flags])
        self._handle = ctypes.c_void_p(
            self._lib.sim_stabiliser_create(
                self._config_scalars.ctypes.data, pointers, flag_pointers
            )
        )
        self._bound = (reference, estimate)

    def update(
        self,
        reference: WalkReference,
        estimate: ComEstimate,
        wrenches: np.ndarray,
        zmp_measured: np.ndarray | None = None,
    ) -> StabiliserOutput:
        """:meth:`Stabiliser.update` in one call to the library (step 5 here)."""
        bound = self._bound
        if bound is None or bound[0] is not reference or bound[1] is not estimate:
            self._bind(reference, estimate)
        self._wrenches[:] = wrenches
        self._update(self._handle)
        self.out.left_load_ratio = self._load_ratio[0]
        self._admit_com(zmp_measured)
        return self.out
