"""proxsuite's generic build, so that one seed gives one run, bit for bit, in any process.

proxsuite ships three builds of its solvers and loads the widest the CPU runs: AVX-512,
then AVX2, then generic (SSE2). In the AVX builds the result of a solve depends on
where proxsuite's own buffers (its LDLT factor and workspace) sit on the heap: the same
QP can give answers that differ in the last bits, in one process as in two. Plain heap
memory is 16-byte aligned, and with 32- or 64-byte vectors the buffer's address decides
how a sum is split into vectors, and so how it rounds. The heap's layout changes between
processes (hash seed, environment, file names), so runs with the same seed would differ
from the first MPC solve on. The generic build's 16-byte vectors match that alignment:
every address gives the same answer. On QPs as small as ours it is as fast as the AVX
builds.

``sim/__init__.py`` calls :func:`import_generic_proxsuite`, so importing any part of
``sim`` first is enough, for the CLI and for library users.
"""

import sys
import types
import warnings

GENERIC_MODULE = "proxsuite.proxsuite_pywrap"
_CPU_CHECKS = "proxsuite.instructionset"


def import_generic_proxsuite() -> None:
    """Import proxsuite with its generic build (a warning if it was imported already).

    ``proxsuite/__init__.py`` picks its build by asking ``proxsuite.instructionset``
    whether the CPU has AVX-512 or AVX2. For the import, a stand-in answering "no" takes
    that module's place; it is removed afterwards, so the real one still answers later.
    """
    loaded = sys.modules.get("proxsuite")
    if loaded is not None:
        _warn_if_vectorised(loaded)
        return
    stand_in = types.ModuleType(_CPU_CHECKS)
    stand_in.has_AVX512F = stand_in.has_AVX2 = lambda: False
    sys.modules[_CPU_CHECKS] = stand_in
    try:
        import proxsuite
    finally:
        del sys.modules[_CPU_CHECKS]
    if vars(proxsuite).get("instructionset") is stand_in:
        del proxsuite.instructionset


def _warn_if_vectorised(proxsuite: types.ModuleType) -> None:
    build = getattr(vars(proxsuite).get("_submodule"), "__name__", GENERIC_MODULE)
    if build != GENERIC_MODULE:
        warnings.warn(
            f"proxsuite was imported before sim and loaded {build}: runs with the same seed "
            "can differ by ~1e-14 between processes. Import sim before proxsuite.",
            RuntimeWarning,
            stacklevel=3,
        )
