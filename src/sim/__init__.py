"""sim: a full-body humanoid walking stack built on a basis-function linear MPC."""

from sim.proxsuite_build import import_generic_proxsuite

__version__ = "0.1.0"

import_generic_proxsuite()  # before any sim module imports proxsuite: reproducible solves
