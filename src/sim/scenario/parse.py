"""A scenario's TOML content, validated into a :class:`Scenario`.

A scenario file looks like::

    description = "Walk forward at 0.2 m/s for 4 s, then stop in double support."
    duration_s = 6.0

    [[command]]            # piecewise constant; zero outside the segments
    start_s = 0.0
    end_s = 4.0
    velocity = [0.2, 0.0, 0.0]   # v_x [m/s], v_y [m/s], ω_z [rad/s], robot heading frame

    [gait]                 # optional: any field of GaitTiming
    [hull]                 # optional: any field of FootHull
    [polygon]              # optional: any field of SupportPolygon
    [weights]              # optional: any field of MpcWeights
    [command_limits]       # optional: any field of CommandLimits
    [solver]               # optional: any field of SolverSettings (the MPC's QP solver)

    [[push]]               # optional: external forces on the base
    time_s = 2.35
    duration_s = 0.1
    force_n = [0.0, 150.0, 0.0]   # world frame [N]

    [model]                # optional: any field of ModelErrors (the simulated robot differs)
    [control]              # optional: any field of ControlConfig
    [[terrain]]            # optional: unmodelled ground (sim.scenario.terrain)

Everything is validated before anything runs; every problem is a ScenarioError that
says what to change.
"""

import dataclasses
import math

from sim.controller.config import ControlConfig
from sim.errors import ScenarioError
from sim.planner.config import GeneratorConfig, MpcWeights
from sim.planner.constraints import FootHull, SupportPolygon
from sim.planner.qp import SolverSettings
from sim.planner.steps import GaitTiming
from sim.scenario.feasibility import check_feasible
from sim.scenario.spec import CommandLimits, CommandSegment, Scenario
from sim.scenario.terrain import parse_terrain
from sim.world.perturbations import ModelErrors, Push

#: The scenario file's tables, each the dataclass whose fields it may set.
TABLES = {
    "gait": GaitTiming,
    "hull": FootHull,
    "polygon": SupportPolygon,
    "weights": MpcWeights,
    "command_limits": CommandLimits,
    "model": ModelErrors,
    "control": ControlConfig,
    "solver": SolverSettings,
}
_TOP_KEYS = {"description", "duration_s", "command", "push", "terrain", *TABLES}


def parse(data: dict, name: str, source: str = "<scenario>") -> Scenario:
    """Validate a scenario's TOML content."""
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise ScenarioError(
            f"{source}: unknown key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}"
        )
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError(f"{source}: description must be a string")
    if "duration_s" not in data:
        raise ScenarioError(f"{source}: missing key 'duration_s' (simulated time in seconds)")
    duration = _positive(data["duration_s"], f"{source}: duration_s")
    commands = tuple(
        _segment(seg, f"{source}: command[{i}]")
        for i, seg in enumerate(_list_of_tables(data.get("command", []), f"{source}: command"))
    )
    overrides = {
        key: _dataclass_from(cls, data.get(key, {}), f"{source}: [{key}]")
        for key, cls in TABLES.items()
    }
    config = GeneratorConfig(
        timing=overrides["gait"],
        hull=overrides["hull"],
        polygon=overrides["polygon"],
        weights=overrides["weights"],
        solver=overrides["solver"],
    )
    pushes = tuple(
        _push(push, f"{source}: push[{i}]")
        for i, push in enumerate(_list_of_tables(data.get("push", []), f"{source}: push"))
    )
    scenario = Scenario(
        name,
        description,
        duration,
        commands,
        config,
        overrides["command_limits"],
        tuple(sorted(pushes, key=lambda p: p.time_s)),
        overrides["model"],
        overrides["control"],
        parse_terrain(data.get("terrain", []), source),
    )
    check_feasible(scenario, source)
    return scenario


def _positive(value, label: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{label} must be a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ScenarioError(f"{label} must be a positive finite number, got {value}")
    return value


def _list_of_tables(value, label: str) -> list[dict]:
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ScenarioError(f"{label} must be an array of tables ([[command]])")
    return value


def _require_exactly(table: dict, keys: set[str], label: str) -> None:
    """The table has these keys, no more and no fewer."""
    if set(table) - keys:
        raise ScenarioError(f"{label}: unknown key(s) {sorted(set(table) - keys)}")
    if keys - set(table):
        raise ScenarioError(f"{label}: missing key(s) {sorted(keys - set(table))}")


def _segment(seg: dict, label: str) -> CommandSegment:
    _require_exactly(seg, {"start_s", "end_s", "velocity"}, label)
    start = _finite(seg["start_s"], f"{label}.start_s")
    end = _finite(seg["end_s"], f"{label}.end_s")
    if start < 0 or end <= start:
        raise ScenarioError(f"{label}: needs 0 <= start_s < end_s, got {start} .. {end}")
    vel = seg["velocity"]
    if not (isinstance(vel, list) and len(vel) == 3):
        raise ScenarioError(f"{label}.velocity must be [v_x, v_y, ω_z], got {vel!r}")
    return CommandSegment(start, end, tuple(_finite(v, f"{label}.velocity") for v in vel))


def _push(push: dict, label: str) -> Push:
    _require_exactly(push, {"time_s", "duration_s", "force_n"}, label)
    time_s = _finite(push["time_s"], f"{label}.time_s")
    if time_s < 0:
        raise ScenarioError(f"{label}.time_s must not be negative, got {time_s}")
    force = push["force_n"]
    if not (isinstance(force, list) and len(force) == 3):
        raise ScenarioError(f"{label}.force_n must be [f_x, f_y, f_z], got {force!r}")
    return Push(
        time_s,
        _positive(push["duration_s"], f"{label}.duration_s"),
        tuple(_finite(f, f"{label}.force_n") for f in force),
    )


def _finite(value, label: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(f"{label} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ScenarioError(f"{label} must be finite, got {value}")
    return float(value)


def _dataclass_from(cls, table, label: str):
    if not isinstance(table, dict):
        raise ScenarioError(f"{label} must be a table")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(table) - set(fields)
    if unknown:
        raise ScenarioError(f"{label}: unknown key(s) {sorted(unknown)}; allowed: {sorted(fields)}")
    values = {}
    for key, value in table.items():
        default = getattr(cls(), key)
        if isinstance(default, str) or (default is None and "str" in str(fields[key].type)):
            if not isinstance(value, str):
                raise ScenarioError(f"{label}.{key} must be a string, got {value!r}")
            values[key] = value
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise ScenarioError(f"{label}.{key} must be true or false, got {value!r}")
            values[key] = value
        elif isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ScenarioError(f"{label}.{key} must be a non-negative integer, got {value!r}")
            values[key] = value
        elif key == "replan_dcm_threshold_m" and value == math.inf:
            values[key] = value
        else:
            number = _finite(value, f"{label}.{key}")
            if key.endswith("_s") and number < 0:
                raise ScenarioError(f"{label}.{key} must not be negative, got {number}")
            values[key] = number
    return cls(**values)
