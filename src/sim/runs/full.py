"""Full-body walking: the walking controller driving Talos in MuJoCo at 1 kHz.

The simulation side of a run: the world (pushes, a robot that differs from the
controller's model, noisy and late sensors), the log, and how the run ends. A run that
falls (or is falling when it ends, :func:`falling_at_end`), is interrupted (Ctrl-C or
SIGTERM) or raises still returns everything logged so far, with
``end`` saying how it ended, so its summary and recording are written.
"""

import dataclasses
import sys
import time

import numpy as np

from sim import interrupts, maths
from sim.controller.stabiliser import StabiliserConfig
from sim.controller.walking import WalkingController
from sim.planner.plan import Bases
from sim.planner.steps import LEFT, RIGHT, SupportSchedule, walks_schedule
from sim.robot.model import Robot, load_robot
from sim.runs.results import RunResult
from sim.runs.trajectory import WALK_SERIES, TrajectoryLog
from sim.scenario.spec import Scenario
from sim.world.meshes import body_meshes
from sim.world.perturbations import SensorChannel, perturb_model
from sim.world.physics import Physics, PhysicsConfig


def simulate_full(
    scenario: Scenario,
    bases: Bases,
    basis_label: str = "",
    stabiliser: StabiliserConfig | None = None,
    progress: bool = False,
    seed: int = 0,
) -> RunResult:
    """Walk a scenario with the humanoid in MuJoCo.

    Args:
        scenario: command, parameters and perturbations.
        bases: Φ for the x, y and yaw jerks.
        basis_label: name for the summary.
        stabiliser: feedback gains (default: on, default gains).
        progress: print a progress line to stderr every simulated second.
        seed: seed of the sensor noise; the same seed gives the same run bit for bit.
    """
    robot = load_robot()
    physics = Physics(robot, PhysicsConfig(terrain=scenario.terrain))
    perturb_model(physics.model, scenario.model_errors)
    dt = physics.config.control_period_s
    controller = walking_controller(robot, scenario, bases, dt, stabiliser)
    channel = SensorChannel(scenario.model_errors, seed)
    controller.start(
        physics.sole_position("left").copy(), physics.joint_positions(), physics.base_quaternion()
    )
    n_ticks = int(round(scenario.duration_s / dt))
    log = TrajectoryLog(n_ticks, WALK_SERIES)
    ik_us = np.zeros(n_ticks)
    bodies = np.arange(1, physics.model.nbody)
    link_poses = np.zeros((n_ticks, len(bodies), 7))  # x y z qw qx qy qz, for the 3D view
    push_force = np.zeros(3)
    use_truth = scenario.control.estimation == "ground_truth"
    polygons = _SupportPolygons(physics)
    end = "completed"
    n_logged = 0
    start = time.perf_counter()
    try:
        with interrupts.interruptible():
            for n in range(n_ticks):
                t = n * dt
                joints, quat, wrenches = channel.read(
                    physics.joint_positions(), physics.base_quaternion(), physics.foot_wrenches()
                )
                truth = (physics.com_position(), physics.com_velocity()) if use_truth else None
                q = controller.tick(t, joints, quat, wrenches, truth)
                ik_us[n] = controller.ik_us
                push_force[:] = 0.0
                for push in scenario.pushes:
                    if push.active(t):
                        push_force += push.force_n
                physics.apply_base_force(push_force)
                physics.step(q[7:])
                _log_tick(log.arrays, n, t + dt, physics, controller, push_force, polygons)
                link_poses[n, :, :3] = physics.data.xpos[bodies]
                link_poses[n, :, 3:] = physics.data.xquat[bodies]
                n_logged = n + 1
                if progress and n_logged % 1000 == 0:
                    print(f"  t = {t + dt:4.1f} s / {scenario.duration_s:g} s", file=sys.stderr)
                if physics.has_fallen():
                    end = "fell"
                    break
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM (interrupts.Terminated)
        end = interrupts.end_of(stop)
    except Exception as error:  # noqa: BLE001 - the run's data is kept, the error reported
        end = f"error: {type(error).__name__}: {error}"
    wall = time.perf_counter() - start
    trajectory = _trajectory(log, n_logged, controller.schedule, controller.footholds, dt)
    trajectory["link_poses"] = link_poses[:n_logged]
    trajectory["link_names"] = np.array([physics.model.body(int(i)).name for i in bodies])
    if end == "completed" and falling_at_end(trajectory, dt):
        end = "fell"
    extra = walking_metrics(trajectory) if n_logged else {}
    extra["replans_from_measured"] = controller.replans_from_measured
    extra["step_adjustments"] = controller.step_adjustments
    extra["pushes"] = [
        {"time_s": p.time_s, "force_n": list(p.force_n), "impulse_n_s": p.impulse_n_s}
        for p in scenario.pushes
    ]
    if end == "fell":
        extra["fell_at_s"] = n_logged * dt
    return RunResult(
        scenario=scenario,
        basis=basis_label,
        model="full",
        fell=end == "fell",
        end=end,
        sim_time_s=n_logged * dt,
        wall_time_s=wall,
        trajectory=trajectory,
        plans=controller.plans,
        schedule=controller.schedule,
        bases=bases,
        ik_tick_us=ik_us[:n_logged],
        extra=extra,
        link_meshes=body_meshes(physics.model),
    )


def walking_controller(
    robot: Robot,
    scenario: Scenario,
    bases: Bases,
    dt_s: float,
    stabiliser: StabiliserConfig | None = None,
) -> WalkingController:
    """The controller of a scenario's walk: its command, gait, gains, on ``robot``."""
    config = dataclasses.replace(scenario.config, com_height_m=robot.com_height_m)
    schedule = walks_schedule(config.timing, scenario.walks_s, config.period_s, config.horizon)
    return WalkingController(
        robot, config, schedule, bases, scenario, dt_s, scenario.control, stabiliser
    )


def _log_tick(
    log, n, t, physics: Physics, controller: WalkingController, push_force, polygons
) -> None:
    ref, correction = controller.reference, controller.correction
    wrenches = physics.foot_wrenches()
    log["t"][n] = t
    log["base_pos"][n] = physics.base_position()
    log["base_quat"][n] = physics.base_quaternion()
    log["com"][n] = physics.com_position()
    log["com_vel"][n] = physics.com_velocity()
    log["com_ref"][n] = ref.com[0]
    log["com_estimate"][n] = controller.estimate.position_m
    log["zmp"][n] = physics.zmp()
    log["zmp_ref"][n] = ref.zmp
    log["zmp_desired"][n] = correction.zmp_desired
    log["left_sole"][n] = physics.sole_position("left")
    log["right_sole"][n] = physics.sole_position("right")
    physics.sole_quaternion("left", log["left_sole_quat"][n])
    physics.sole_quaternion("right", log["right_sole_quat"][n])
    log["left_sole_ref"][n] = ref.sole_pose[LEFT, :3]
    log["right_sole_ref"][n] = ref.sole_pose[RIGHT, :3]
    log["left_force"][n] = wrenches[LEFT, :3]
    log["right_force"][n] = wrenches[RIGHT, :3]
    log["contact"][n] = physics.contacts()
    log["contact_ref"][n] = ref.in_contact
    log["waist_yaw_ref"][n] = ref.waist_yaw
    log["dcm_error"][n] = correction.dcm_error
    log["com_offset"][n] = correction.com_offset
    log["foot_tilt"][n] = correction.foot_tilt.ravel()
    log["foot_height"][n] = correction.foot_height
    log["push_force"][n] = push_force
    log["zmp_margin"][n] = polygons.zmp_margin(n)


class _SupportPolygons:
    """The measured ZMP's distance inside the support polygon, tick by tick.

    The polygon (a convex hull, in Python) is rebuilt when the contacts change and every
    10 ms otherwise: feet in contact do not move in that time.
    """

    def __init__(self, physics: Physics):
        self.physics = physics
        self._contacts = None
        self._built_at = -10
        self._polygon = np.zeros((0, 2))

    def zmp_margin(self, n: int) -> float:
        """[m], negative outside, -inf with no foot on the ground."""
        contacts = tuple(self.physics.contacts())
        if contacts != self._contacts or n - self._built_at >= 10:
            self._polygon = self.physics.support_polygon().copy()
            self._contacts, self._built_at = contacts, n
        if not len(self._polygon):
            return -np.inf
        return maths.polygon_margin_m(self.physics.zmp(), self._polygon)


def _trajectory(log, n_logged: int, schedule: SupportSchedule, footholds, dt: float) -> dict:
    trajectory = log.trimmed(n_logged)
    # the heading is the measured base yaw (IMU), unwrapped
    trajectory["waist_yaw"] = (
        np.unwrap(maths.yaw_rad(trajectory["base_quat"])) if n_logged else np.zeros(0)
    )
    landed = schedule.land_times_s <= n_logged * dt + 1e-9
    trajectory["footsteps"] = np.column_stack([schedule.land_times_s, footholds])[landed]
    trajectory["footstep_side"] = schedule.sides[landed]
    return trajectory


#: A run that ends with the base tilted more than this, and tilting further, is falling [deg].
#: The nominal walks stay below 1.6 deg and a survived push comes back upright; 15 deg is a
#: third of the way to :class:`~sim.world.physics.PhysicsConfig`'s 45 deg fall tilt, past
#: what the ankle stabiliser can bring back.
FALLING_TILT_DEG = 15.0
#: ... or with the base lower than this and sinking [m]: the nominal walks keep it within
#: 1.009..1.019 m; the fall height is 0.6 m.
FALLING_BASE_HEIGHT_M = 0.85
#: ... sinking faster than this on average over the last window [m/s] (nominal: at most
#: 0.055 m/s for a tick, about 0 on average at the end).
FALLING_SINK_M_S = 0.2
#: The window at the end of a run over which the tilt must grow or the base sink [s].
FALLING_WINDOW_S = 0.1


def tilts_rad(quats_wxyz: np.ndarray) -> np.ndarray:
    """(n,) angle of each frame's z axis from the vertical, for (n, 4) quaternions w x y z."""
    x, y = quats_wxyz[:, 1], quats_wxyz[:, 2]
    return np.arccos(np.clip(1.0 - 2.0 * (x * x + y * y), -1.0, 1.0))


def falling_at_end(trajectory: dict[str, np.ndarray], dt_s: float) -> bool:
    """Whether the robot is falling when the run ends, though not yet past the fall thresholds.

    Falling: over the last :data:`FALLING_WINDOW_S`, the base tilts beyond
    :data:`FALLING_TILT_DEG` and further, or it is below :data:`FALLING_BASE_HEIGHT_M` and
    sinking faster than :data:`FALLING_SINK_M_S`. Such a run is reported ``fell``, not
    ``completed``: it was only cut short by its duration.

    Args:
        trajectory: the run's arrays (``base_pos``, ``base_quat``), sampled every ``dt_s``.
        dt_s: the sampling period [s].
    """
    n_window = max(1, int(round(FALLING_WINDOW_S / dt_s)))
    if len(trajectory["base_quat"]) <= n_window:
        return False
    tilt = np.degrees(tilts_rad(trajectory["base_quat"][[-n_window - 1, -1]]))
    tilting = tilt[1] > FALLING_TILT_DEG and tilt[1] > tilt[0]
    z = trajectory["base_pos"][[-n_window - 1, -1], 2]
    sinking = z[1] < FALLING_BASE_HEIGHT_M and (z[0] - z[1]) / (n_window * dt_s) > FALLING_SINK_M_S
    return bool(tilting or sinking)


def walking_metrics(trajectory: dict[str, np.ndarray]) -> dict:
    """Base height/tilt range (every tick), worst ZMP excursion, worst stance-foot slip."""
    tilt = tilts_rad(trajectory["base_quat"])
    slip = 0.0
    for side, key in ((LEFT, "left_sole"), (RIGHT, "right_sole")):
        planned = trajectory["contact_ref"][:, side]
        soles = trajectory[key][:, :2]
        # planned-contact intervals; slip = drift from where the foot was 50 ms after landing
        edges = np.flatnonzero(np.diff(np.concatenate([[0], planned.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            settle = min(a + 50, b - 1)
            if b - settle > 1:
                drift = np.linalg.norm(soles[settle:b] - soles[settle], axis=1)
                slip = max(slip, float(drift.max()))
    margin = trajectory["zmp_margin"]
    finite = margin[np.isfinite(margin)]
    base_z = trajectory["base_pos"][:, 2]
    return {
        "base_height_m": [float(base_z.min()), float(base_z.max())],
        "max_tilt_deg": float(np.degrees(tilt.max())) if tilt.size else None,
        "worst_zmp_margin_m": float(finite.min()) if finite.size else None,
        "max_stance_slip_m": slip,
    }
