"""The optional C++ tick of the whole-body IK (``native/ik/ik_tick.cpp``).

Everything else of the package is declared in ``pyproject.toml``. The tick is compiled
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


def _extensions() -> list[Extension]:
    try:
        pinocchio, eigen = _cmeel_prefix("libpinocchio"), _cmeel_prefix("cmeel-eigen")
    except importlib.metadata.PackageNotFoundError:  # a build without the build requirements
        return []
    return [
        Extension(
            "sim.controller.ik._ik_tick",
            sources=["native/ik/ik_tick.cpp"],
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


setup(ext_modules=_extensions())
