"""A swing whose landing comes sooner stays up while it travels ([control]
swing_early_height_power, ``SwingConfig.early_height_power``)."""

import numpy as np

from sim.controller.config import ControlConfig
from sim.controller.swing import SwingConfig, SwingFoot


def _retimed_sooner(power: float) -> SwingFoot:
    """A 0.6 s swing 0.2 m sideways, retimed at 0.3 s to land at 0.45 s instead of 0.6 s."""
    swing = SwingFoot(SwingConfig(early_height_power=power), 0.0, 0.6, np.zeros(3))
    swing.retarget(0.0, np.array([0.0, -0.2, 0.0]))
    swing.retime(0.3, 0.45)
    return swing


def test_the_held_profile_stays_up_and_still_lands_at_its_time():
    assert ControlConfig().swing_early_height_power == 1.0
    assert SwingConfig().early_height_power == 1.0
    sped_up, held = _retimed_sooner(1.0), _retimed_sooner(2.0)
    # continuous at the retime
    assert abs(held.height(0.3)[0] - sped_up.height(0.3)[0]) < 1e-12
    # a third of the time left on, the held foot is higher
    assert held.height(0.35)[0] > sped_up.height(0.35)[0] + 0.005
    # both reach the planned ground at the new land time, descending
    for swing in (sped_up, held):
        z, dz = swing.height(0.45)
        assert abs(z) < 1e-9 and dz < 0.0


def test_a_later_landing_is_only_slowed_down():
    slowed = SwingFoot(SwingConfig(early_height_power=2.0), 0.0, 0.6, np.zeros(3))
    plain = SwingFoot(SwingConfig(), 0.0, 0.6, np.zeros(3))
    for swing in (slowed, plain):
        swing.retime(0.3, 0.7)
    for t in (0.35, 0.5, 0.65):
        assert slowed.height(t) == plain.height(t)
