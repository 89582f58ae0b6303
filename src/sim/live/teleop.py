"""Walking Talos from the keyboard: a command source that keys step, recorded as a scenario.

Keys (MuJoCo's viewer gives them as GLFW key codes to ``key_callback``) step the target
velocity within the limits the scenario validation allows (:func:`sim.scenario.velocity_limits`);
the command the walker gets is the target ramped exactly as a scenario ramps its own
(:func:`sim.scenario.spec.ramped`). A key takes effect at the next MPC sample (the command)
or the next 1 ms tick (a push), so a session is a piecewise-constant target over MPC
samples plus pushes at ticks: a scenario (:meth:`Teleop.scenario`), and re-running that
scenario gives the session's trajectory bit for bit.

The session steps online (``[control] stepping = "online"``): a keyboard's command is not
known ahead, so the support schedule grows from it as it comes
(:class:`sim.controller.online_steps.OnlineStepping`). "Stop" makes the robot finish its
step, close its feet and stand; a key then starts a new walk.
"""

import threading
from dataclasses import dataclass, replace

import numpy as np

from sim.runs.observers import NoObserver
from sim.runs.results import RunResult
from sim.scenario import CommandSegment, Scenario, parse, velocity_limits
from sim.scenario.spec import ramp_step, ramped
from sim.world.perturbations import Push

# GLFW key codes (what MuJoCo's viewer passes to key_callback)
KEY_UP, KEY_DOWN, KEY_LEFT, KEY_RIGHT = 265, 264, 263, 262
KEY_PAGE_UP, KEY_PAGE_DOWN, KEY_ENTER, KEY_INSERT = 266, 267, 257, 260
KEY_KP_0, KEY_KP_ENTER = 320, 335


@dataclass(frozen=True)
class TeleopKeys:
    """What each key does and by how much.

    Attributes:
        vx_step_m_s: v_x change per key press [m/s].
        vy_step_m_s: v_y change per key press [m/s].
        yaw_step_rad_s: ω_z change per key press [rad/s].
        push_force_n: the push key's force, towards the robot's left [N].
        push_duration_s: how long the push key pushes [s].
    """

    vx_step_m_s: float = 0.05
    vy_step_m_s: float = 0.025
    yaw_step_rad_s: float = 0.05
    push_force_n: float = 100.0
    push_duration_s: float = 0.1


#: key code -> (axis, direction) of a target step; axis 0 v_x, 1 v_y, 2 ω_z
STEP_KEYS = {
    KEY_UP: (0, 1.0),
    KEY_DOWN: (0, -1.0),
    KEY_PAGE_UP: (1, 1.0),  # to the left
    KEY_PAGE_DOWN: (1, -1.0),
    KEY_LEFT: (2, 1.0),  # turn left
    KEY_RIGHT: (2, -1.0),
    # the numeric keypad: 8 2 forward/back, 7 9 left/right, 4 6 turn
    328: (0, 1.0),
    322: (0, -1.0),
    327: (1, 1.0),
    329: (1, -1.0),
    324: (2, 1.0),
    326: (2, -1.0),
}
STOP_KEYS = {KEY_ENTER, KEY_KP_ENTER, 325}  # Enter, keypad Enter, keypad 5
PUSH_KEYS = {KEY_INSERT, KEY_KP_0}

#: The keys as the viewer's help and the docs list them.
HELP = (
    ("Up / Down", "v_x +/-"),
    ("Page Up / Page Down", "v_y left / right"),
    ("Left / Right", "turn left / right (ω_z +/-)"),
    ("Enter", "stop (zero command: closes the feet and stands)"),
    ("Insert", "push the robot to its left"),
)


def teleop_scenario(duration_s: float, name: str = "teleop") -> Scenario:
    """The scenario a keyboard session starts from: no command, stepping online."""
    return parse(
        {
            "description": "A keyboard session: the command comes from the keys.",
            "duration_s": duration_s,
            "control": {"stepping": "online"},
        },
        name,
    )


class Teleop(NoObserver):
    """A keyboard's command source and the run observer that pushes.

    ``key(keycode)`` may be called from any thread (the viewer's); the key takes effect in
    the simulation thread, at the next MPC sample (:meth:`velocity_at`) or tick
    (:meth:`before_step`).

    Args:
        scenario: the session's scenario (:func:`teleop_scenario`): duration, gait, limits.
        keys: the key steps.
    """

    def __init__(self, scenario: Scenario, keys: TeleopKeys = TeleopKeys()):
        self.base = scenario
        self.keys = keys
        self.period_s = scenario.config.period_s
        self.target = np.zeros(3)
        self._pending: list[int] = []
        self._lock = threading.Lock()
        # the target's segments [(start sample, target)], the last one still open
        self._targets: list[tuple[int, tuple[float, float, float]]] = [(0, (0.0, 0.0, 0.0))]
        self._step = ramp_step(scenario.limits, self.period_s)
        self._command = np.zeros(3)
        self._sample = -1  # the last sample the ramp has reached
        self.pushes: list[Push] = []
        self._pushing: Push | None = None
        self._push_force = np.zeros(3)

    # -- input, any thread

    def key(self, keycode: int) -> None:
        """A key press (the viewer's ``key_callback``); unknown keys are ignored."""
        if keycode in STEP_KEYS or keycode in STOP_KEYS or keycode in PUSH_KEYS:
            with self._lock:
                self._pending.append(int(keycode))

    # -- the command source, simulation thread

    def velocity_at(self, t_s: float) -> np.ndarray:
        """(3,) the ramped command at MPC sample round(t / T); pending step keys apply here."""
        sample = int(round(t_s / self.period_s))
        steps = []
        if sample > self._sample:  # the past is recorded: keys wait for a new sample
            with self._lock:
                steps = [k for k in self._pending if k not in PUSH_KEYS]
                self._pending = [k for k in self._pending if k in PUSH_KEYS]
        if steps:
            for keycode in steps:
                self._apply(keycode)
            target = tuple(float(v) for v in self.target)
            if target != self._targets[-1][1]:
                if self._targets[-1][0] == sample:
                    self._targets[-1] = (sample, target)
                else:
                    self._targets.append((sample, target))
        while self._sample < sample:
            self._sample += 1
            self._command = ramped(self._command, self._target_at(self._sample), self._step)
        return self._command.copy()

    def target_at(self, t_s: float) -> np.ndarray:
        """(3,) the target at MPC sample round(t / T), the keys applied by ``velocity_at``."""
        return self._target_at(int(round(t_s / self.period_s)))

    def _target_at(self, sample: int) -> np.ndarray:
        for start, target in reversed(self._targets):
            if start <= sample:
                return np.array(target)
        return np.zeros(3)

    def _apply(self, keycode: int) -> None:
        keys = self.keys
        if keycode in STOP_KEYS:
            self.target[:] = 0.0
            return
        axis, sign = STEP_KEYS[keycode]
        size = (keys.vx_step_m_s, keys.vy_step_m_s, keys.yaw_step_rad_s)[axis]
        # whole multiples of the step, so a target read back from a file is the same float
        self.target[axis] = round(self.target[axis] / size + sign) * size
        self.target[:] = self.limited(self.target)

    def limited(self, target: np.ndarray) -> np.ndarray:
        """``target`` within what the scenario validation allows (axis by axis)."""
        config = self.base.config
        wz_max = velocity_limits(config)[2]
        wz = float(np.clip(target[2], -wz_max, wz_max))
        forward, vy_max, _ = velocity_limits(config, backward=False, yaw_rate_rad_s=wz)
        backward = velocity_limits(config, backward=True, yaw_rate_rad_s=wz)[0]
        size = np.array([self.keys.vx_step_m_s, self.keys.vy_step_m_s, self.keys.yaw_step_rad_s])
        # the largest whole multiples of the key steps inside the limits
        high = np.floor(np.array([forward, vy_max, wz_max]) / size + 1e-9) * size
        low = -np.floor(np.array([backward, vy_max, wz_max]) / size + 1e-9) * size
        return np.clip(np.array([target[0], target[1], wz]), low, high)

    # -- the pushes, an observer

    def before_step(self, n, physics, controller) -> None:
        """A pending push key starts a push now; an active push acts on the base."""
        dt = physics.config.control_period_s
        t = n * dt
        if self._push_pending_now():
            yaw = float(controller.walker.yaw_state[0])
            force = self.keys.push_force_n * np.array([-np.sin(yaw), np.cos(yaw), 0.0])
            self._pushing = Push(t, self.keys.push_duration_s, tuple(float(f) for f in force))
            self.pushes.append(self._pushing)
        self._push_force[:] = 0.0
        if self._pushing is not None and self._pushing.active(t):
            self._push_force += self._pushing.force_n
            physics.apply_base_force(self._push_force)

    def after_step(self, n, physics, controller, log) -> None:
        """Log the push as the scenario's would be (``push_force``)."""
        if self._push_force.any():
            log["push_force"][n] = self._push_force

    def _push_pending_now(self) -> bool:
        with self._lock:
            pushes = [k for k in self._pending if k in PUSH_KEYS]
            self._pending = [k for k in self._pending if k not in PUSH_KEYS]
        return bool(pushes)

    # -- the record

    @property
    def command(self) -> np.ndarray:
        """(3,) the ramped command at the last sample."""
        return self._command

    def segments(self, end_s: float) -> tuple[CommandSegment, ...]:
        """The target as command segments until ``end_s`` (zero targets left out)."""
        segments = []
        bounds = [start for start, _ in self._targets[1:]] + [None]
        for (start, target), stop in zip(self._targets, bounds, strict=True):
            start_s = start * self.period_s
            stop_s = end_s if stop is None else min(end_s, stop * self.period_s)
            if any(target) and stop_s > start_s:
                segments.append(CommandSegment(start_s, stop_s, target))
        return tuple(segments)

    def scenario(self, end_s: float) -> Scenario:
        """The session until ``end_s`` as a scenario (rounded up to an MPC sample)."""
        duration_s = np.ceil(end_s / self.period_s - 1e-9) * self.period_s
        duration_s = float(round(max(duration_s, self.period_s), 9))
        return replace(
            self.base,
            duration_s=duration_s,
            commands=self.segments(duration_s),
            pushes=tuple(p for p in self.pushes if p.time_s < duration_s),
        )

    def recorded(self, result: RunResult) -> RunResult:
        """``result`` as the run of the session's scenario (its command and pushes)."""
        scenario = self.scenario(result.sim_time_s)
        extra = dict(result.extra)
        extra["pushes"] = [
            {"time_s": p.time_s, "force_n": list(p.force_n), "impulse_n_s": p.impulse_n_s}
            for p in scenario.pushes
        ]
        return replace(result, scenario=scenario, extra=extra)

    def status(self) -> str:
        """Two lines for the viewer: the target and the command."""
        t, c = self.target, self._command
        return (
            f"target  v_x {t[0]:+.2f} m/s  v_y {t[1]:+.3f} m/s  w_z {t[2]:+.2f} rad/s\n"
            f"command v_x {c[0]:+.2f} m/s  v_y {c[1]:+.3f} m/s  w_z {c[2]:+.2f} rad/s"
        )


def scenario_toml(scenario: Scenario) -> str:
    """A scenario file (TOML) that parses back to ``scenario``'s command, pushes and stepping.

    Only what a keyboard session sets is written (duration, command, pushes, stepping,
    command limits); floats are written with ``repr``, which reads back to the same bits.
    """
    lines = [
        f"description = {_string(scenario.description)}",
        f"duration_s = {float(scenario.duration_s)!r}",
        "",
    ]
    for seg in scenario.commands:
        lines += [
            "[[command]]",
            f"start_s = {seg.start_s!r}",
            f"end_s = {seg.end_s!r}",
            f"velocity = [{', '.join(repr(float(v)) for v in seg.velocity)}]",
            "",
        ]
    for push in scenario.pushes:
        lines += [
            "[[push]]",
            f"time_s = {push.time_s!r}",
            f"duration_s = {push.duration_s!r}",
            f"force_n = [{', '.join(repr(float(f)) for f in push.force_n)}]",
            "",
        ]
    limits = scenario.limits
    lines += [
        "[command_limits]",
        f"linear_accel_m_s2 = {limits.linear_accel_m_s2!r}",
        f"yaw_accel_rad_s2 = {limits.yaw_accel_rad_s2!r}",
        "",
        "[control]",
        f'stepping = "{scenario.control.stepping}"',
        "",
    ]
    return "\n".join(lines)


def _string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
