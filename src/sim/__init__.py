"""sim: a full-body humanoid walking stack built on a basis-function linear MPC."""

__version__ = "0.1.0"
