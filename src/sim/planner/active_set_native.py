"""The guessed active set in C (``native/qp/active_set.c``): the library and its ctypes seam.

:class:`NativeActiveSetQp` is :class:`sim.planner.active_set.ActiveSetQp` with the passes
and the KKT point computed in one C call: the same iteration and the same acceptance test
(proxsuite's stopping test, the multipliers' signs, the rows of A at their bounds), with
H's Cholesky factor (made at the first solve, kept) in place of its inverse. Both give the
QP's optimum to round-off, so their plans agree to round-off, not to the last bit.

The library is a plain shared object with a C interface and no dependencies, built by
``pip install`` (``setup.py``: the optional extension ``sim.planner._active_set``) or by
``native/qp/build.sh`` in a checkout. It is looked for at ``$SIM_QP_LIBRARY``, else beside
this module, else in the checkout's ``native/qp/``. ``SolverSettings.active_set_backend``
chooses it: ``auto`` (the default) uses it when it is found and the Python one otherwise.
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import numpy as np

from sim.errors import BadInput
from sim.native_libraries import find_library
from sim.planner.active_set import MAX_PASSES

LIBRARY_NAME = "libsim_active_set.so"  # native/qp/build.sh's
EXTENSION_NAME = "_active_set"  # setup.py's, with an extension suffix
ABI_VERSION = 2  # native/qp/active_set.c: SIM_ABI_VERSION


#: the struct's buffer addresses, in its order
_POINTERS = (
    "h", "factor", "g", "c", "lower", "upper", "guess", "active", "z", "lambda_", "work", "rows",
)  # fmt: skip


class _Problem(ctypes.Structure):
    """``Problem`` of ``native/qp/active_set.c``: sizes, settings and buffer addresses."""

    _fields_ = [
        ("n", ctypes.c_int64),
        ("n_in", ctypes.c_int64),
        ("max_passes", ctypes.c_int64),
        ("factored", ctypes.c_int64),
        ("eps_abs", ctypes.c_double),
        *[(name, ctypes.c_void_p) for name in _POINTERS],
        ("passes", ctypes.c_int64),
    ]


def library_path() -> Path | None:
    """Where the compiled kernel is, or None when it is not built."""
    here = Path(__file__).resolve().parent
    return find_library(
        "SIM_QP_LIBRARY", here, EXTENSION_NAME, here.parents[2] / "native" / "qp" / LIBRARY_NAME
    )


@functools.cache
def load() -> ctypes.CDLL:
    """The library, its functions typed (loaded once per process).

    Raises:
        BadInput: if it is not built, or is of another interface version.
    """
    path = library_path()
    if path is None:
        raise BadInput(
            "the active-set kernel is not built: reinstall sim where a C compiler is, run "
            'native/qp/build.sh, or use the Python one ([solver] active_set_backend = "python")'
        )
    lib = ctypes.CDLL(str(path))
    lib.sim_active_set_abi.restype = ctypes.c_int64
    if lib.sim_active_set_abi() != ABI_VERSION:
        raise BadInput(f"the active-set kernel at {path} is of another version: rebuild it")
    for function in (lib.sim_active_set_solve, lib.sim_active_set_factor):
        function.argtypes = [ctypes.c_void_p]
        function.restype = ctypes.c_int64
    return lib


def available() -> bool:
    """Whether the kernel is built and loads."""
    try:
        load()
    except (BadInput, OSError):
        return False
    return True


def _address(array: np.ndarray) -> int:
    """The address of a contiguous float64 (or int64) array's first element.

    ``ctypes.c_char.from_buffer`` is ten times quicker than ``ndarray.ctypes.data``; it
    needs a writable buffer, read-only arrays take the slow way.
    """
    if not array.flags.c_contiguous:
        raise BadInput("the active-set kernel needs contiguous arrays")
    try:
        return ctypes.addressof(ctypes.c_char.from_buffer(array))
    except (TypeError, ValueError):  # read-only
        return array.ctypes.data


class Workspace:
    """The kernel's problem struct and scratch buffers, shared by the QPs of one solver.

    Solves are one at a time, so every :class:`NativeActiveSetQp` of a solver uses the
    same scratch (grown to the largest problem); only H's factor is kept per Hessian.

    Raises:
        BadInput: if the kernel is not built.
    """

    def __init__(self):
        lib = load()
        self.call, self.factor = lib.sim_active_set_solve, lib.sim_active_set_factor
        self.problem = _Problem(max_passes=MAX_PASSES)
        self.address = ctypes.addressof(self.problem)
        self.n, self.n_in = -1, -1

    def size(self, n: int, n_in: int) -> None:
        """Make the problem n variables and n_in rows (the scratch only grows)."""
        p = self.problem
        p.n, p.n_in = n, n_in
        if n <= self.n and n_in <= self.n_in:
            return
        n, n_in = max(n, self.n), max(n_in, self.n_in)
        self.n, self.n_in = n, n_in
        self.z, self.lambda_ = np.zeros(n), np.zeros(n_in)
        self.active = np.zeros(n_in)
        self.work = np.zeros((n_in + 4) * n + n_in * (n_in + 3))
        self.rows = np.zeros(n_in, dtype=np.int64)
        p.z, p.lambda_, p.active = _address(self.z), _address(self.lambda_), _address(self.active)
        p.work, p.rows = _address(self.work), _address(self.rows)


class NativeActiveSetQp:
    """The QPs of one Hessian H, solved from a guessed active set in C.

    Args:
        h: H (n x n), positive definite; kept (not copied): it must not change.
        workspace: the solver's scratch (``DenseQpSolver``'s); a new one if None.

    Raises:
        BadInput: if the kernel is not built.
    """

    def __init__(self, h: np.ndarray, workspace: Workspace | None = None):
        self.workspace = workspace or Workspace()
        self.h = np.ascontiguousarray(h, dtype=float)
        self._factor = np.empty(h.shape)
        self._h_address, self._factor_address = _address(self.h), _address(self._factor)
        self._factored = 0  # 1 once the kernel wrote H's factor
        self._rows: tuple = (None, None, None)  # (c, lower, upper) of the addresses below
        self._row_addresses = (0, 0, 0)

    def bind(self, c: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        """Keep the addresses of the rows and bounds this H is solved with (read in place).

        The generator fills each layout's rows in place, so a layout's are bound once
        (with its condensing); other arrays are bound when a solve gets them.
        """
        for array in (c, lower, upper):
            if array.dtype != np.float64:
                raise BadInput("the active-set kernel needs float64 rows and bounds")
        self._rows = (c, lower, upper)
        self._row_addresses = (_address(c), _address(lower), _address(upper))

    def prepare(self) -> None:
        """Factor H now (with the layout's condensing) rather than at the first solve."""
        if self._factored:
            return
        w = self.workspace
        p = w.problem
        p.n = self.h.shape[0]
        p.h, p.factor, p.factored = self._h_address, self._factor_address, 0
        w.factor(w.address)
        self._factored = p.factored  # 0 if H is not positive definite: solves refuse

    def solve(
        self,
        g: np.ndarray,
        c: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        active: np.ndarray,
        eps_abs: float,
    ) -> tuple[np.ndarray, np.ndarray, int] | None:
        """As :meth:`sim.planner.active_set.ActiveSetQp.solve`.

        c, lower, upper, g and the guess are read where they are; none is modified.
        """
        rows = self._rows
        if rows[0] is not c or rows[1] is not lower or rows[2] is not upper:
            self.bind(c, lower, upper)
        if g.dtype != np.float64 or active.dtype != np.float64:
            g, active = np.ascontiguousarray(g, dtype=float), np.asarray(active, dtype=float)
        w = self.workspace
        n, n_in = self.h.shape[0], c.shape[0]
        w.size(n, n_in)
        p = w.problem
        p.c, p.lower, p.upper = self._row_addresses
        p.h, p.factor, p.factored = self._h_address, self._factor_address, self._factored
        p.g, p.guess = _address(g), _address(active)
        p.eps_abs = eps_abs
        ok = w.call(w.address)
        self._factored = p.factored
        if not ok:
            return None
        return w.z[:n].copy(), w.lambda_[:n_in].copy(), p.passes
