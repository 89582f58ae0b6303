"""What a scenario may ask: the limits a validated scenario is checked against.

:func:`check_feasible` is the last step of :func:`sim.scenario.parse.parse`: durations, the
sensing delay, the no-slip iterations, and every command segment against the velocities the
gait and the foot hull allow (:func:`velocity_limits`, :func:`check_combined`).
"""

import dataclasses

from sim.errors import ScenarioError
from sim.planner.config import GeneratorConfig
from sim.scenario.spec import Scenario
from sim.world.perturbations import FRICTION_CONES

#: Longest scenario [s]. The full model keeps its 1 kHz logs in memory, about 2.5 kB a tick
#: (the 35 link poses for the recording): 600 s is 1.5 GB and, at about 2.5x real time,
#: four minutes of wall time. The shipped scenarios last 6 to 10 s.
MAX_DURATION_S = 600.0
#: Largest sensing delay [ms]: the delay line holds this many readings, and a controller
#: a second behind its sensors (more than a step of 0.8 s) no longer walks.
MAX_SENSING_DELAY_MS = 1000
#: Most no-slip solver iterations: MuJoCo's documentation suggests a few; 10 remove the
#: soles' creep on a 5° slope, and each costs about a main-solver iteration.
MAX_NOSLIP_ITERATIONS = 100
#: Largest impratio: MuJoCo's documentation uses up to 100 to stop slip altogether.
MAX_IMPRATIO = 1000.0


def velocity_limits(
    config: GeneratorConfig, backward: bool = False, yaw_rate_rad_s: float = 0.0
) -> tuple[float, float, float]:
    """Largest |v_x|, |v_y|, |ω_z| the gait and the foot hull allow at steady state.

    Turning at ``yaw_rate_rad_s`` turns each step by ω_z times the step duration, which
    widens the hull's inner bound (``FootHull.inner_width_m``: the soles keep their gap)
    and so lowers the lateral limit.
    """
    step_s = config.timing.step_s
    hull = config.hull
    vx = (-hull.forward_min_m if backward else hull.forward_max_m) / step_s
    # sidewalking: both feet advance by (width_max - inner width) every two steps
    step_yaw = min(abs(yaw_rate_rad_s) * step_s, hull.max_step_yaw_rad)
    vy = (hull.width_max_m - float(hull.inner_width_m(step_yaw))) / (2.0 * step_s)
    wz = hull.max_step_yaw_rad / step_s
    return vx, vy, wz


#: Turning while side-stepping, the gait walks about this long times v_y ω_z off its v_x
#: [s]: the slope of the steady v_x error against v_y ω_z over 17 combined commands on the
#: LIPM with the shipped gait (0.6-0.9 s; the full model misses by the same, ±20 % of
#: v_x at (0.1, -0.1, 0.3) and (-0.1, 0.1, -0.3)).
TURN_SIDESTEP_LEAK_S = 0.7
#: That leak may be at most this fraction of |v_x| (10 %: with the few % that turning
#: alone costs, the steady v_x stays within 15 % of its command).
TURN_SIDESTEP_LEAK_FRACTION = 0.1


def check_combined(velocity: tuple[float, float, float]) -> str | None:
    """Why the gait cannot do (v_x, v_y, ω_z) together, or None (the axes are checked alone).

    Turning while side-stepping leaks v_y ω_z into v_x (``TURN_SIDESTEP_LEAK_S``); the
    leak must stay within ``TURN_SIDESTEP_LEAK_FRACTION`` of |v_x|, so side-stepping while
    turning needs some forward (or backward) speed.
    """
    vx, vy, wz = velocity
    leak = TURN_SIDESTEP_LEAK_S * abs(vy * wz)
    allowed = TURN_SIDESTEP_LEAK_FRACTION * abs(vx)
    if leak <= allowed + 1e-12:
        return None
    return (
        f"v_y = {vy:g} m/s with ω_z = {wz:g} rad/s is beyond what the gait does together: "
        f"turning while side-stepping it walks about {TURN_SIDESTEP_LEAK_S:g} s x |v_y ω_z| = "
        f"{leak:.3f} m/s off its v_x, and at most {TURN_SIDESTEP_LEAK_FRACTION:.0%} of "
        f"|v_x| = {abs(vx):g} m/s ({allowed:.3f} m/s) is allowed; lower v_y or ω_z, or raise |v_x|"
    )


def check_feasible(scenario: Scenario, source: str) -> None:
    """Raise a ScenarioError saying what to change if the scenario asks what cannot be run."""
    config = scenario.config
    steps = scenario.duration_s / config.period_s
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ScenarioError(
            f"{source}: duration_s = {scenario.duration_s:g} must be a positive multiple of the "
            f"{config.period_s:g} s MPC period"
        )
    if scenario.duration_s > MAX_DURATION_S:
        raise ScenarioError(
            f"{source}: duration_s = {scenario.duration_s:g} is longer than the "
            f"{MAX_DURATION_S:g} s a run may last (its 1 kHz logs are kept in memory); "
            "split it into shorter scenarios"
        )
    for i, seg in enumerate(scenario.commands):
        if seg.start_s >= scenario.duration_s:
            raise ScenarioError(
                f"{source}: command[{i}] starts at {seg.start_s:g} s, at or after the run's end "
                f"(duration_s = {scenario.duration_s:g}); remove it or lengthen duration_s"
            )
    for i, push in enumerate(scenario.pushes):
        if push.time_s >= scenario.duration_s:
            raise ScenarioError(
                f"{source}: push[{i}] comes at {push.time_s:g} s, at or after the run's end "
                f"(duration_s = {scenario.duration_s:g}); remove it or lengthen duration_s"
            )
    ordered = sorted(scenario.commands, key=lambda seg: seg.start_s)
    for first, second in zip(ordered, ordered[1:], strict=False):
        if second.start_s < first.end_s - 1e-9:
            raise ScenarioError(
                f"{source}: command segments overlap ({first.start_s:g}-{first.end_s:g} s and "
                f"{second.start_s:g}-{second.end_s:g} s)"
            )
    if config.polygon.margin_m < 0:
        raise ScenarioError(
            f"{source}: [polygon] margin_m = {config.polygon.margin_m:g} would let the CoP "
            "outside the sole; it must not be negative"
        )
    half_length, half_width = config.polygon.half_extents_m
    if half_length <= 0 or half_width <= 0:
        raise ScenarioError(
            f"{source}: [polygon] margin_m = {config.polygon.margin_m:g} leaves no room for the "
            f"CoP on a {config.polygon.sole_length_m:g} x {config.polygon.sole_width_m:g} m sole"
        )
    hull = config.hull
    if hull.forward_min_m >= hull.forward_max_m or hull.width_min_m >= hull.width_max_m:
        raise ScenarioError(f"{source}: [hull] each *_min_m must be below its *_max_m")
    for name, value in dataclasses.asdict(config.weights).items():
        if value < 0:
            raise ScenarioError(f"{source}: [weights] {name} must not be negative, got {value:g}")
    names = ("v_x", "v_y", "ω_z")
    units = ("m/s", "m/s", "rad/s")
    for seg in scenario.commands:
        limits = velocity_limits(
            scenario.config, backward=seg.velocity[0] < 0, yaw_rate_rad_s=seg.velocity[2]
        )
        for value, limit, label, unit in zip(seg.velocity, limits, names, units, strict=True):
            if abs(value) > limit + 1e-12:
                raise ScenarioError(
                    f"{source}: {label} = {value:g} {unit} is beyond what the gait allows "
                    f"(|{label}| <= {limit:.3f} {unit} with {scenario.config.timing.step_s:g} s "
                    "steps, this foot hull and this yaw rate); lower it or widen [hull]"
                )
        why = check_combined(seg.velocity)
        if why is not None:
            raise ScenarioError(f"{source}: {why}")
    limits = scenario.limits
    for name, value in dataclasses.asdict(limits).items():
        if value <= 0:
            raise ScenarioError(
                f"{source}: [command_limits] {name} = {value:g} must be positive (it is how "
                "fast the command may grow; 0 or less never reaches the command)"
            )
    errors = scenario.model_errors
    if errors.sensing_delay_ms > MAX_SENSING_DELAY_MS:
        raise ScenarioError(
            f"{source}: [model] sensing_delay_ms = {errors.sensing_delay_ms} is beyond "
            f"{MAX_SENSING_DELAY_MS} ms"
        )
    if errors.torso_mass_scale <= 0 or (errors.friction is not None and errors.friction <= 0):
        raise ScenarioError(f"{source}: [model] torso_mass_scale and friction must be positive")
    if min(errors.imu_noise_rad, errors.force_noise_n, errors.encoder_noise_rad) < 0:
        raise ScenarioError(f"{source}: [model] noise levels must not be negative")
    if not 0 <= errors.noslip_iterations <= MAX_NOSLIP_ITERATIONS:
        raise ScenarioError(
            f"{source}: [model] noslip_iterations = {errors.noslip_iterations} must be in "
            f"0..{MAX_NOSLIP_ITERATIONS}"
        )
    if errors.friction_cone is not None and errors.friction_cone not in FRICTION_CONES:
        raise ScenarioError(
            f"{source}: [model] friction_cone = {errors.friction_cone!r} must be one of "
            f"{sorted(FRICTION_CONES)}"
        )
    if errors.impratio is not None and not 1.0 <= errors.impratio <= MAX_IMPRATIO:
        raise ScenarioError(
            f"{source}: [model] impratio = {errors.impratio:g} must be in 1..{MAX_IMPRATIO:g}"
        )
    control = scenario.control
    if not 0 < control.min_single_support_s <= control.max_single_support_s:
        raise ScenarioError(
            f"{source}: [control] min_single_support_s must be positive and at most "
            "max_single_support_s"
        )
    if control.recovery_steps < 1:
        raise ScenarioError(f"{source}: [control] recovery_steps must be at least 1")
    for name in ("recovery_transfer_s", "recovery_single_support_s"):
        if getattr(control, name) <= 0:
            raise ScenarioError(
                f"{source}: [control] {name} = {getattr(control, name):g} must be positive"
            )
    if control.recovery_reach_scale < 1:
        raise ScenarioError(
            f"{source}: [control] recovery_reach_scale = {control.recovery_reach_scale:g} "
            "must be at least 1 (recovery steps reach no less than the gait's)"
        )
    if control.recovery_width_scale < 1:
        raise ScenarioError(
            f"{source}: [control] recovery_width_scale = {control.recovery_width_scale:g} "
            "must be at least 1 (recovery steps reach no less than the gait's)"
        )
    if control.recovery_backward_scale != 0 and control.recovery_backward_scale < 1:
        raise ScenarioError(
            f"{source}: [control] recovery_backward_scale = "
            f"{control.recovery_backward_scale:g} must be 0 (recovery_reach_scale) or at least 1"
        )
    for name in ("recovery_soft_dcm_weight", "recovery_soft_cop_weight", "recovery_cop_weight"):
        if getattr(control, name) < 0:
            raise ScenarioError(
                f"{source}: [control] {name} = {getattr(control, name):g} must be at least 0"
            )
    if control.recovery_velocity_weight_scale <= 0:
        raise ScenarioError(
            f"{source}: [control] recovery_velocity_weight_scale = "
            f"{control.recovery_velocity_weight_scale:g} must be positive"
        )
    if control.recovery_swing_flat_s >= control.recovery_single_support_s / 2:
        raise ScenarioError(
            f"{source}: [control] recovery_swing_flat_s = {control.recovery_swing_flat_s:g} "
            "must be below half of recovery_single_support_s (negative: the gait's)"
        )
    if not control.swing_early_height_power >= 1:
        raise ScenarioError(
            f"{source}: [control] swing_early_height_power = "
            f"{control.swing_early_height_power:g} must be at least 1"
        )
    if control.swing_speed_m_s <= 0:
        raise ScenarioError(f"{source}: [control] swing_speed_m_s must be positive")
    for name in (
        "step_dcm_gain",
        "step_dcm_deadband_m",
        "step_reach_m_s",
        "timing_cost_m_s",
        "swing_forward_speed_m_s",
        "recovery_forward_m",
        "recovery_outward_m",
        "lift_delay_max_s",
        "landing_load_n",
        "hip_roll_max_rad",
        "hip_roll_margin_m",
        "hip_roll_inner_m",
    ):
        if getattr(control, name) < 0:
            raise ScenarioError(
                f"{source}: [control] {name} = {getattr(control, name):g} must not be negative"
            )
    if control.hip_roll_max_rad > 0:
        for name in ("hip_roll_shift_m", "hip_roll_return_rad_s"):
            if not getattr(control, name) > 0:
                raise ScenarioError(
                    f"{source}: [control] {name} must be positive with hip_roll_max_rad"
                )
        if control.ik_backend == "cpp":
            raise ScenarioError(
                f"{source}: [control] hip_roll_max_rad needs ik_backend 'python' or 'auto' "
                "(the C++ IK tick keeps the torso upright)"
            )
    if not 0 <= control.swing_attitude_gain <= 1:
        raise ScenarioError(
            f"{source}: [control] swing_attitude_gain = {control.swing_attitude_gain:g} "
            "must be in [0, 1] (0: off; 1: all of the measured error corrected)"
        )
    if not control.landing_on_contact_across_m > 0:
        raise ScenarioError(
            f"{source}: [control] landing_on_contact_across_m must be positive (inf: anywhere)"
        )
    if not 0 <= control.stance_attitude_gain <= 1:
        raise ScenarioError(
            f"{source}: [control] stance_attitude_gain = {control.stance_attitude_gain:g} "
            "must be in [0, 1] (0: off; 1: all of the measured tilt followed)"
        )
    if not control.stance_attitude_hold_s >= 0:
        raise ScenarioError(f"{source}: [control] stance_attitude_hold_s must be >= 0")
    if control.replan_dcm_threshold_m <= 0:
        raise ScenarioError(
            f"{source}: [control] replan_dcm_threshold_m must be positive (inf: never re-plan)"
        )
    solver = scenario.config.solver
    for name in ("eps_abs", "eps_infeasible", "mu_in"):
        if not getattr(solver, name) > 0:
            raise ScenarioError(f"{source}: [solver] {name} must be positive")
    for name in ("max_iter", "max_inner_iter"):
        if getattr(solver, name) < 1:
            raise ScenarioError(f"{source}: [solver] {name} must be at least 1")
    for where, value, choices in (
        ("[solver] active_set_backend", solver.active_set_backend, ("auto", "c", "python")),
        ("[control] ik_backend", control.ik_backend, ("auto", "cpp", "python")),
        ("[control] estimation", control.estimation, ("odometry", "ground_truth")),
        ("[control] stepping", control.stepping, ("commanded", "throughout", "online")),
        ("[gait] first_swing", scenario.config.timing.first_swing, ("left", "right")),
    ):
        if value not in choices:
            raise ScenarioError(f"{source}: {where} must be {_either(choices)}, got {value!r}")
    timing = scenario.config.timing
    for name in (
        "single_support_s",
        "double_support_s",
        "initial_double_support_s",
        "freeze_before_landing_s",
    ):
        value = getattr(timing, name)
        steps = value / scenario.config.period_s
        if value <= 0 or abs(steps - round(steps)) > 1e-9:
            raise ScenarioError(
                f"{source}: [gait] {name} = {value:g} must be a positive multiple of the "
                f"{scenario.config.period_s:g} s MPC period"
            )


def _either(choices: tuple[str, ...]) -> str:
    """``'a', 'b' or 'c'``: the choices as an error message lists them."""
    quoted = [repr(choice) for choice in choices]
    return ", ".join(quoted[:-1]) + " or " + quoted[-1]
