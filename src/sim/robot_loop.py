"""Full-body walking: the pattern generator at 10 Hz driving Talos in MuJoCo at 1 kHz.

Every 0.1 s the generator re-plans from its own reference state (as
lipm_walking_controller does): the plan stays smooth and noise-free, and the stabiliser
closes the loop on what the robot measures. Every 1 ms: interpolate the references,
correct the CoM set-point from the measured CoM and ZMP, solve the whole-body IK, send
the joint targets to MuJoCo's position actuators, step.
"""

import dataclasses
import sys
import time

import numpy as np

from sim import sensors
from sim.errors import BadInput
from sim.lipm_loop import command_over_horizon
from sim.mpc.generator import Bases, PatternGenerator
from sim.mpc.lipm import integrate
from sim.mpc.steps import LEFT, RIGHT, SupportSchedule, count_steps
from sim.physics import Physics
from sim.results import RunResult, base_yaw
from sim.robot import load_robot
from sim.scenario import Scenario
from sim.wbc.estimator import ComEstimator
from sim.wbc.ik import IkTargets, WholeBodyIk
from sim.wbc.references import ReferenceInterpolator
from sim.wbc.stabiliser import Stabiliser, StabiliserConfig

ESTIMATION = ("odometry", "ground_truth")
_TRAJECTORY = {
    "t": (),
    "base_pos": (3,),
    "base_quat": (4,),
    "com": (3,),
    "com_vel": (3,),
    "com_ref": (3,),
    "zmp": (2,),
    "zmp_ref": (2,),
    "left_sole": (3,),
    "right_sole": (3,),
    "left_sole_ref": (3,),
    "right_sole_ref": (3,),
    "contact": (2,),
    "contact_ref": (2,),
    "waist_yaw": (),
    "waist_yaw_ref": (),
    "com_estimate": (3,),
    "com_offset": (2,),
    "zmp_desired": (2,),
    "dcm_error": (2,),
    "foot_tilt": (4,),
    "foot_height": (2,),
    "zmp_margin": (),
}


def sole_rotation(yaw: float, roll: float, pitch: float, out: np.ndarray) -> np.ndarray:
    """World-from-sole rotation Rz(yaw) Ry(pitch) Rx(roll), written into ``out``."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    out[:] = (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )
    return out


def _initial_state(robot, schedule: SupportSchedule):
    """Footholds from the soles at half-sitting, and the CoM there at rest."""
    q = robot.q_half_sitting
    left, right = robot.sole_placements(q)
    feet = {LEFT: left, RIGHT: right}
    footholds = np.zeros((schedule.n_footholds, 3))
    for i, side in enumerate(schedule.sides):
        placement = feet[int(side)]
        rotation = placement.rotation
        footholds[i] = (
            placement.translation[0],
            placement.translation[1],
            np.arctan2(rotation[1, 0], rotation[0, 0]),
        )
    com_state = np.zeros((3, 2))
    com_state[0] = robot.com(q)[:2]
    return footholds, com_state


def simulate_full(
    scenario: Scenario,
    bases: Bases,
    basis_label: str = "",
    stabiliser: StabiliserConfig | None = None,
    progress: bool = False,
    estimation: str = "odometry",
) -> RunResult:
    """Walk a scenario with the humanoid in MuJoCo.

    Args:
        scenario: command and parameters.
        bases: Φ for the x, y and yaw jerks.
        basis_label: name for the summary.
        stabiliser: feedback gains (default: on, default gains).
        progress: print a progress line to stderr every simulated second.
        estimation: where the stabiliser's CoM comes from: ``odometry`` (encoders, IMU
            and sole forces, what a robot has) or ``ground_truth`` (the simulator's).
    """
    if estimation not in ESTIMATION:
        raise BadInput(f"unknown estimation {estimation!r}; choose from {', '.join(ESTIMATION)}")
    robot = load_robot()
    physics = Physics(robot)
    dt = physics.config.control_period_s
    config = dataclasses.replace(scenario.config, com_height_m=robot.com_height_m)
    period = config.period_s
    n_steps = count_steps(config.timing, scenario.walking_until_s)
    schedule = SupportSchedule(config.timing, n_steps, period, config.horizon)
    generator = PatternGenerator(config, bases, schedule)
    footholds, com_state = _initial_state(robot, schedule)
    yaw_state = np.zeros(3)
    interpolator = ReferenceInterpolator(schedule, robot.com_height_m, footholds)
    polygon = config.polygon
    balance = Stabiliser(
        stabiliser or StabiliserConfig(),
        dt,
        robot.mass_kg,
        robot.com_height_m,
        (polygon.sole_length_m / 2.0, polygon.sole_width_m / 2.0),
    )
    sole_rotations = np.zeros((2, 3, 3))
    estimator = ComEstimator(robot, dt)
    left_sole = physics.sole_position("left").copy()
    estimator.reset(LEFT, left_sole, physics.joint_positions(), physics.base_quaternion())
    ik = WholeBodyIk(robot)
    ik.reset(robot.q_half_sitting)
    targets = IkTargets()

    ticks_per_sample = int(round(period / dt))
    n_ticks = int(round(scenario.duration_s / dt))
    log = {key: np.zeros((n_ticks, *shape)) for key, shape in _TRAJECTORY.items()}
    ik_us = np.zeros(n_ticks)
    # link poses for the 3D view (x y z qw qx qy qz per body, world frame)
    bodies = np.arange(1, physics.model.nbody)
    link_names = np.array([physics.model.body(int(i)).name for i in bodies])
    link_poses = np.zeros((n_ticks, len(bodies), 7))
    plans = []
    fell = False
    n = -1
    start = time.perf_counter()
    for n in range(n_ticks):
        t = n * dt
        if n % ticks_per_sample == 0:
            k = n // ticks_per_sample
            velocity_ref = command_over_horizon(scenario, k, config.horizon)
            plan = generator.solve(k, com_state, yaw_state, footholds, velocity_ref)
            plans.append(plan)
            footholds = plan.footholds
            interpolator.on_plan(t, plan, com_state, yaw_state)
            com_state = integrate(com_state, plan.com_jerk[0], [period])[0]
            yaw_state = integrate(yaw_state, plan.yaw.jerk[0], [period])[0]
        ref = interpolator.at(t + dt)

        wrenches = physics.foot_wrenches()
        if estimation == "odometry":
            estimator.update(physics.joint_positions(), physics.base_quaternion(), wrenches[:, 2])
            com_estimate, com_vel_estimate = estimator.com, estimator.com_velocity
        else:
            com_estimate, com_vel_estimate = physics.com_position(), physics.com_velocity()
        correction = balance.update(
            ref.com[0, :2],
            ref.com[1, :2],
            ref.zmp,
            com_estimate[:2],
            com_vel_estimate[:2],
            ref.sole_pose,
            ref.in_contact,
            wrenches,
            physics.zmp(),
        )
        offset = correction.com_offset
        targets.com_m[:] = ref.com[0]
        targets.com_m[:2] += offset
        targets.com_vel_m_s[:] = ref.com[1]
        for side, position, twist in (
            (LEFT, targets.left_sole_m, targets.left_sole_twist),
            (RIGHT, targets.right_sole_m, targets.right_sole_twist),
        ):
            position[:] = ref.sole_pose[side, :3]
            position[2] += correction.foot_height[side]
            twist[:3] = ref.sole_velocity[side, :3]
            twist[5] = ref.sole_velocity[side, 3]
            roll, pitch = correction.foot_tilt[side]
            sole_rotation(ref.sole_pose[side, 3], roll, pitch, sole_rotations[side])
        targets.left_sole_rotation = sole_rotations[LEFT]
        targets.right_sole_rotation = sole_rotations[RIGHT]
        targets.torso_yaw_rad = ref.waist_yaw
        tick_start = time.perf_counter()
        q_des = ik.solve(targets)
        ik_us[n] = (time.perf_counter() - tick_start) * 1e6
        physics.step(q_des[7:])

        row = log
        row["t"][n] = t + dt
        row["base_pos"][n] = physics.base_position()
        row["base_quat"][n] = physics.base_quaternion()
        row["com"][n] = physics.com_position()
        row["com_vel"][n] = physics.com_velocity()
        row["com_ref"][n] = ref.com[0]
        row["zmp"][n] = physics.zmp()
        row["zmp_ref"][n] = ref.zmp
        row["left_sole"][n] = physics.sole_position("left")
        row["right_sole"][n] = physics.sole_position("right")
        row["left_sole_ref"][n] = ref.sole_pose[LEFT, :3]
        row["right_sole_ref"][n] = ref.sole_pose[RIGHT, :3]
        row["contact"][n] = physics.contacts()
        row["contact_ref"][n] = ref.in_contact
        row["waist_yaw_ref"][n] = ref.waist_yaw
        row["com_estimate"][n] = com_estimate
        row["com_offset"][n] = offset
        row["zmp_desired"][n] = correction.zmp_desired
        row["dcm_error"][n] = correction.dcm_error
        row["foot_tilt"][n] = correction.foot_tilt.ravel()
        row["foot_height"][n] = correction.foot_height
        link_poses[n, :, :3] = physics.data.xpos[bodies]
        link_poses[n, :, 3:] = physics.data.xquat[bodies]
        polygon = physics.support_polygon()
        row["zmp_margin"][n] = (
            sensors.polygon_margin_m(physics.zmp(), polygon) if len(polygon) else -np.inf
        )
        if progress and (n + 1) % 1000 == 0:
            print(f"  t = {t + dt:4.1f} s / {scenario.duration_s:g} s", file=sys.stderr)
        if physics.has_fallen():
            fell = True
            break
    wall = time.perf_counter() - start
    n_logged = n + 1
    trajectory = {key: values[:n_logged] for key, values in log.items()}
    # the heading is the measured base yaw (IMU), unwrapped
    trajectory["waist_yaw"] = np.unwrap(base_yaw(trajectory["base_quat"]))
    trajectory["contact"] = trajectory["contact"].astype(bool)
    trajectory["contact_ref"] = trajectory["contact_ref"].astype(bool)
    landed = schedule.land_times_s <= n_logged * dt + 1e-9
    trajectory["footsteps"] = np.column_stack([schedule.land_times_s, footholds])[landed]
    trajectory["footstep_side"] = schedule.sides[landed]
    trajectory["link_poses"] = link_poses[:n_logged]
    trajectory["link_names"] = link_names
    return RunResult(
        scenario=scenario,
        basis=basis_label,
        model="full",
        fell=fell,
        end="fell" if fell else "completed",
        sim_time_s=n_logged * dt,
        wall_time_s=wall,
        trajectory=trajectory,
        plans=plans,
        schedule=schedule,
        bases=bases,
        ik_tick_us=ik_us[:n_logged],
        extra=walking_metrics(trajectory),
    )


def walking_metrics(trajectory: dict[str, np.ndarray]) -> dict:
    """Base height/tilt range, worst ZMP excursion, worst stance-foot slip."""
    tilt = np.array([sensors.tilt_rad(q) for q in trajectory["base_quat"][::10]])
    slip = 0.0
    for side, key in ((LEFT, "left_sole"), (RIGHT, "right_sole")):
        planned = trajectory["contact_ref"][:, side]
        soles = trajectory[key][:, :2]
        # contiguous planned-contact intervals; slip = drift from where the foot was 50 ms in
        edges = np.flatnonzero(np.diff(np.concatenate([[0], planned.astype(int), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            settle = min(a + 50, b - 1)
            if b - settle > 1:
                slip = max(
                    slip, float(np.max(np.linalg.norm(soles[settle:b] - soles[settle], axis=1)))
                )
    margin = trajectory["zmp_margin"]
    finite = margin[np.isfinite(margin)]
    return {
        "base_height_m": [
            float(trajectory["base_pos"][:, 2].min()),
            float(trajectory["base_pos"][:, 2].max()),
        ],
        "max_tilt_deg": float(np.degrees(tilt.max())) if tilt.size else None,
        "worst_zmp_margin_m": float(finite.min()) if finite.size else None,
        "max_stance_slip_m": slip,
    }
