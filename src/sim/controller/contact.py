"""Touchdown detection from the sole force/torque sensors.

A foot is in contact when the vertical ground force on it has stayed above a threshold for
a few consecutive ticks. The threshold sits many times above the sensors' force noise
(5 N standard deviation in the noise scenarios: 30 N is 6 σ, so noise alone crosses it
about once in 10⁹ ticks, and never for several ticks in a row), and well below the load of
a foot that has really landed (hundreds of N). The few ticks of debounce reject the
single-tick spike of a heel or toe brushing the ground, at the cost of a few ms of delay.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ContactConfig:
    """Touchdown detector settings.

    Attributes:
        force_n: vertical force a foot must exceed to count as touching [N] (as the
            stabiliser's ``contact_force_n``: six times the 5 N F/T noise).
        ticks: consecutive ticks above ``force_n`` before contact is declared.
    """

    force_n: float = 30.0
    ticks: int = 3


class ContactDetector:
    """Debounced per-foot contact from the measured vertical sole forces.

    Args:
        config: threshold and debounce.
    """

    def __init__(self, config: ContactConfig | None = None):
        self.config = config or ContactConfig()
        self._above_ticks = [0, 0]
        self.touching = np.zeros(2, dtype=bool)

    def update(self, vertical_force_n: np.ndarray) -> np.ndarray:
        """Feed one tick's (left, right) vertical forces [N]; (2,) feet in contact.

        The returned array is reused at every tick: copy it to keep it.
        """
        force_n, ticks = self.config.force_n, self._above_ticks
        for side, force in enumerate(np.asarray(vertical_force_n).tolist()):
            ticks[side] = ticks[side] + 1 if force > force_n else 0
        self.touching[:] = (ticks[0] >= self.config.ticks, ticks[1] >= self.config.ticks)
        return self.touching
