"""The IK's tick in C++ (``IkConfig.backend = "cpp"``): the library and its ctypes seam.

``native/ik/ik_tick.cpp`` does what :meth:`WholeBodyIk.solve` does with the default tasks
(CoM, both soles, torso, posture): kinematics, the stacked rows, the normal equations, the
bounds and, when the bounds hold, the integration. It reads and writes the solver's own
NumPy buffers, so the solver's properties read the same with either backend; the ticks
where a joint bound is active still go through the Python solver's box QP (proxsuite).

The library is a plain shared object with a C interface (no Python or boost.python ABI
between it and us), compiled against the ``libpinocchio`` wheel's Pinocchio: by
``pip install`` (``setup.py``: the optional extension ``sim.controller.ik._ik_tick``) or by
``native/ik/build.sh`` in a checkout. It is looked for at ``$SIM_IK_LIBRARY``, else beside
this module, else in the checkout's ``native/ik/``. It is loaded after ``pinocchio``, whose
Python module has already loaded the ``libpinocchio_default`` and ``libboost_serialization``
it links to, so it uses the process's copies; it refuses to run against another
Pinocchio version than it was compiled for.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from sim.controller.ik.tasks import ComTask, PostureTask, SoleTask, TorsoOrientationTask
from sim.errors import BadInput
from sim.native_libraries import find_library

if TYPE_CHECKING:
    from sim.controller.ik.solver import WholeBodyIk
    from sim.controller.ik.targets import IkTargets

LIBRARY_NAME = "libsim_ik.so"  # native/ik/build.sh's
EXTENSION_NAME = "_ik_tick"  # setup.py's, with an extension suffix
_TARGET_SIZE = 42  # native/ik/ik_tick.cpp: TargetOffset
_FLAT_TARGET_SIZE = 30  # the head and both soles' yaw, roll, pitch (kLeftAngles, kRightAngles)
_ANGLES_FLAG = 4  # native/ik/ik_tick.cpp: kAnglesFlag
_ERROR_SIZE = 1024


def library_path() -> Path | None:
    """Where the compiled tick is, or None when it is not built."""
    here = Path(__file__).resolve().parent
    return find_library(
        "SIM_IK_LIBRARY", here, EXTENSION_NAME, here.parents[3] / "native" / "ik" / LIBRARY_NAME
    )


def load_library() -> ctypes.CDLL:
    """The library, its functions typed (the IK's tick and the estimator's kinematics).

    Raises:
        BadInput: if it is not built, or was built for another Pinocchio.
    """
    path = library_path()
    if path is None:
        raise BadInput(
            "the IK's C++ backend is not built: reinstall sim where a C++ compiler is, run "
            'native/ik/build.sh, or use the Python one ([control] ik_backend = "python")'
        )
    lib = ctypes.CDLL(str(path))
    pointer, i64p = ctypes.c_void_p, ctypes.POINTER(ctypes.c_int64)
    lib.sim_ik_create.argtypes = [
        ctypes.c_char_p, i64p, ctypes.POINTER(ctypes.c_double),
        ctypes.POINTER(ctypes.c_void_p), i64p, ctypes.c_int64, ctypes.c_char_p, ctypes.c_int64,
    ]  # fmt: skip
    lib.sim_ik_create.restype = pointer
    lib.sim_ik_destroy.argtypes = [pointer]
    lib.sim_ik_sizes.argtypes = [pointer, i64p]
    lib.sim_ik_tick.argtypes = [pointer, *[ctypes.c_double] * 4, ctypes.c_int]
    lib.sim_ik_tick.restype = ctypes.c_int
    lib.sim_ik_integrate.argtypes = [pointer]
    lib.sim_estimator_create.argtypes = [
        ctypes.c_char_p, i64p, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_void_p),
        ctypes.c_char_p, ctypes.c_int64,
    ]  # fmt: skip
    lib.sim_estimator_create.restype = pointer
    lib.sim_estimator_destroy.argtypes = [pointer]
    lib.sim_estimator_sizes.argtypes = [pointer, i64p]
    lib.sim_estimator_update.argtypes = [pointer]
    lib.sim_estimator_kinematics.argtypes = [pointer]
    lib.sim_stabiliser_create.argtypes = [pointer, ctypes.POINTER(pointer), ctypes.POINTER(pointer)]
    lib.sim_stabiliser_create.restype = pointer
    lib.sim_stabiliser_destroy.argtypes = [pointer]
    lib.sim_stabiliser_update.argtypes = [pointer]
    lib.sim_ik_pinocchio_version.restype = ctypes.c_char_p
    built_for = lib.sim_ik_pinocchio_version().decode()
    if built_for != pin.__version__:
        raise BadInput(
            f"the IK's C++ backend ({path}) was compiled for Pinocchio {built_for}, "
            f"this is {pin.__version__}: rebuild it"
        )
    return lib


def resolve_backend(backend: str) -> str:
    """``[control] ik_backend`` as the tick to run: ``cpp`` or ``python``.

    ``auto`` is ``cpp`` when the compiled library is there and loads (built for this
    Pinocchio), else ``python``; the two ticks agree to about 1e-12 rad.

    Raises:
        BadInput: for an unknown name, or ``cpp`` when the library is not built.
    """
    if backend == "auto":
        try:
            load_library()
        except (BadInput, OSError):
            return "python"
        return "cpp"
    if backend == "cpp":
        load_library()  # says how to build it when it is not
        return "cpp"
    if backend == "python":
        return "python"
    raise BadInput(f"ik_backend must be 'auto', 'cpp' or 'python', got {backend!r}")


def _check_default_tasks(ik: WholeBodyIk) -> PostureTask:
    """The posture task, once the task list is the default one the C++ tick implements.

    Raises:
        BadInput: if the list is not CoM, left sole, right sole, torso, posture with the
            configuration's gains and weights.
    """
    c = ik.config
    kinds = (ComTask, SoleTask, SoleTask, TorsoOrientationTask, PostureTask)
    tasks = ik.tasks
    same = len(tasks) == len(kinds) and all(
        type(task) is kind for task, kind in zip(tasks, kinds, strict=False)
    )
    if same:
        com, left, right, torso, posture = tasks
        same = (
            (com.gain, com.max_error_m, *com.weight())
            == (c.com_gain, c.com_max_error_m, *[c.com_weight] * 3)
            and [left.name, right.name] == ["left_sole", "right_sole"]
            and all(
                (sole.frame, sole.gain, *sole.weight())
                == (name, c.sole_gain, *[c.sole_position_weight] * 3,
                    *[c.sole_orientation_weight] * 3)
                for sole, name in ((left, ik.robot.left_sole_frame),
                                   (right, ik.robot.right_sole_frame))
            )
            and (torso.frame, torso.gain, *torso.weight())
            == (c.torso_frame, c.torso_gain, *[c.torso_weight] * 3)
            and posture.gain == c.posture_gain
            and bool(np.all(posture.weight() == c.posture_weight))
        )  # fmt: skip
    if not same:
        raise BadInput(
            "the IK's C++ backend implements the default tasks only (CoM, soles, torso, "
            'posture from IkConfig); use backend = "python" for other tasks'
        )
    return tasks[4]


class NativeTick:
    """The C++ tick bound to one :class:`WholeBodyIk`'s model and buffers.

    Args:
        ik: the solver (its buffers must live as long as this object; it owns both).

    Raises:
        BadInput: if the library is not built, the tasks are not the default ones, or the
            library's model differs from the solver's.
    """

    def __init__(self, ik: WholeBodyIk):
        posture = _check_default_tasks(ik)
        self._lib = lib = load_library()
        c, model = ik.config, ik.model
        self._config = np.array(
            [c.dt_s, c.com_gain, c.sole_gain, c.torso_gain, c.posture_gain, c.com_weight,
             c.sole_position_weight, c.sole_orientation_weight, c.torso_weight,
             c.posture_weight, c.damping, c.com_max_error_m],
            dtype=float,
        )  # fmt: skip
        self._targets = np.zeros(_TARGET_SIZE)
        self._head = self._targets[:24]
        self._left_rotation = self._targets[24:33].reshape(3, 3)
        self._right_rotation = self._targets[33:42].reshape(3, 3)
        #: the targets of :meth:`tick_flat` (``WholeBodyIk.flat_targets``), a view
        self.flat_targets = self._targets[:_FLAT_TARGET_SIZE]
        self._full_index = np.ascontiguousarray(ik.full_q_index, dtype=np.int64)
        self._frames = np.array(ik._frames, dtype=np.int64)
        bounds = ik.bounds
        self._position_limits = np.ascontiguousarray(bounds._position_limits)
        self._velocity_limit = np.ascontiguousarray(bounds.v_max)
        self._posture_reference = np.ascontiguousarray(posture.q_reference, dtype=float)
        buffers = [
            ik._q, ik._q_full, ik._jacobian, ik._error, ik._task_velocity, ik._hessian,
            ik._gradient, ik._v, bounds._bounds, self._position_limits, self._velocity_limit,
            self._posture_reference, self._targets,
        ]  # fmt: skip
        for buffer in buffers:
            if not (buffer.dtype == np.float64 and buffer.flags.c_contiguous):
                raise BadInput("the IK's buffers must be contiguous float64 arrays")
        self._buffers = buffers  # kept alive with the pointers below
        pointers = (ctypes.c_void_p * len(buffers))(*[b.ctypes.data for b in buffers])
        error = ctypes.create_string_buffer(_ERROR_SIZE)
        handle = lib.sim_ik_create(
            model.saveToString().encode(),
            self._frames.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
            self._config.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
            pointers,
            self._full_index.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
            ik.robot.model.nq,
            error,
            _ERROR_SIZE,
        )
        if not handle:
            raise BadInput(f"the IK's C++ backend cannot load the model: {error.value.decode()}")
        self._handle = ctypes.c_void_p(handle)
        sizes = np.zeros(3, dtype=np.int64)
        lib.sim_ik_sizes(self._handle, sizes.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)))
        if tuple(sizes) != (model.nq, model.nv, model.nframes):
            raise BadInput(f"the C++ IK's model has sizes {tuple(sizes)}, not the solver's")
        self._tick = lib.sim_ik_tick
        self._integrate = lib.sim_ik_integrate

    def __reduce__(self):
        # a copy would hold the C++ solver bound to the original's buffers
        raise TypeError("the C++ IK tick is bound to its solver's buffers: build a new solver")

    def __del__(self):
        handle = getattr(self, "_handle", None)
        if handle is not None:
            self._lib.sim_ik_destroy(handle)

    def tick(self, targets: IkTargets) -> bool:
        """One tick in C++; True when a joint bound is active and the QP must be solved.

        When False, the solver's q (reduced and full) is the new configuration; when True,
        its Hessian, gradient and bounds are this tick's, its q is untouched, and the caller
        solves the box QP into its v and calls :meth:`integrate`.
        """
        t = targets
        np.concatenate(
            (t.com_m, t.com_vel_m_s, t.left_sole_m, t.left_sole_twist, t.right_sole_m,
             t.right_sole_twist),
            out=self._head,
        )  # fmt: skip
        flags = 0
        if t.left_sole_rotation is not None:
            self._left_rotation[:] = t.left_sole_rotation
            flags = 1
        if t.right_sole_rotation is not None:
            self._right_rotation[:] = t.right_sole_rotation
            flags |= 2
        return bool(
            self._tick(
                self._handle,
                t.left_sole_yaw_rad,
                t.right_sole_yaw_rad,
                t.torso_yaw_rad,
                t.torso_yaw_rate_rad_s,
                flags,
            )
        )

    def tick_flat(self, torso_yaw_rad: float, torso_yaw_rate_rad_s: float) -> bool:
        """:meth:`tick` from :attr:`flat_targets` as they are, and the torso's yaw.

        The sole rotations are made from their angles in C++; the same return as :meth:`tick`.
        """
        return bool(
            self._tick(self._handle, 0.0, 0.0, torso_yaw_rad, torso_yaw_rate_rad_s, _ANGLES_FLAG)
        )

    def integrate(self) -> None:
        """Integrate the solver's v over one tick: q ← q ⊕ v dt, reduced and full."""
        self._integrate(self._handle)
