"""Scenarios: a velocity command over time and the parameters of a run, from TOML.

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

    [[push]]               # optional: external forces on the base
    time_s = 2.35
    duration_s = 0.1
    force_n = [0.0, 150.0, 0.0]   # world frame [N]

    [model]                # optional: any field of ModelErrors (the simulated robot differs)
    [control]              # optional: any field of ControlConfig

Everything is validated before anything runs; every problem is a ScenarioError that
says what to change.
"""

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

import numpy as np

from sim.controller.config import ControlConfig
from sim.errors import ScenarioError
from sim.planner.command import held_over_horizon
from sim.planner.config import GeneratorConfig, MpcWeights
from sim.planner.constraints import FootHull, SupportPolygon
from sim.planner.steps import GaitTiming
from sim.world.perturbations import ModelErrors, Push

#: The package folder holding the shipped scenarios (installed as files with the package).
_LIBRARY = "library"


@dataclass(frozen=True)
class CommandLimits:
    """How fast the command given to the pattern generator may grow.

    A step in the command from standing plans a first step too long for the robot to
    keep its balance; ramped, the command reaches walking speed within the initial double
    support.

    Attributes:
        linear_accel_m_s2: largest increase of v_x, v_y per second [m/s²].
        yaw_accel_rad_s2: largest increase of ω_z per second [rad/s²].
    """

    linear_accel_m_s2: float = 0.25
    yaw_accel_rad_s2: float = 0.25


_TABLES = {
    "gait": GaitTiming,
    "hull": FootHull,
    "polygon": SupportPolygon,
    "weights": MpcWeights,
    "command_limits": CommandLimits,
    "model": ModelErrors,
    "control": ControlConfig,
}
_TOP_KEYS = {"description", "duration_s", "command", "push", *_TABLES}


@dataclass(frozen=True)
class CommandSegment:
    """A constant velocity command over [start_s, end_s).

    Attributes:
        start_s: start time [s].
        end_s: end time [s].
        velocity: (v_x [m/s], v_y [m/s], ω_z [rad/s]) in the robot's heading frame.
    """

    start_s: float
    end_s: float
    velocity: tuple[float, float, float]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes:
        name: the file's stem.
        description: one line for humans.
        duration_s: simulated time [s].
        commands: the velocity command's segments, in time order.
        config: the pattern generator's parameters, defaults overridden by the file.
        limits: rate limits on the command the generator is given.
        pushes: external forces on the base, in time order.
        model_errors: how the simulated robot and its sensors differ from the nominal.
        control: loop-level choices (re-planning, estimation).
    """

    name: str
    description: str
    duration_s: float
    commands: tuple[CommandSegment, ...]
    config: GeneratorConfig
    limits: CommandLimits = CommandLimits()
    pushes: tuple[Push, ...] = ()
    model_errors: ModelErrors = ModelErrors()
    control: ControlConfig = ControlConfig()

    @property
    def walking_from_s(self) -> float:
        """Start of the first non-zero command segment (0 if it never walks) [s]."""
        starts = [s.start_s for s in self.commands if any(v != 0.0 for v in s.velocity)]
        return min(starts, default=0.0)

    @property
    def walking_until_s(self) -> float:
        """End of the last non-zero command segment (0 if it never walks) [s]."""
        ends = [s.end_s for s in self.commands if any(v != 0.0 for v in s.velocity)]
        return max(ends, default=0.0)

    def with_horizon(self, horizon: int) -> "Scenario":
        """This scenario planned over ``horizon`` samples (N_p)."""
        if horizon == self.config.horizon:
            return self
        return dataclasses.replace(self, config=dataclasses.replace(self.config, horizon=horizon))

    def velocity_at(self, t_s: float) -> np.ndarray:
        """(3,) the command at time ``t_s``: the rate-limited command of its MPC sample.

        This makes a scenario a :class:`sim.planner.command.CommandSource`.
        """
        return self.limited_command(int(round(t_s / self.config.period_s)))

    def horizon_command(self, sample: int, horizon: int) -> np.ndarray:
        """(horizon, 3) the command the generator sees at sample k: today's, held."""
        return held_over_horizon(self.limited_command(sample), horizon)

    def limited_command(self, sample: int) -> np.ndarray:
        """The command at MPC sample k (t = k T), rate-limited by ``limits``, (3,)."""
        period = self.config.period_s
        step = period * np.array(
            [
                self.limits.linear_accel_m_s2,
                self.limits.linear_accel_m_s2,
                self.limits.yaw_accel_rad_s2,
            ]
        )
        raw = self.command_at(period * np.arange(sample + 1))
        command = np.zeros(3)
        for target in raw:
            # speeding up is limited, slowing down is not: the steps end with the command;
            # reversing (a sign change) is speeding up in the other direction
            slowing = (np.abs(target) < np.abs(command)) & (target * command >= 0.0)
            command = np.where(slowing, target, command + np.clip(target - command, -step, step))
        return command

    def command_at(self, times_s: np.ndarray) -> np.ndarray:
        """The command at each time, (len(times), 3)."""
        times_s = np.asarray(times_s, dtype=float)
        out = np.zeros((times_s.size, 3))
        for seg in self.commands:
            active = (times_s >= seg.start_s - 1e-9) & (times_s < seg.end_s - 1e-9)
            out[active] = seg.velocity
        return out


def _library_dir() -> Path:
    """The folder of the shipped scenario TOMLs, inside the installed package."""
    return Path(str(files("sim.scenario").joinpath(_LIBRARY)))


def available() -> list[str]:
    """Names of the scenarios shipped with the package (``sim/scenario/library/``)."""
    return sorted(p.stem for p in _library_dir().glob("*.toml"))


def library_path(name: str) -> Path:
    """Path of a shipped scenario's TOML file, to read it or copy it as a starting point.

    Args:
        name: a scenario name, such as ``forward``.

    Raises:
        ScenarioError: if no shipped scenario has that name (the message lists them).
    """
    path = _library_dir() / f"{name}.toml"
    if not path.is_file():
        raise ScenarioError(
            f"unknown scenario {name!r}; available: {', '.join(available())} "
            "(or give a path to a .toml file)"
        )
    return path


def load(name_or_path: str) -> Scenario:
    """Load a scenario by name (``forward``) or by path to a TOML file."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = library_path(name_or_path)
    if not path.is_file():
        raise ScenarioError(f"scenario file {str(path)!r} does not exist")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path}: not valid TOML: {err}") from None
    return parse(data, name=path.stem, source=str(path))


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
        for key, cls in _TABLES.items()
    }
    config = GeneratorConfig(
        timing=overrides["gait"],
        hull=overrides["hull"],
        polygon=overrides["polygon"],
        weights=overrides["weights"],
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
    )
    _check_feasible(scenario, source)
    return scenario


def velocity_limits(config: GeneratorConfig, backward: bool = False) -> tuple[float, float, float]:
    """Largest |v_x|, |v_y|, |ω_z| the gait and the foot hull allow at steady state."""
    step_s = config.timing.step_s
    hull = config.hull
    vx = (-hull.forward_min_m if backward else hull.forward_max_m) / step_s
    # sidewalking: both feet advance by (width_max - width_min) every two steps
    vy = (hull.width_max_m - hull.width_min_m) / (2.0 * step_s)
    wz = hull.max_step_yaw_rad / step_s
    return vx, vy, wz


def _check_feasible(scenario: Scenario, source: str) -> None:
    config = scenario.config
    steps = scenario.duration_s / config.period_s
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ScenarioError(
            f"{source}: duration_s = {scenario.duration_s:g} must be a positive multiple of the "
            f"{config.period_s:g} s MPC period"
        )
    ordered = sorted(scenario.commands, key=lambda seg: seg.start_s)
    for first, second in zip(ordered, ordered[1:], strict=False):
        if second.start_s < first.end_s - 1e-9:
            raise ScenarioError(
                f"{source}: command segments overlap ({first.start_s:g}-{first.end_s:g} s and "
                f"{second.start_s:g}-{second.end_s:g} s)"
            )
    half_length, half_width = config.polygon.half_extents_m
    if half_length <= 0 or half_width <= 0:
        raise ScenarioError(
            f"{source}: [polygon] margin_m = {config.polygon.margin_m:g} leaves no room for the "
            f"CoP on a {config.polygon.sole_length_m:g} x {config.polygon.sole_width_m:g} m sole"
        )
    hull = config.hull
    if hull.forward_min_m >= hull.forward_max_m or hull.width_min_m >= hull.width_max_m:
        raise ScenarioError(f"{source}: [hull] each *_min_m must be below its *_max_m")
    for name, value in dataclasses.asdict(config.weights).items():
        if value < 0:
            raise ScenarioError(f"{source}: [weights] {name} must not be negative, got {value:g}")
    names = ("v_x", "v_y", "ω_z")
    units = ("m/s", "m/s", "rad/s")
    for seg in scenario.commands:
        limits = velocity_limits(scenario.config, backward=seg.velocity[0] < 0)
        for value, limit, label, unit in zip(seg.velocity, limits, names, units, strict=True):
            if abs(value) > limit + 1e-12:
                raise ScenarioError(
                    f"{source}: {label} = {value:g} {unit} is beyond what the gait allows "
                    f"(|{label}| <= {limit:.3f} {unit} with {scenario.config.timing.step_s:g} s "
                    "steps and this foot hull); lower it or widen [hull]"
                )
    errors = scenario.model_errors
    if errors.torso_mass_scale <= 0 or (errors.friction is not None and errors.friction <= 0):
        raise ScenarioError(f"{source}: [model] torso_mass_scale and friction must be positive")
    if min(errors.imu_noise_rad, errors.force_noise_n, errors.encoder_noise_rad) < 0:
        raise ScenarioError(f"{source}: [model] noise levels must not be negative")
    if scenario.control.estimation not in ("odometry", "ground_truth"):
        raise ScenarioError(
            f"{source}: [control] estimation must be 'odometry' or 'ground_truth', "
            f"got {scenario.control.estimation!r}"
        )
    if scenario.config.timing.first_swing not in ("left", "right"):
        raise ScenarioError(f"{source}: [gait] first_swing must be 'left' or 'right'")
    timing = scenario.config.timing
    for name in (
        "single_support_s",
        "double_support_s",
        "initial_double_support_s",
        "freeze_before_landing_s",
    ):
        value = getattr(timing, name)
        steps = value / scenario.config.period_s
        if value <= 0 or abs(steps - round(steps)) > 1e-9:
            raise ScenarioError(
                f"{source}: [gait] {name} = {value:g} must be a positive multiple of the "
                f"{scenario.config.period_s:g} s MPC period"
            )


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
        if isinstance(default, str):
            if not isinstance(value, str):
                raise ScenarioError(f"{label}.{key} must be a string, got {value!r}")
            values[key] = value
        elif isinstance(default, int) and not isinstance(default, bool):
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
