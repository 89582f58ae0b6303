"""Talos in MuJoCo: standing, sensors, falls, determinism."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim import maths
from sim.bench.physics import measure_tick_us
from sim.runs.stand import run_stand
from sim.runs.trajectory import STAND_SERIES, TICK_SERIES
from sim.world import sensors
from sim.world.physics import Physics


@pytest.fixture(scope="module")
def physics():
    return Physics()


@pytest.fixture(scope="module")
def stand(physics):
    return run_stand(5.0, physics)


def push(physics, force_n, push_s, duration_s):
    """Push the base sideways for push_s, then watch; return (fell, base positions)."""
    physics.reset()
    n = round(duration_s / physics.config.control_period_s)
    base = np.zeros((n, 3))
    for i in range(n):
        physics.apply_base_force([0.0, force_n if physics.time_s < push_s else 0.0, 0.0])
        physics.step()
        base[i] = physics.base_position()
        if physics.has_fallen():
            return True, base[: i + 1]
    return False, base


def test_stands_five_seconds_upright(stand):
    assert not stand.fell
    assert stand.sim_time_s == pytest.approx(5.0)
    assert stand.max_tilt_deg < 1.0


def test_measured_vertical_forces_carry_the_weight(stand):
    assert stand.force_sum_error_pct < 2.0


def test_measured_cop_is_inside_the_support_polygon(stand):
    assert stand.cop_margin_m > 0.02  # the net ZMP stays well inside both feet
    assert stand.foot_cop_margin_m > -1e-4  # each foot's CoP stays on its sole
    assert stand.trajectory["contact"].all()


def test_trajectory_is_logged_every_tick(stand):
    traj = stand.trajectory
    n = 5000
    assert set(traj) == set(STAND_SERIES)
    for key in STAND_SERIES:
        assert traj[key].shape == (n, *TICK_SERIES[key].shape), key
        assert np.isfinite(traj[key]).all(), key
    assert np.allclose(np.diff(traj["t"]), 0.001)
    assert np.allclose(np.linalg.norm(traj["base_quat"], axis=1), 1.0)
    # the CoM stays over the feet, at the LIPM height
    assert np.abs(traj["com"][:, :2]).max() < 0.02
    assert traj["com"][-1, 2] == pytest.approx(0.877, abs=0.01)


def test_sensors_agree_with_the_contact_forces_and_the_pinocchio_model(physics):
    physics.reset()
    for _ in range(300):
        physics.step()
    model, data = physics.model, physics.data
    # ground reaction from the F/T sensors = MuJoCo's contact forces
    total = sum(_contact_force_world(model, data, i) for i in range(data.ncon))
    wrenches = physics.foot_wrenches()
    assert np.allclose(wrenches[:, :3].sum(axis=0), total, atol=0.5)
    assert (wrenches[:, 2] > 300.0).all()
    # IMU orientation, CoM and soles are those of the state at the end of the tick
    assert np.allclose(physics.base_quaternion(), data.qpos[3:7], atol=1e-12)
    robot = physics.robot
    q = physics.q()
    assert np.allclose(physics.com_position(), robot.com(q), atol=1e-6)
    left, right = robot.sole_placements(q)
    assert np.allclose(physics.sole_position("left"), left.translation, atol=1e-6)
    assert np.allclose(physics.sole_position("right"), right.translation, atol=1e-6)
    # the base twist in Pinocchio's convention is MuJoCo's base velocity
    v = physics.v()
    pin.forwardKinematics(robot.model, robot.data, q, v)
    base = pin.getFrameVelocity(
        robot.model, robot.data, robot.model.getFrameId("base_link"), pin.LOCAL_WORLD_ALIGNED
    )
    assert np.allclose(base.linear, physics.base_linear_velocity(), atol=1e-9)
    # the net ZMP is the weighted mean of the feet's CoPs (feet flat, no horizontal force)
    cops = physics.foot_cops()
    weights = wrenches[:, 2] / wrenches[:, 2].sum()
    assert np.allclose(physics.zmp(), weights @ cops[:, :2], atol=2e-3)


def test_contact_readers_are_the_sensor_functions_bit_for_bit(physics):
    """The per-tick readers (inlined, in floats) compute what sim.world.sensors defines."""
    q = physics.robot.q_half_sitting.copy()
    q[2] += 0.02  # dropped from 2 cm: feet unloaded (NaN CoPs and ZMP), then landing
    physics.reset(q)
    data, threshold = physics.data, physics.config.contact_force_threshold_n
    airborne = 0
    for _ in range(300):
        physics.step()
        wrenches, cops = physics.foot_wrenches(), physics.foot_cops()
        airborne += int(not physics.contacts().any())
        for i, site in enumerate(physics._sole_sites):
            expected = np.zeros(6)
            sensors.ground_wrench_world(
                data.site_xmat[site].reshape(3, 3),
                data.sensordata[physics._force[i]],
                data.sensordata[physics._torque[i]],
                physics._sole_weight_n[i],
                expected,
            )
            assert np.array_equal(wrenches[i], expected)
            cop = sensors.cop_world(data.site_xpos[site], expected, threshold, np.zeros(3))
            assert np.array_equal(cops[i], cop, equal_nan=True)
        soles = data.site_xpos[physics._sole_sites]
        zmp = sensors.zmp_on_ground(soles, wrenches, threshold, np.zeros(2))
        assert np.array_equal(physics.zmp(), zmp, equal_nan=True)
        assert np.array_equal(physics.contacts(), wrenches[:, 2] > threshold)
    assert 0 < airborne < 300
    assert physics.contacts().all()


def _contact_force_world(model, data, i):
    frame_force = np.zeros(6)
    mujoco.mj_contactForce(model, data, i, frame_force)
    contact = data.contact[i]
    world = contact.frame.reshape(3, 3).T @ frame_force[:3]  # on geom2, by geom1
    return world if contact.geom1 == model.geom("floor").id else -world


def test_joint_targets_are_in_pinocchio_order(physics):
    robot = physics.robot
    targets = robot.q_half_sitting[7:].copy()
    knee = robot.actuated_joint_names.index("leg_left_4_joint")
    targets[knee] += 0.1
    physics.reset()
    physics.set_joint_targets(targets)
    actuator = physics.model.actuator("leg_left_4_joint").id
    assert physics.data.ctrl[actuator] == pytest.approx(targets[knee])


def test_a_big_lateral_push_is_detected_as_a_fall(physics):
    fell, base = push(physics, force_n=600.0, push_s=0.2, duration_s=2.0)
    assert fell
    assert base[-1, 1] > 0.05  # it fell the way it was pushed
    assert physics.contacts().sum() < 2


def test_a_small_push_is_not_a_fall(physics):
    fell, base = push(physics, force_n=100.0, push_s=0.1, duration_s=1.0)
    assert not fell
    assert np.degrees(physics.base_tilt_rad()) < 2.0


def test_same_inputs_give_bit_identical_results(physics):
    _, first = push(physics, force_n=300.0, push_s=0.1, duration_s=0.5)
    wrench_first = physics.foot_wrenches().copy()
    _, second = push(physics, force_n=300.0, push_s=0.1, duration_s=0.5)
    assert np.array_equal(first, second)
    assert np.array_equal(wrench_first, physics.foot_wrenches())


def test_polygon_margin_signs():
    square = maths.convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(square) == 4
    assert maths.polygon_margin_m(np.array([0.5, 0.5]), square) == pytest.approx(0.5)
    assert maths.polygon_margin_m(np.array([0.9, 0.5]), square) == pytest.approx(0.1)
    assert maths.polygon_margin_m(np.array([1.2, 0.5]), square) == pytest.approx(-0.2)


def test_polygon_edges_give_the_polygon_margin_exactly():
    rng = np.random.default_rng(0)
    for _ in range(50):
        polygon = maths.convex_hull(rng.normal(size=(8, 2)))
        edges = maths.polygon_edges(polygon)
        assert len(edges) == len(polygon)
        for point in rng.normal(size=(5, 2)):
            margin = maths.polygon_margin_m(point, polygon)
            assert maths.edges_margin_m(point, edges) == margin
            # against the definition: the nearest edge's signed distance, inside positive
            b = np.roll(polygon, -1, axis=0)
            e = b - polygon
            signed = (polygon - point)[:, 0] * e[:, 1] - (polygon - point)[:, 1] * e[:, 0]
            assert margin == pytest.approx(np.min(signed / np.hypot(e[:, 0], e[:, 1])))


def test_bench_reports_tick_cost():
    result = measure_tick_us(n_ticks=20, repeats=2)
    assert result["substeps"] * result["timestep_s"] == pytest.approx(0.001)
    assert result["n_ticks"] == 20 and result["repeats"] == 2
    per_repeat = result["per_repeat_median_us"]
    assert len(per_repeat) == 2 and min(per_repeat) > 0.0
    # the summary is over the repeats' medians (rounded to 0.01 µs in the list)
    assert result["tick_us"]["median"] == pytest.approx(np.median(per_repeat), abs=0.01)
    assert result["tick_us"]["p90"] == pytest.approx(np.percentile(per_repeat, 90), abs=0.01)
