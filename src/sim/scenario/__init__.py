"""Scenarios: what a run is asked to do (a velocity command over time) and with what parameters.

``spec`` holds the :class:`Scenario` itself, ``parse`` validates a TOML file's content into
one, ``library`` finds the shipped scenarios and loads a scenario by name or path.
"""

from sim.scenario.feasibility import velocity_limits
from sim.scenario.library import available, library_path, load
from sim.scenario.parse import parse
from sim.scenario.spec import CommandLimits, CommandSegment, Scenario

__all__ = [
    "CommandLimits",
    "CommandSegment",
    "Scenario",
    "available",
    "library_path",
    "load",
    "parse",
    "velocity_limits",
]
