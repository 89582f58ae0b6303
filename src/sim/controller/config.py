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
        step_dcm_gain: step adjustment: while a foot swings, its foothold moves by this
            times the estimated DCM error beyond ``step_dcm_deadband_m`` (per axis), and
            the plan is solved again with the foothold held there. The plan keeps
            starting from its own reference, so the stabiliser goes on correcting the
            DCM error with the ankles while the step catches what they cannot. 0: off.
        step_dcm_deadband_m: DCM error per axis the stabiliser is left to correct alone
            [m]. Unpushed walks should stay below it, so their steps go where planned.
            The error is that of the estimator's LIPM-filtered DCM, whose own error under
            2 mrad of IMU noise is below 1 cm RMS (the unfiltered finite difference's
            was several cm): the band sits above that noise and the unpushed walks'
            tracking error, so only a real DCM error moves a step.
        step_reach_m_s: the adjusted foothold stays within this speed times the swing's
            remaining horizontal travel time of where the foot was heading, so the plan
            puts it where the foot can still get to [m/s].
        estimation: ``odometry`` (encoders, IMU, sole forces) or ``ground_truth``.
        stepping: ``commanded``: the robot steps while the command is non-zero and stands
            between (the support schedule is planned from the scenario's walking
            intervals, known ahead); ``throughout``: it steps from the first initial
            double support to the end of the run, in place while the command is zero.
            A teleoperated session steps throughout: its command is not known ahead,
            and a schedule planned from it would foresee its stops.
    """

    replan_dcm_threshold_m: float = math.inf
    step_dcm_gain: float = 2.0
    step_dcm_deadband_m: float = 0.03
    step_reach_m_s: float = 0.5
    estimation: str = "odometry"
    stepping: str = "commanded"
