import numpy as np

from sim.controller.swing import SwingConfig, SwingFoot, evaluate, quintic


def test_quintic_meets_its_boundary_conditions():
    p0, v0, a0, p1 = (
        np.array([0.0, 1.0]),
        np.array([0.5, -0.2]),
        np.array([1.0, 0.3]),
        np.array([2.0, 0.0]),
    )
    c = quintic(p0, v0, a0, p1, 0.6)
    assert np.allclose(evaluate(c, 0.0), (p0, v0, a0))
    end = evaluate(c, 0.6)
    assert np.allclose(end[0], p1) and np.allclose(end[1], 0.0) and np.allclose(end[2], 0.0)


def test_swing_lifts_at_zero_velocity_and_lands_flat_on_its_target_at_the_landing_speed():
    cfg = SwingConfig(apex_m=0.05, flat_s=0.05)
    swing = SwingFoot(cfg, 1.0, 1.7, np.array([0.0, -0.1, 0.0]))
    swing.retarget(1.0, np.array([0.16, -0.1, 0.1]))
    z_mid, _ = swing.height(1.35)
    # the apex plus the landing term's v T s^4 (1 - s) at s = 1/2
    assert abs(z_mid - (0.05 + cfg.late_speed_m_s * 0.7 / 32.0)) < 1e-12
    assert swing.height(1.0) == (0.0, 0.0)
    z, dz = swing.height(1.7)
    assert abs(z) < 1e-12 and abs(dz + cfg.late_speed_m_s) < 1e-12
    pose, vel, _ = swing.horizontal(1.7)
    assert np.allclose(pose, [0.16, -0.1, 0.1]) and np.allclose(vel, 0.0)
    # it leaves vertically: no horizontal motion during the first flat_s
    assert np.allclose(swing.horizontal(1.04)[0], [0.0, -0.1, 0.0])


def test_the_1khz_read_is_horizontal_bit_for_bit():
    swing = SwingFoot(SwingConfig(), 1.0, 1.7, np.array([0.0, -0.1, 0.0]))
    times = np.arange(0.99, 1.75, 0.001)
    for t in times[:20]:  # before any target: the start, still
        assert swing.horizontal_rate(t) == (swing.horizontal(t)[0].tolist(), [0.0, 0.0, 0.0])
    swing.retarget(1.0, np.array([0.16, -0.1, 0.1]))
    for t in times:
        if abs(t - 1.3) < 5e-4:
            swing.retarget(t, np.array([0.18, -0.08, 0.12]))
        pose, velocity, _ = swing.horizontal(t)
        assert swing.horizontal_rate(t) == (pose.tolist(), velocity.tolist())
    swing.touch_down(1.72)
    assert swing.horizontal_rate(1.74) == (swing.landed_pose.tolist(), [0.0, 0.0, 0.0])


def test_retargeting_mid_swing_keeps_the_reference_smooth():
    swing = SwingFoot(SwingConfig(), 0.0, 0.7, np.zeros(3))
    swing.retarget(0.0, np.array([0.2, 0.0, 0.0]))
    before = swing.horizontal(0.3)
    swing.retarget(0.3, np.array([0.25, 0.05, 0.0]))
    after = swing.horizontal(0.3)
    for a, b in zip(before, after, strict=True):
        assert np.allclose(a, b)
    assert np.allclose(swing.horizontal(0.7)[0], [0.25, 0.05, 0.0])
