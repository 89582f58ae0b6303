"""Scenarios: what a run is asked to do (a velocity command over time) and with what parameters."""

from sim.scenario.spec import (
    CommandLimits,
    CommandSegment,
    Scenario,
    available,
    library_path,
    load,
    parse,
    velocity_limits,
)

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
