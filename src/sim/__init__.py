"""sim: a full-body humanoid walking stack built on a basis-function linear MPC.

``sim.walk("forward")`` runs a scenario and returns its result (:func:`sim.runs.simulate.walk`).
"""

from sim.proxsuite_build import import_generic_proxsuite

__version__ = "0.1.0"

import_generic_proxsuite()  # before any sim module imports proxsuite: reproducible solves


def __getattr__(name: str):
    """``sim.walk``, imported on first use so that ``import sim`` stays light."""
    if name == "walk":
        from sim.runs.simulate import walk

        return walk
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
