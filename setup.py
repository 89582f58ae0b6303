"""The optional compiled parts: the IK's C++ tick and the position QP's active-set kernel.

Everything else of the package is declared in ``pyproject.toml``.

The active-set kernel (``native/qp/active_set.c``, plain C with no dependencies) becomes
``sim/planner/_active_set*.so``, loaded with ctypes by ``sim.planner.active_set_native``;
without a compiler the install goes on without it and the Python passes are used.

The IK's tick (``native/ik/ik_tick.cpp``) is compiled
against the ``libpinocchio`` wheel (headers, ``libpinocchio_default``) and ``cmeel-eigen``'s
headers of the build environment (``[build-system] requires``), into
``sim/controller/ik/_ik_tick*.so``: a plain shared library that ``sim.controller.ik.native``
loads with ctypes (it has no Python module init). Without a compiler the install goes on
without it (``optional``): the Python tick is the default.
"""

import importlib.metadata
from pathlib import Path

from setuptools import Extension, setup


def _cmeel_prefix(distribution: str) -> str:
    """The ``cmeel.prefix`` folder an installed cmeel wheel put its files in."""
    return str(Path(str(importlib.metadata.distribution(distribution).locate_file("cmeel.prefix"))))


def _active_set_kernel() -> Extension:
    """The position QP's active-set kernel: one C file, the C library only."""
    return Extension(
        "sim.planner._active_set",
        sources=["native/qp/active_set.c"],
        extra_compile_args=["-std=c99", "-O2", "-g0", "-fvisibility=hidden"],
        libraries=["m"],
        language="c",
        optional=True,
    )


def _ik_tick() -> list[Extension]:
    """The IK's C++ tick, when the build requirements (Pinocchio, Eigen) are there."""
    try:
        pinocchio, eigen = _cmeel_prefix("libpinocchio"), _cmeel_prefix("cmeel-eigen")
    except importlib.metadata.PackageNotFoundError:  # a build without the build requirements
        return []
    return [
        Extension(
            "sim.controller.ik._ik_tick",
            sources=["native/ik/ik_tick.cpp", "native/ik/stabiliser.cpp"],
            depends=["native/ik/estimator.hpp"],
            include_dirs=[f"{eigen}/include/eigen3", f"{pinocchio}/include"],
            define_macros=[
                # what the libpinocchio wheel's CMake targets ask of their users
                ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None),
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                ("NDEBUG", None),
            ],
            extra_compile_args=[
                "-std=c++17",
                "-O3",
                "-g0",
                "-fvisibility=hidden",
                "-Wno-deprecated-declarations",
            ],
            library_dirs=[f"{pinocchio}/lib"],
            libraries=["pinocchio_default", "boost_serialization"],
            # site-packages/sim/controller/ik -> site-packages/cmeel.prefix/lib
            runtime_library_dirs=["$ORIGIN/../../../cmeel.prefix/lib"],
            language="c++",
            optional=True,
        )
    ]


setup(ext_modules=[_active_set_kernel(), *_ik_tick()])
