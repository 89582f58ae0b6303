"""Full-body walking: the walking controller driving Talos in MuJoCo at 1 kHz.

The simulation side of a run: the world (pushes, a robot that differs from the
controller's model, noisy and late sensors), the log, and how the run ends. A run that
falls (or is falling when it ends, :func:`falling_at_end`), is interrupted (Ctrl-C or
SIGTERM) or raises still returns everything logged so far, with
``end`` saying how it ended, so its summary and recording are written.
"""

import dataclasses
import time
from collections.abc import Sequence

import numpy as np

from sim import interrupts, maths
from sim import progress as bars
from sim.controller.stabiliser import StabiliserConfig
from sim.controller.walking import WalkingController
from sim.planner.command import CommandSource
from sim.planner.plan import Bases
from sim.planner.steps import LEFT, RIGHT, SupportSchedule
from sim.planner.walks import walks_schedule
from sim.robot.model import Robot, load_robot
from sim.runs.observers import RunObserver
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
    command: CommandSource | None = None,
    observers: Sequence[RunObserver] = (),
) -> RunResult:
    """Walk a scenario with the humanoid in MuJoCo.

    Args:
        scenario: command, parameters and perturbations.
        bases: Φ for the x, y and yaw jerks.
        basis_label: name for the summary.
        stabiliser: feedback gains (default: on, default gains).
        progress: show a progress bar of the simulated time on stderr (:mod:`sim.progress`).
        seed: seed of the sensor noise; the same seed gives the same run bit for bit.
        command: where the velocity command comes from (default: the scenario's own);
            the gait's walking intervals still come from the scenario.
        observers: called at the start, around every tick and at the end
            (:mod:`sim.runs.observers`); one may end the run by raising KeyboardInterrupt.
    """
    robot = load_robot()
    physics = Physics(robot, PhysicsConfig(terrain=scenario.terrain))
    perturb_model(physics.model, scenario.model_errors)
    dt = physics.config.control_period_s
    controller = walking_controller(robot, scenario, bases, dt, stabiliser, command)
    channel = SensorChannel(scenario.model_errors, seed)
    controller.start(
        physics.sole_position("left").copy(), physics.joint_positions(), physics.base_quaternion()
    )
    n_ticks = int(round(scenario.duration_s / dt))
    log = TrajectoryLog(n_ticks, WALK_SERIES)
    ik_us = np.zeros(n_ticks)
    bodies = np.arange(1, physics.model.nbody)
    link_poses = np.zeros((n_ticks, len(bodies), 7))  # x y z qw qx qy qz, for the 3D view
    body_poses = (physics.data.xpos[1:], physics.data.xquat[1:])  # the bodies but the world
    push_force = np.zeros(3)
    use_truth = scenario.control.estimation == "ground_truth"
    polygons = _SupportPolygons(physics)
    logged = _TickBuffers()
    log.bind(_log_sources(physics, controller, push_force, logged))
    end = "completed"
    n_logged = 0
    meter = bars.bar(scenario.duration_s, "simulating", "s") if progress else None
    start = time.perf_counter()
    try:
        with interrupts.interruptible():
            for observer in observers:
                observer.started(physics, controller)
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
                for observer in observers:
                    observer.before_step(n, physics, controller)
                physics.step(q[7:])
                logged.update(t + dt, physics, controller, polygons, n)
                log.record(n)
                np.concatenate(body_poses, axis=1, out=link_poses[n])
                n_logged = n + 1
                for observer in observers:
                    observer.after_step(n, physics, controller, log.arrays)
                if meter is not None and n_logged % 100 == 0:
                    meter.update(100 * dt)
                if physics.has_fallen():
                    end = "fell"
                    break
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM (interrupts.Terminated)
        end = interrupts.end_of(stop)
    except Exception as error:  # noqa: BLE001 - the run's data is kept, the error reported
        end = f"error: {type(error).__name__}: {error}"
    wall = time.perf_counter() - start
    if meter is not None:
        meter.close()
    for observer in observers:
        observer.finished(end)
    trajectory = _trajectory(log, n_logged, controller.schedule, controller.footholds, dt)
    trajectory["link_poses"] = link_poses[:n_logged]
    trajectory["link_names"] = np.array([physics.model.body(int(i)).name for i in bodies])
    if end == "completed" and falling_at_end(trajectory, dt):
        end = "fell"
    extra = walking_metrics(trajectory) if n_logged else {}
    extra["replans_from_measured"] = controller.replans_from_measured
    extra["step_adjustments"] = controller.step_adjustments
    extra["retimed_steps"] = len(controller.retimed_steps)
    extra["recovery_walks"] = controller.recovery_walks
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
        ik_backend=controller.ik_backend,
        extra=extra,
        link_meshes=body_meshes(physics.model),
    )


def walking_controller(
    robot: Robot,
    scenario: Scenario,
    bases: Bases,
    dt_s: float,
    stabiliser: StabiliserConfig | None = None,
    command: CommandSource | None = None,
) -> WalkingController:
    """The controller of a scenario's walk: its command (or ``command``), gait, gains."""
    config = dataclasses.replace(scenario.config, com_height_m=robot.com_height_m)
    schedule = walks_schedule(
        config.timing, stepping_walks_s(scenario), config.period_s, config.horizon
    )
    return WalkingController(
        robot,
        config,
        schedule,
        bases,
        command or scenario,
        dt_s,
        scenario.control,
        stabiliser,
    )


def stepping_walks_s(scenario: Scenario) -> tuple[tuple[float, float], ...]:
    """The walks the support schedule steps: the scenario's, one throughout the run, or none.

    With ``[control] stepping = "throughout"`` the one walk ends past anything a horizon
    sees from within the run (the duration, the horizon and two steps later), so the
    plans of a run do not depend on its duration: a teleoperated session and its
    re-run as a scenario (which ends when the session ended) plan the same steps. With
    ``"online"`` the schedule starts standing and grows from the command as it comes
    (:class:`sim.controller.online_steps.OnlineStepping`).
    """
    if scenario.control.stepping == "online":
        return ()
    if scenario.control.stepping != "throughout":
        return scenario.walks_s
    config = scenario.config
    beyond_s = config.horizon * config.period_s + 2.0 * config.timing.step_s
    return ((0.0, scenario.duration_s + beyond_s),)


class _TickBuffers:
    """What the log reads each tick that is not already a live buffer (see :func:`_log_sources`).

    Attributes:
        t: time at the end of the tick [s], 0-d.
        waist_yaw_ref: the reference's waist yaw [rad], 0-d.
        zmp_margin: the measured ZMP's distance inside the support polygon [m], 0-d.
        left_sole_quat: left sole orientation, w x y z (4,).
        right_sole_quat: right sole orientation, w x y z (4,).
        drag_force: 0 (3,): a viewer's drag is logged by the viewer (``after_step``).
        drag_point: 0 (3,), as ``drag_force``.
    """

    def __init__(self):
        self.t = np.zeros(())
        self.waist_yaw_ref = np.zeros(())
        self.zmp_margin = np.zeros(())
        self.left_sole_quat = np.zeros(4)
        self.right_sole_quat = np.zeros(4)
        self.drag_force = np.zeros(3)  # zero here: a viewer writes its drag after the tick
        self.drag_point = np.zeros(3)

    def update(
        self,
        t: float,
        physics: Physics,
        controller: WalkingController,
        polygons: "_SupportPolygons",
        n: int,
    ) -> None:
        """Refresh the buffers, and the simulator's derived quantities the log reads."""
        physics.foot_wrenches()  # this tick's wrenches, CoPs, ZMP and contacts
        physics.com_velocity()  # computed on demand
        physics.sole_quaternion("left", self.left_sole_quat)
        physics.sole_quaternion("right", self.right_sole_quat)
        self.t[()] = t
        self.waist_yaw_ref[()] = controller.reference.waist_yaw
        self.zmp_margin[()] = polygons.zmp_margin(n)


def _log_sources(
    physics: Physics,
    controller: WalkingController,
    push_force: np.ndarray,
    buffers: _TickBuffers,
) -> dict[str, np.ndarray]:
    """The live buffer of every series of :data:`WALK_SERIES`, for :meth:`TrajectoryLog.bind`.

    Views of MuJoCo's state and of the physics' sensor buffers, the controller's reference,
    estimate and corrections (all updated in place), and ``buffers`` for the rest.
    """
    ref, correction = controller.reference, controller.correction
    wrenches = physics.foot_wrenches()
    return {
        "t": buffers.t,
        "base_pos": physics.base_position(),
        "base_quat": physics.base_quaternion(),
        "com": physics.com_position(),
        "com_vel": physics.com_velocity(),
        "com_ref": ref.com[0],
        "com_estimate": controller.estimate.position_m,
        "zmp": physics.zmp(),
        "zmp_ref": ref.zmp,
        "zmp_desired": correction.zmp_desired,
        "left_sole": physics.sole_position("left"),
        "right_sole": physics.sole_position("right"),
        "left_sole_quat": buffers.left_sole_quat,
        "right_sole_quat": buffers.right_sole_quat,
        "left_sole_ref": ref.sole_pose[LEFT, :3],
        "right_sole_ref": ref.sole_pose[RIGHT, :3],
        "left_force": wrenches[LEFT, :3],
        "right_force": wrenches[RIGHT, :3],
        "contact": physics.contacts(),
        "contact_ref": ref.in_contact,
        "waist_yaw_ref": buffers.waist_yaw_ref,
        "dcm_error": correction.dcm_error,
        "com_offset": correction.com_offset,
        "foot_tilt": correction.foot_tilt.reshape(4),  # a view: (2, 2) is contiguous
        "foot_height": correction.foot_height,
        "zmp_margin": buffers.zmp_margin,
        "push_force": push_force,
        "command": controller.velocity_command,
        "drag_force": buffers.drag_force,
        "drag_point": buffers.drag_point,
    }


class _SupportPolygons:
    """The measured ZMP's distance inside the support polygon, tick by tick.

    The polygon (a convex hull, in Python) is rebuilt when the contacts change and every
    10 ms otherwise: feet in contact do not move in that time.
    """

    def __init__(self, physics: Physics):
        self.physics = physics
        self._contacts = None
        self._built_at = -10
        self._edges: list[tuple[float, float, float, float, float]] = []

    def zmp_margin(self, n: int) -> float:
        """[m], negative outside, -inf with no foot on the ground."""
        contacts = self.physics.contacts().tolist()
        if contacts != self._contacts or n - self._built_at >= 10:
            self._edges = maths.polygon_edges(self.physics.support_polygon())
            self._contacts, self._built_at = contacts, n
        if not self._edges:
            return -np.inf
        return maths.edges_margin_m(self.physics.zmp(), self._edges)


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
