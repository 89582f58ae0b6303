"""Scenarios: what a run is asked to do (a velocity command over time) and with what parameters."""

from sim.scenario.spec import (
    SCENARIO_DIR,
    CommandLimits,
    CommandSegment,
    Scenario,
    available,
    load,
    parse,
    velocity_limits,
)

__all__ = [
    "CommandLimits",
    "SCENARIO_DIR",
    "CommandSegment",
    "Scenario",
    "available",
    "load",
    "parse",
    "velocity_limits",
]
