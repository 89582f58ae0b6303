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
            double support to the end of the run, in place while the command is zero;
            ``online``: as ``commanded``, but the schedule is grown from the command as
            it comes instead of planned ahead (controller/online_steps.py), so a stop
            is not foreseen: a teleoperated session steps online.
        step_timing: step timing adaptation (controller/step_timing.py): with a DCM error
            beyond the dead band, the swing foot's touchdown time is decided with its
            foothold (sooner or later, the rest of the walk moved with it) instead of
            the foothold alone. False: today's location-only step adjustment.
        recovery_from_standing: a robot pushed while standing, its DCM beyond
            ``standing_step_margin_m`` inside its soles, takes recovery steps (the walk
            ``recovery_steps`` and ``recovery_capture`` describe) whether or not
            ``step_timing`` is on; the walking pushes are answered as before (step timing
            only with ``step_timing``), also once a pushed walk has come to rest: only a
            robot that has not walked (every step so far a recovery step) takes them.
            On by default with the capture walk's keys below (docs/benchmarks.md,
            "Standing pushes without step timing": every standing cell of the push
            matrix above the ankles alone, the walking rows run for run the same).
            False: only ``step_timing`` turns those steps on.
        recovery_steps: with step timing or ``recovery_from_standing``, a robot pushed
            while standing, its DCM beyond ``standing_step_margin_m`` inside its soles,
            takes this many steps (the last a closing step beside the other foot).
        recovery_capture: recovery steps from standing as capture
            steps (controller/recovery.py): the foot on the side the DCM leaves the
            soles (or the less loaded one) steps first, after ``recovery_transfer_s``,
            each step in ``recovery_single_support_s``; the walker's reference restarts
            from the measured CoM, so the MPC's CoP and terminal DCM constraints place
            the steps where the measured DCM can be caught, and no step adjustment moves
            them until the walk's closing step has landed. False: the steps alternate
            from the last closing step and the step adjustment (with ``step_timing``
            the step timing adaptation) places them.
        recovery_transfer_s: with ``recovery_capture``, the weight transfer before the
            first recovery step lifts [s].
        recovery_single_support_s: with ``recovery_capture``, the single support of each
            recovery step [s]. 0.4 s, and the gait's 0.7 s, leave the CoM on one foot so
            long that the QP from a CoM moving at 0.3 m/s has no solution.
        recovery_reach_scale: with ``recovery_capture``, the foot hull's forward and
            backward bounds (``forward_max_m``, ``forward_min_m``) are scaled by this
            while the walk lasts, so recovery steps may reach further than the gait's
            (1: the gait's hull). At 1.6 (0.35 m forward, 0.24 m back) a stand pushed
            forward at 0.525 m/s or backward at 0.45 m/s is caught (at 1 it is not), but
            one pushed forward at 0.45 m/s falls: the plan steps further than it must and
            the feet overshoot their footholds by several cm (the swing's fault, gone with
            ``recovery_swing_flat_s`` = 0.01).
        standing_step_margin_m: how far inside the soles' outer edges the standing DCM
            may go before the robot steps [m]; the polygon's CoP margin by default.
        min_single_support_s: shortest single support a retimed step may have [s].
        max_single_support_s: longest single support a retimed step may have [s].
        swing_speed_m_s: with step timing, the mean horizontal speed the swing foot may
            travel at to a new foothold in the time left [m/s]. As ``step_reach_m_s``: at
            1.0 the robot fell from mid-swing pushes (0.38 m/s outward, 0.27 inward) that
            it survives at 0.5.
        swing_forward_speed_m_s: with step timing, the same along the stance foot (0:
            ``swing_speed_m_s``, which is then the speed across it) [m/s]. At 0.8 m/s in
            every direction, mid-swing forward pushes gained 0.15 m/s and outward ones
            lost 0.3; at 0.8 along only (with the recovery hull) the mid-swing row moved
            by one bisection step at most (forward-outward and backward +0.075,
            backward-inward -0.075). 1.2 m/s along with ``landing_on_contact`` and the
            recovery reach below (the defaults together): mid-swing forward 0.375 ->
            0.600 m/s and no cell of the push matrix below the controller without them.
        timing_cost_m_s: with step timing, what moving a landing by 1 s costs against
            the DCM offset the step cannot catch [m/s].
        recovery_forward_m: a step adjusted for a DCM error beyond the dead band may land
            this much further forward, and further back, than the foot hull allows a
            planned step (``FootHull.forward_max_m``, ``forward_min_m``) [m]. Talos walks
            on steps of 0.35-0.4 m forward and back (the IK within 3.5 cm), the hull
            plans 0.22 / 0.15. 0: the hull's. 0.13 and ``recovery_outward_m`` 0.07
            (0.35 m forward, -0.28 m back, 0.55 m out) are the defaults that go with
            ``landing_on_contact``.
        recovery_outward_m: the same outward, beyond ``FootHull.width_max_m`` [m]
            (Talos side-steps 0.5 m); the inner bound, the feet's gap, is never widened.
        recovery_backward_scale: with ``recovery_capture``, the backward bound
            (``forward_min_m``) is scaled by this instead (0: ``recovery_reach_scale``).
        recovery_width_scale: with ``recovery_capture``, the foot hull's widest stance
            (``FootHull.width_max_m``) is scaled by this while the walk lasts (1: the
            gait's hull).
        recovery_swing_flat_s: with ``recovery_capture``, the time each recovery swing
            holds still horizontally after lift-off and before touchdown
            (``SwingConfig.flat_s``) [s]; negative: the gait's (0.05 s). With the gait's
            holds a 0.3 s single support leaves 0.2 s to move the foot 0.3 m: the
            position-servoed leg (kp 1e4, kv 1e2, damping towards zero joint velocity)
            falls 5.5 cm behind that reference at mid-swing and ends 8 cm past its
            foothold (a stand pushed forward at 0.45 m/s), so the robot stands on a
            support its plan does not have. At 0.01 (0.28 s of travel, about half the
            acceleration) the foot lands within 1 cm of its foothold.
        recovery_land_on_contact: with ``recovery_capture``, each recovery swing touches
            down when it meets the ground and its landing (the rest of the walk with it)
            moves to then, as ``landing_on_contact`` does for a pushed walking step. Pushed
            forward, the robot pitches over its stance toe and the swing foot meets the
            ground early, its reference still 1-2 cm up; landed by the clock, the
            reference went on down to the planned ground under load and the leg pushed
            the body up off both feet.
        recovery_replan_on_landing: with ``recovery_capture``, the walker's reference
            restarts from the measured CoM at the first MPC sample after each recovery
            step lands, not only when the walk starts: a landing's impact slows the CoM
            more than the plan's LIPM does, and the plan from its own reference then
            throws the next step too far and the stabiliser loads the foot about to lift.
        recovery_infeasible_to_dcm: with ``recovery_capture``, a capture-walk solve that
            is infeasible puts the walk's next foothold to land where the measured DCM
            will be at its landing (the CoP held at the stance sole's edge), within the
            walk's foot hull; otherwise that foothold is the infeasible iterate's, (0, 0)
            for a stand pushed sideways or diagonally at 0.525-0.6 m/s, and the stepping
            foot swings to the middle of the feet.
        recovery_soft_dcm_weight: with ``recovery_capture``, a capture-walk solve that is
            infeasible is solved again with slacks on its terminal-DCM rows weighted by
            this ρ and on its CoP rows by ``recovery_soft_cop_weight`` [1/m²]
            (``planner/soft_rows.py``): the nearest plan to an uncatchable push, where the
            hard QP gives none and the walker's reference coasts on the previous plan.
            0: off (the previous plan shifted, as for any infeasible solve).
        recovery_soft_cop_weight: ρ of the CoP rows' slacks in that softened solve
            [1/m²]; 0: the CoP rows stay hard, only the terminal DCM gives (the plan then
            leaves the horizon's last DCM outside its foot, never a CoP off the soles).
        recovery_velocity_weight_scale: with ``recovery_capture``, the capture walk's
            CoM velocity weights (``MpcWeights.velocity`` and ``mean_velocity``) scaled by
            this: below 1 the plan may take the walk's steps to slow the CoM, where the
            gait's weights stop it with one step to the hull's reach.
        recovery_cop_weight: with ``recovery_capture``, the capture walk's CoP-centring
            weight β [1/m²] (0: the gait's, ``MpcWeights.cop_at_rest`` = 100 as the
            command is zero): a lower β lets the plan hold the CoP towards the stance
            sole's edge, which slows the DCM, instead of at the sole's centre, from where
            the DCM runs further and the step must reach further to catch it.
        ik_backend: the whole-body IK's tick: ``python``, ``cpp`` (the same maths in
            C++, ``IkConfig.backend``; it needs the compiled library), or ``auto``:
            ``cpp`` when the library is built and loads, else ``python``
            (:func:`sim.controller.ik.native.resolve_backend`; the summary's
            ``ik.backend`` says which ran). The two agree to about 1e-12 rad in the
            joints, not to the last bit. ``cpp`` also runs
            the estimator's and the stabiliser's ticks in that library
            (:mod:`sim.controller.estimator_native`, :mod:`sim.controller.stabiliser_native`:
            their Python ticks' numbers to the last bit) and hands the IK its targets in
            one buffer (``WholeBodyIk.solve_flat``).
        lift_delay_max_s: an inward push (controller/lateral_steps.py): in double
            support, while the DCM error beyond ``step_dcm_deadband_m`` and the DCM
            (beyond that foot's centre line) point towards the foot about to lift, and
            the error along the stance foot is within the band, its lift waits, one MPC
            period at a time, up to this
            long per step [s], so the CoP can stay under that foot while the DCM comes
            back. 0: lifts as planned.
        landing_on_contact: a swing foot whose foothold a DCM error beyond the dead band
            has moved touches down when it meets the ground, short of or past its target
            along the target's heading (across it, within ``SwingConfig.arm_distance_m``
            as always), and its landing moves to then: the double support starts at once
            and the rest of the walk comes sooner. Pushed forward, the robot pitches
            over its stance toe and the swing foot meets the ground 0.1 s early and 2 cm
            short; not taken as a touchdown, it was pressed down and dragged on, which
            lifted the stance foot and put the robot on the new foot with its CoM still
            over the old one. The step after it is timed from the DCM with its foothold
            (``step_timing``'s decision for that step alone) and touches down wherever it
            meets the ground. False: a foot short of its target is dragged on.
        landing_load_n: a pushed swing foot (``landing_on_contact``) of a walking step
            that meets the ground from ``SwingConfig.arm_phase`` on carrying at least
            this vertical force [N] has landed where it is, however far across its
            target's heading, when it stands wider than the target (away from the stance
            foot) or the stance foot bears nothing: pushed diagonally early in the swing,
            the robot rolls onto a swing foot 1.5-3 cm across its target (20 % of the
            single support, forward-inward 0.375 m/s: 400 N on it, 1.5 cm wide;
            backward-outward 0.525: 1750 N, the stance foot in the air), and kept a swing
            it was driven on under load and the support schedule kept it in the air. A
            foot short of its target with both feet loaded is still dragged on (landed,
            mid-swing backward-outward 0.45 fell), and capture walks from standing keep
            their rule (landed, standing backward 0.6 fell). 0: across, only within
            ``SwingConfig.arm_distance_m``.
        swing_early_height_power: ``SwingConfig.early_height_power``: a swing whose
            landing a retime (step timing) brings sooner stays up while its re-planned
            sideways travel is under way, its height profile from the retime on run at
            τ to this power (τ: the fraction of the time then left). Pushed outward, the
            sped-up profile brought the foot down 4 cm short of its reference. 1: the
            profile is only sped up; at least 1.
        outward_step_timing: a swing whose DCM error beyond the dead band points outward
            (away from the stance foot, more than along it) is timed from the DCM with
            its foothold (``step_timing``'s decision for that swing alone,
            controller/lateral_steps.py: ``pushed_outward``). Pushed outward, the robot
            rolls over the stance sole's inner edge and the swing foot meets the ground
            early; landed where the plan put it along the stance foot, it stood ahead of
            the DCM, whose divergence had not carried it there yet, and the robot fell
            back off the new foot's heel. Timed, the landing is sooner and the foothold
            comes back with it. False: the foothold alone is moved.
        hold_edge_cop: the stabiliser's foot damping leaves a CoP that the DCM feedback
            wants beyond the sole's margin where it is, on the edge, instead of pulling it
            back to the margin (``StabiliserConfig.hold_edge_cop``; the C++ stabiliser
            has the same rule). Pulled back, the ankle rolls the stance sole
            (up to ``foot_tilt_max_rad``) and holds the other foot off the ground. False:
            always pulled back.
        hip_roll_max_rad: the hip strategy across the feet (controller/hip_strategy.py):
            while the estimated DCM is within ``hip_roll_margin_m`` of the soles'
            lateral edge or past it, the trunk's roll accelerates towards it, so the
            angular momentum moves the CMP past the edge the CoP cannot pass; up to this
            roll [rad], braking to stop there. 0: the trunk stays upright (the IK's
            torso task as always). It runs the Python IK (the C++ tick keeps the
            torso upright): ``ik_backend`` "auto" is then "python", "cpp" an error.
        hip_roll_shift_m: with ``hip_roll_max_rad``, the CMP shift the trunk's
            acceleration gives, m g shift / I of roll acceleration [m].
        hip_roll_margin_m: with ``hip_roll_max_rad``, how close to the soles' lateral
            edge the DCM starts the roll [m].
        hip_roll_return_rad_s: with ``hip_roll_max_rad``, the natural frequency of the
            critically damped return upright once the DCM is back inside [rad/s].
        hip_roll_inner_m: with ``hip_roll_max_rad``, on one foot a DCM this far past
            the stance sole's inner edge (pushed outward, towards the swing foot's side)
            starts the roll towards it too [m]. inf: only the outer edge counts (the
            DCM crosses the inner edge towards the next foothold as the robot walks).
        swing_attitude_gain: share of the measured error of a pushed swing sole's
            pitch, roll and height (against what the IK is asked for) taken off its IK
            target, so the real sole keeps its reference's attitude and height while the
            robot rotates over its stance sole's toe or heel (controller/swing_attitude.py).
            Without it the swing foot turns with the body, toe or heel down, meets the
            ground early and short and lands on its edge. Only a pushed swing (its foothold
            moved by a DCM error, and the step after an early landing) is corrected, so
            unpushed walks are unchanged. 0: off; at most 1.
        swing_attitude_roll: with ``swing_attitude_gain``, the roll is corrected too
            (False: pitch and height only).
        swing_attitude_sagittal_only: with ``swing_attitude_gain``, only a swing whose DCM
            error points along the stance foot when it is first pushed (its forward or
            backward part at least twice its lateral one) is corrected.
        landing_on_contact_anywhere: with ``landing_on_contact``, a pushed swing foot
            touches down wherever it meets the ground, across its target's heading too
            (not only within ``SwingConfig.arm_distance_m`` of it). Pushed diagonally, the
            robot rotates over its stance sole's corner and the swing foot meets the
            ground short of its target across the heading as well; not taken as a
            touchdown, its reference goes on and the leg, pressed into the ground and
            dragged towards it (2.7 kN, 1 kN backward for 50 ms), throws the body up and
            back.
        landing_on_contact_across_m: with ``landing_on_contact_anywhere``, how far across
            its target's heading a pushed swing's contact may be and still be its
            touchdown [m] (inf: anywhere).
        stance_attitude_gain: share of a stance sole's measured tilt (against what the
            IK is asked for) added to its IK target while a pushed swing is in the air
            and ``stance_attitude_hold_s`` after it, so the IK's model stands on the sole
            as it is (rotating over its toe or heel) and its upright torso is upright in
            the world (controller/stance_attitude.py). 0: off; at most 1.
        stance_attitude_hold_s: with ``stance_attitude_gain``, how long after a pushed
            swing touched down the feet on the ground are still followed [s].
        stance_attitude_roll: with ``stance_attitude_gain``, the roll is followed too
            (False: pitch only).
    """

    replan_dcm_threshold_m: float = math.inf
    step_dcm_gain: float = 2.0
    step_dcm_deadband_m: float = 0.03
    step_reach_m_s: float = 0.5
    estimation: str = "odometry"
    stepping: str = "commanded"
    step_timing: bool = False
    recovery_from_standing: bool = True
    recovery_steps: int = 4
    recovery_capture: bool = True
    recovery_transfer_s: float = 0.1
    recovery_single_support_s: float = 0.3
    recovery_reach_scale: float = 2.0
    standing_step_margin_m: float = 0.02
    min_single_support_s: float = 0.45
    max_single_support_s: float = 0.8
    swing_speed_m_s: float = 0.5
    swing_forward_speed_m_s: float = 1.2
    timing_cost_m_s: float = 0.2
    recovery_forward_m: float = 0.13
    recovery_outward_m: float = 0.07
    recovery_backward_scale: float = 2.5
    recovery_width_scale: float = 1.0
    recovery_swing_flat_s: float = 0.01
    recovery_land_on_contact: bool = True
    recovery_replan_on_landing: bool = False
    recovery_infeasible_to_dcm: bool = True
    recovery_soft_dcm_weight: float = 0.0
    recovery_soft_cop_weight: float = 0.0
    recovery_velocity_weight_scale: float = 1.0
    recovery_cop_weight: float = 0.0
    ik_backend: str = "auto"
    lift_delay_max_s: float = 0.0
    landing_on_contact: bool = True
    landing_load_n: float = 300.0
    swing_early_height_power: float = 1.0
    outward_step_timing: bool = True
    hold_edge_cop: bool = True
    hip_roll_max_rad: float = 0.0
    hip_roll_shift_m: float = 0.03
    hip_roll_margin_m: float = 0.01
    hip_roll_return_rad_s: float = 3.0
    hip_roll_inner_m: float = math.inf
    swing_attitude_gain: float = 0.0
    swing_attitude_roll: bool = True
    swing_attitude_sagittal_only: bool = False
    landing_on_contact_anywhere: bool = False
    landing_on_contact_across_m: float = math.inf
    stance_attitude_gain: float = 0.0
    stance_attitude_hold_s: float = 0.3
    stance_attitude_roll: bool = False
