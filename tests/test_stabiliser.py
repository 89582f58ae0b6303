"""The stabiliser's feedback laws, one tick at a time, from hand-made sensor readings."""

import dataclasses

import numpy as np
import pytest

from sim.controller.estimator import ComEstimate
from sim.controller.references import WalkReference
from sim.controller.stabiliser import Stabiliser, StabiliserConfig
from sim.maths import GRAVITY_M_S2

DT = 0.001
MASS = 90.0
HEIGHT = 0.877
HALF = (0.1, 0.05)  # sole half length, half width [m]
OMEGA = np.sqrt(GRAVITY_M_S2 / HEIGHT)
WEIGHT = MASS * GRAVITY_M_S2
LEFT_SOLE = (0.0, 0.1, 0.0, 0.0)
RIGHT_SOLE = (0.0, -0.1, 0.0, 0.0)
BOTH = np.array([True, True])
LEFT_ONLY = np.array([True, False])


def stabiliser(**gains) -> Stabiliser:
    return Stabiliser(dataclasses.replace(StabiliserConfig(), **gains), DT, MASS, HEIGHT, HALF)


def wrench(fz: float, cop: tuple[float, float] = (0.0, 0.0), sole=LEFT_SOLE) -> np.ndarray:
    """A ground wrench of vertical force ``fz`` whose CoP is ``cop`` [m] from the sole origin."""
    dx, dy = cop
    return np.array([0.0, 0.0, fz, fz * dy, -fz * dx, 0.0])  # cop_x = x - τy/fz, cop_y = y + τx/fz


def tick(
    s: Stabiliser,
    *,
    zmp_ref=(0.0, 0.0),
    com_error=(0.0, 0.0),
    com_vel_error=(0.0, 0.0),
    soles=(LEFT_SOLE, RIGHT_SOLE),
    contact=BOTH,
    wrenches=None,
    zmp_measured=(np.nan, np.nan),
):
    """One update with the CoM reference at (0.02, 0.0) moving at (0.2, 0.05) m/s."""
    com_ref, com_vel_ref = np.array([0.02, 0.0]), np.array([0.2, 0.05])
    if wrenches is None:
        wrenches = np.array([wrench(WEIGHT / 2), wrench(WEIGHT / 2)])
    reference = WalkReference()
    reference.com[0, :2] = com_ref
    reference.com[1, :2] = com_vel_ref
    reference.zmp[:] = zmp_ref
    reference.sole_pose[:] = soles
    reference.in_contact[:] = contact
    estimate = ComEstimate()
    estimate.position_m[:2] = com_ref + np.array(com_error)
    estimate.velocity_m_s[:2] = com_vel_ref + np.array(com_vel_error)
    return s.update(
        reference,
        estimate,
        np.asarray(wrenches, dtype=float),
        np.array(zmp_measured, dtype=float),
    )


def test_with_the_com_on_its_reference_the_desired_zmp_is_the_reference_zmp():
    s = stabiliser()
    for _ in range(50):
        out = tick(s, zmp_ref=(0.01, 0.02))
    np.testing.assert_allclose(out.dcm_error, 0.0, atol=1e-15)
    np.testing.assert_allclose(out.zmp_desired, (0.01, 0.02), atol=1e-15)
    assert out.left_load_ratio == pytest.approx(0.6)  # 0.02 of the 0.2 m towards the left foot


def test_a_dcm_error_moves_the_desired_zmp_the_same_way_by_one_plus_the_gain_over_omega():
    s = stabiliser(dcm_integral_gain=0.0)
    error = np.array([0.01, -0.004])
    out = tick(s, com_error=error)
    np.testing.assert_allclose(out.dcm_error, error, atol=1e-15)
    np.testing.assert_allclose(out.zmp_desired, (1.0 + 3.0 / OMEGA) * error, rtol=1e-12)
    # a velocity error counts divided by ω: the DCM is c + ċ / ω
    s = stabiliser(dcm_integral_gain=0.0)
    out = tick(s, com_vel_error=(0.03, 0.0))
    np.testing.assert_allclose(out.dcm_error, (0.03 / OMEGA, 0.0), atol=1e-15)
    np.testing.assert_allclose(out.zmp_desired, ((1.0 + 3.0 / OMEGA) * 0.03 / OMEGA, 0.0))


def test_the_dcm_integral_adds_up_and_saturates():
    s = stabiliser()  # K_i = 20, saturated at 5 mm·s
    error = np.array([0.01, -0.01])
    out = tick(s, com_error=error)
    np.testing.assert_allclose(s.dcm_integral, DT * error)
    np.testing.assert_allclose(out.zmp_desired, (1 + 3 / OMEGA) * error + 20 / OMEGA * DT * error)
    for _ in range(2000):  # 2 s of 1 cm: 20 mm·s without the cap
        out = tick(s, com_error=error)
    np.testing.assert_allclose(s.dcm_integral, (0.005, -0.005))
    np.testing.assert_allclose(
        out.zmp_desired, (1 + 3 / OMEGA) * error + 20 / OMEGA * 0.005 * np.sign(error)
    )


def test_in_single_support_the_desired_zmp_is_clipped_into_the_stance_sole():
    s = stabiliser(dcm_integral_gain=0.0)
    loads = np.array([wrench(WEIGHT), wrench(0.0)])
    out = tick(s, com_error=(0.3, 0.3), contact=LEFT_ONLY, wrenches=loads)
    # the left sole's corner, the margin in from both edges
    np.testing.assert_allclose(out.zmp_desired, (0.1 - 0.015, 0.1 + 0.05 - 0.015))
    assert out.left_load_ratio == 1.0
    out = tick(s, com_error=(-0.3, 0.0), contact=LEFT_ONLY, wrenches=loads)
    np.testing.assert_allclose(out.zmp_desired, (-0.085, 0.1 - 0.035))  # nearest: inner edge
    # a turned sole: at yaw π/2 its length lies along y
    turned = (0.5, 0.2, 0.0, np.pi / 2)
    out = tick(
        s, com_error=(0.3, 0.3), soles=(turned, RIGHT_SOLE), contact=LEFT_ONLY, wrenches=loads
    )
    np.testing.assert_allclose(out.zmp_desired, (0.5 + 0.035, 0.2 + 0.085), atol=1e-12)


def test_in_double_support_the_desired_zmp_sets_the_load_ratio_within_0_and_1():
    s = stabiliser()
    assert tick(s, zmp_ref=(0.0, 0.0)).left_load_ratio == pytest.approx(0.5)
    assert tick(s, zmp_ref=(0.05, -0.05)).left_load_ratio == pytest.approx(0.25)
    assert tick(s, zmp_ref=(0.0, 0.3)).left_load_ratio == 1.0
    assert tick(s, zmp_ref=(0.0, -0.3)).left_load_ratio == 0.0
    # mid-step, the left foot 0.2 m ahead: the ratio is along the line between the feet
    staggered = ((0.2, 0.1, 0.0, 0.0), RIGHT_SOLE)
    assert tick(s, zmp_ref=(0.15, 0.05), soles=staggered).left_load_ratio == pytest.approx(0.75)
    assert tick(s, zmp_ref=(0.0, 0.1), soles=staggered).left_load_ratio == pytest.approx(0.5)


@pytest.mark.parametrize("yaw", [0.0, np.pi / 2])
def test_foot_damping_tilts_the_ankle_to_move_the_cop_onto_its_target(yaw):
    """Stance foot on the left, its CoP 1 cm behind its target and 1 cm to its right.

    Pitch > 0 (about the sole's y) puts the toe down and moves the CoP forward; roll < 0
    (about its x) puts the sole's +y edge down and moves the CoP to the left.
    """
    sole = (0.0, 0.0, 0.0, yaw)
    c, s_ = np.cos(yaw), np.sin(yaw)
    forward, left = np.array([c, s_]), np.array([-s_, c])
    target = 0.01 * forward  # the reference ZMP, 1 cm ahead of the sole's centre
    cop = -0.01 * left  # measured 1 cm to the sole's right (in the world, from the sole)
    st = stabiliser()
    loads = np.array([wrench(WEIGHT, tuple(cop)), wrench(0.0)])
    out = tick(st, zmp_ref=target, soles=(sole, RIGHT_SOLE), contact=LEFT_ONLY, wrenches=loads)
    # torque errors of WEIGHT x 1 cm about the sole's axes, at A_cop = 0.01 for one tick
    rate = 0.01 * WEIGHT * 0.01
    np.testing.assert_allclose(out.foot_tilt[0], (-DT * rate, DT * rate), rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(out.foot_tilt[1], 0.0)  # not loaded


def test_foot_damping_is_rate_limited_and_an_unloaded_foot_comes_back_flat():
    st = stabiliser()
    loads = np.array([wrench(WEIGHT, (-0.05, 0.0)), wrench(0.0)])
    for _ in range(100):
        out = tick(st, zmp_ref=(0.05, 0.1), contact=LEFT_ONLY, wrenches=loads)
    # 88 N·m x 0.01 would be 0.88 rad/s: capped at 0.2 rad/s
    assert out.foot_tilt[0, 1] == pytest.approx(100 * DT * 0.2)
    before = out.foot_tilt[0].copy()
    out = tick(st, zmp_ref=(0.05, 0.1), contact=BOTH, wrenches=np.zeros((2, 6)))
    np.testing.assert_allclose(out.foot_tilt[0], before * (1.0 - DT / 0.3))


def test_force_difference_raises_the_overloaded_foot_and_lowers_the_other():
    s = stabiliser()
    loads = np.array([wrench(600.0), wrench(WEIGHT - 600.0)])  # desired: half each
    out = tick(s, wrenches=loads)
    assert out.left_load_ratio == pytest.approx(0.5)
    dz = 1e-4 * (0.0 - (600.0 - (WEIGHT - 600.0)))  # A_dfz (desired - measured)
    step = DT * 0.5 * dz * (1.0 - DT / 1.0)  # then the leak
    np.testing.assert_allclose(out.foot_height, (-step, step), rtol=1e-12)
    assert out.foot_height[0] > 0.0 > out.foot_height[1]
    # balanced as desired: nothing moves but the leak back to the reference
    before = out.foot_height.copy()
    out = tick(s, wrenches=np.array([wrench(WEIGHT / 2), wrench(WEIGHT / 2)]))
    np.testing.assert_allclose(out.foot_height, before * (1.0 - DT))


def test_force_difference_follows_the_desired_load_ratio():
    s = stabiliser()
    out = tick(s, zmp_ref=(0.0, 0.1))  # all on the left wanted, half measured
    assert out.left_load_ratio == 1.0
    assert out.foot_height[0] < 0.0 < out.foot_height[1]  # left down, so it takes more


def test_a_landing_foot_that_bears_nothing_is_lowered_and_the_lifting_foot_is_left_alone():
    s = stabiliser()
    single = np.array([wrench(WEIGHT), wrench(0.0)])
    tick(s, contact=LEFT_ONLY, wrenches=single)  # the right foot swings
    out = tick(s, contact=BOTH, wrenches=single)  # it lands by the plan, still unloaded
    share = 0.5 * WEIGHT
    np.testing.assert_allclose(out.foot_height, (0.0, -DT * 1e-4 * share * (1.0 - DT)))
    # later the left foot, about to lift, is unloaded: it is not lowered
    s = stabiliser()
    tick(s, contact=LEFT_ONLY, wrenches=single)
    tick(s, contact=BOTH)
    out = tick(s, contact=BOTH, wrenches=np.array([wrench(0.0), wrench(WEIGHT)]))
    np.testing.assert_array_equal(out.foot_height, 0.0)


def test_com_admittance_is_off_by_default_and_moves_the_com_against_the_zmp_error():
    out = tick(stabiliser(), zmp_measured=(-0.02, 0.01))
    np.testing.assert_array_equal(out.com_offset, 0.0)
    s = stabiliser(com_admittance=2.0)
    out = tick(s, zmp_measured=(-0.02, 0.01))  # desired (0, 0): measured behind, to the left
    np.testing.assert_allclose(out.com_offset, (-DT * 2.0 * 0.02, DT * 2.0 * 0.01))
    out = tick(s, zmp_measured=(np.nan, np.nan))  # in the air: unchanged
    np.testing.assert_allclose(out.com_offset, (-DT * 2.0 * 0.02, DT * 2.0 * 0.01))


def test_disabled_it_reports_the_dcm_error_and_corrects_nothing():
    s = stabiliser(enabled=False, com_admittance=2.0)
    loads = np.array([wrench(700.0, (-0.03, 0.02)), wrench(WEIGHT - 700.0, (0.02, 0.0))])
    for _ in range(100):
        out = tick(s, com_error=(0.02, -0.01), wrenches=loads, zmp_measured=(0.05, 0.0))
    np.testing.assert_allclose(out.dcm_error, (0.02, -0.01))
    for correction in (out.com_offset, out.foot_tilt, out.foot_height, out.zmp_desired):
        np.testing.assert_array_equal(correction, 0.0)
    np.testing.assert_array_equal(s.dcm_integral, 0.0)


def test_hold_edge_cop_leaves_a_cop_on_the_edge_the_dcm_feedback_wants_it_beyond():
    """The DCM 0.3 m to the left of a left stance sole: the desired ZMP clipped to the margin."""
    assert StabiliserConfig().hold_edge_cop is False
    # the measured CoP on the sole's left edge (0.05 m), beyond the target (0.035 m)
    loads = np.array([wrench(WEIGHT, (0.0, 0.05)), wrench(0.0)])
    pulled, held = stabiliser(), stabiliser(hold_edge_cop=True)
    for _ in range(10):
        out_pulled = tick(pulled, com_error=(0.0, 0.3), contact=LEFT_ONLY, wrenches=loads)
        out_held = tick(held, com_error=(0.0, 0.3), contact=LEFT_ONLY, wrenches=loads)
    assert out_pulled.foot_tilt[0, 0] > 0.0  # rolled to bring the CoP back in to 0.035
    assert out_held.foot_tilt[0, 0] == 0.0  # left on the edge
    # a CoP on the other side of its target is still brought to it
    inside = np.array([wrench(WEIGHT, (0.0, 0.0)), wrench(0.0)])
    out = tick(held, com_error=(0.0, 0.3), contact=LEFT_ONLY, wrenches=inside)
    assert out.foot_tilt[0, 0] < 0.0
