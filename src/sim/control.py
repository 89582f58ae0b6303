"""How the 1 kHz loop closes on the pattern generator (scenario table ``[control]``)."""

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class ControlConfig:
    """Loop-level choices of a full-model run.

    Attributes:
        replan_dcm_threshold_m: when the estimated DCM is further than this from the
            reference at an MPC sample, the generator re-plans from the estimated CoM
            state instead of its own reference, so it can move the next footholds
            (push recovery). Below it the plan stays smooth and noise-free, as in
            lipm_walking_controller. ``inf``: always from the reference.
        estimation: ``odometry`` (encoders, IMU, sole forces) or ``ground_truth``.
    """

    replan_dcm_threshold_m: float = math.inf
    estimation: str = "odometry"
