"""Balance feedback at 1 kHz for a position-controlled humanoid (after lipm_walking_controller).

1. DCM feedback: with ξ = c + ċ / ω and ξ̇ = ω (ξ - p), asking the DCM error to decay at
   K_p gives the desired ZMP  p_d = p_ref + (1 + K_p / ω) (ξ - ξ_ref) + (K_i / ω) ∫(ξ - ξ_ref),
   kept inside the support area.
2. Distribution: in double support the desired ZMP sets the left/right load ratio; each
   foot aims its own CoP at the point of its sole nearest p_d.
3. Foot damping (ankle admittance): each loaded foot tilts at A_cop (τ_measured - τ_desired)
   so its measured CoP moves where it is wanted. Position-controlled ankles otherwise
   hold an angle, not a torque: the CoP goes wherever the posture error pushes it.
4. Foot force difference: in double support the feet's heights move apart at
   A_dfz [(f_L - f_R)_desired - (f_L - f_R)_measured], so the load shifts as planned; a leak
   brings them back to the reference. A landing foot that bears nothing in double support
   is lowered at A_dfz times its missing share, since in a wide sidestep the stance
   ankle's roll (foot damping) can hold it off the ground and leave the ZMP on the
   stance sole's edge. The foot that is about to lift is left alone, since lowering it
   after a push destabilises the walk. A foot that touched down before its planned land
   time is loaded and damped, but the force difference waits for the schedule's double
   support: until then the plan wants all the weight on the stance foot, and pushing the
   early foot up for it left height offsets that drifted into the next steps.
5. CoM admittance (off by default): the CoM set-point moves against the ZMP error.

Everything it reads is what a robot measures: sole force/torque sensors and the CoM
estimate. The DCM error comes from the estimator's LIPM Kalman filter, not from a
differentiated position, so the (1 + K_p/ω) gain does not pass tick-to-tick sensor noise
on to the desired ZMP; the foot damping then integrates the torque error (a low-pass of
its own). Its outputs are offsets added to the IK's targets.
"""

import math
from dataclasses import dataclass

import numpy as np

from sim.controller.estimator import ComEstimate
from sim.controller.references import WalkReference
from sim.maths import GRAVITY_M_S2


@dataclass(frozen=True)
class StabiliserConfig:
    """Gains of the stabiliser (lipm_walking_controller's HRP-2Kai values as the start).

    Attributes:
        enabled: apply the corrections (off: the IK tracks the plan open loop).
        dcm_gain: K_p [1/s].
        dcm_integral_gain: K_i [1/s²].
        dcm_integral_leak_s: time constant of the leaky DCM-error integral [s].
        dcm_integral_max_m: saturation of that integral [m·s].
        zmp_margin_m: distance kept from the sole edges by the desired ZMP [m].
        foot_damping: A_cop, ankle tilt rate per torque error [rad/(s·N·m)].
        foot_tilt_rate_max: cap on that rate [rad/s].
        foot_tilt_max_rad: cap on the ankle tilt offset [rad].
        foot_tilt_leak_s: time constant bringing an unloaded foot back flat [s].
        force_difference_gain: A_dfz [m/(s·N)].
        force_difference_leak_s: vertical drift compensation time constant [s].
        force_difference_max_m: cap on each foot's height offset [m].
        com_admittance: CoM set-point rate per ZMP error [1/s] (0: off).
        com_offset_max_m: cap on the CoM offset [m].
        contact_force_n: a foot counts as loaded above this vertical force [N]: many
            times the F/T sensors' force noise (a few N), so noise does not make a foot
            flicker between loaded and unloaded.
        hold_edge_cop: foot damping leaves, per sole axis, a measured CoP that lies
            between its target and a desired ZMP beyond the margin (the DCM feedback
            wants the CoP on that edge): pulled back to the target, the ankle rolls the
            robot over the edge (``[control] hold_edge_cop``). False: always pulled to
            the target.
    """

    enabled: bool = True
    dcm_gain: float = 3.0
    dcm_integral_gain: float = 20.0
    dcm_integral_leak_s: float = 10.0
    dcm_integral_max_m: float = 0.005
    zmp_margin_m: float = 0.015
    foot_damping: float = 0.01
    foot_tilt_rate_max: float = 0.2
    foot_tilt_max_rad: float = 0.15
    foot_tilt_leak_s: float = 0.3
    force_difference_gain: float = 1e-4
    force_difference_leak_s: float = 1.0
    force_difference_max_m: float = 0.03
    com_admittance: float = 0.0
    com_offset_max_m: float = 0.05
    contact_force_n: float = 30.0
    hold_edge_cop: bool = False


@dataclass
class StabiliserOutput:
    """Corrections for the IK, and what they were computed from (for the recorder).

    Attributes:
        com_offset: (2,) added to the CoM set-point [m].
        foot_tilt: (2, 2) left/right (roll, pitch) added to the sole orientation [rad].
        foot_height: (2,) left/right added to the sole heights [m].
        zmp_desired: (2,) the DCM feedback's desired ZMP [m].
        dcm_error: (2,) ξ - ξ_ref [m].
        left_load_ratio: desired share of the weight on the left foot.
    """

    com_offset: np.ndarray
    foot_tilt: np.ndarray
    foot_height: np.ndarray
    zmp_desired: np.ndarray
    dcm_error: np.ndarray
    left_load_ratio: float = 0.5


class Stabiliser:
    """The stabiliser's state: DCM integral, ankle tilts, foot heights, CoM offset.

    Args:
        config: gains.
        dt_s: tick period [s].
        mass_kg: robot mass [kg].
        com_height_m: LIPM height [m].
        sole_half_extents_m: (half length, half width) of a sole [m].
    """

    def __init__(
        self,
        config: StabiliserConfig,
        dt_s: float,
        mass_kg: float,
        com_height_m: float,
        sole_half_extents_m: tuple[float, float],
    ):
        self.config = config
        self.dt_s = dt_s
        self.weight_n = mass_kg * GRAVITY_M_S2
        self.omega = float(np.sqrt(GRAVITY_M_S2 / com_height_m))
        self.sole_half = np.array(sole_half_extents_m)
        # the sole's half extents less the margin: where the desired CoPs may go
        self._inner_half = (
            float(self.sole_half[0] - config.zmp_margin_m),
            float(self.sole_half[1] - config.zmp_margin_m),
        )
        self.dcm_integral = np.zeros(2)
        self._planned_contact = [True, True]
        self._landing = -1  # the foot that touched down last by the plan (-1: none yet)
        self.out = StabiliserOutput(
            com_offset=np.zeros(2),
            foot_tilt=np.zeros((2, 2)),
            foot_height=np.zeros(2),
            zmp_desired=np.zeros(2),
            dcm_error=np.zeros(2),
        )

    def update(
        self,
        reference: WalkReference,
        estimate: ComEstimate,
        wrenches: np.ndarray,
        zmp_measured: np.ndarray | None = None,
    ) -> StabiliserOutput:
        """One tick.

        Args:
            reference: what the walk should do now (CoM, ZMP, soles, planned contacts).
            estimate: the estimated CoM and its velocity.
            wrenches: (2, 6) measured ground wrench per foot (world, about the sole origin).
            zmp_measured: net ZMP from the force sensors [m], for the CoM admittance
                (None or NaN: not measured, e.g. in the air).

        Returns:
            The corrections (``self.out``, reused at every tick).
        """
        # every input as Python floats: scalar maths is faster than numpy's on 2-vectors
        cfg, out, dt, omega = self.config, self.out, self.dt_s, self.omega
        (cx, cy, _), (vx, vy, _) = estimate.position_m.tolist(), estimate.velocity_m_s.tolist()
        (rx, ry, _), (rvx, rvy, _), _ = reference.com.tolist()
        soles, forces = reference.sole_pose.tolist(), wrenches.tolist()  # [side][entry]
        planned_contact = reference.in_contact.tolist()
        loaded = [
            forces[side][2] > cfg.contact_force_n and planned_contact[side] for side in (0, 1)
        ]
        for side in (0, 1):
            if planned_contact[side] and not self._planned_contact[side]:
                self._landing = side
            self._planned_contact[side] = planned_contact[side]
        xi_error = (cx + vx / omega - (rx + rvx / omega), cy + vy / omega - (ry + rvy / omega))
        out.dcm_error[:] = xi_error
        if not cfg.enabled:
            return out
        # 1. DCM feedback -> desired ZMP
        integral = self.dcm_integral.tolist()
        limit = cfg.dcm_integral_max_m
        for axis in (0, 1):
            value = integral[axis] + dt * (
                xi_error[axis] - integral[axis] / cfg.dcm_integral_leak_s
            )
            integral[axis] = min(limit, max(-limit, value))
        self.dcm_integral[:] = integral
        proportional, integral_gain = 1.0 + cfg.dcm_gain / omega, cfg.dcm_integral_gain / omega
        zmp_ref = reference.zmp.tolist()
        zmp_desired = [
            zmp_ref[axis] + proportional * xi_error[axis] + integral_gain * integral[axis]
            for axis in (0, 1)
        ]
        # 2. distribution: each foot's CoP target, and the load ratio
        targets = [self._nearest_in_sole(zmp_desired, soles[side]) for side in (0, 1)]
        if planned_contact[0] and planned_contact[1]:
            ax, ay = soles[0][0] - soles[1][0], soles[0][1] - soles[1][1]
            along = (zmp_desired[0] - soles[1][0]) * ax + (zmp_desired[1] - soles[1][1]) * ay
            ratio = min(1.0, max(0.0, along / (ax * ax + ay * ay)))
            out.zmp_desired[:] = zmp_desired
        else:
            ratio = 1.0 if planned_contact[0] else 0.0
            out.zmp_desired[:] = targets[0 if planned_contact[0] else 1]
        out.left_load_ratio = ratio
        # 3. foot damping: tilt each loaded ankle toward its CoP target
        rate_max, tilt_max = cfg.foot_tilt_rate_max, cfg.foot_tilt_max_rad
        tilts = out.foot_tilt.tolist()
        for side in (0, 1):
            tilt, (x, y, _, yaw), force = tilts[side], soles[side], forces[side]
            if loaded[side]:
                fz = force[2]
                cop_x = x - force[4] / fz
                cop_y = y + force[3] / fz
                # torque error in the world frame (about x, about y), then in the sole's
                tx = fz * (cop_y - targets[side][1])
                ty = -fz * (cop_x - targets[side][0])
                c, s = math.cos(yaw), math.sin(yaw)
                errors = [c * tx + s * ty, -s * tx + c * ty]
                if cfg.hold_edge_cop:
                    self._hold_edge(errors, zmp_desired, (cop_x, cop_y), soles[side])
                for i, error in enumerate(errors):
                    rate = min(rate_max, max(-rate_max, cfg.foot_damping * error))
                    tilt[i] = min(tilt_max, max(-tilt_max, tilt[i] + dt * rate))
            else:
                leak = dt / cfg.foot_tilt_leak_s
                tilt[0] -= leak * tilt[0]
                tilt[1] -= leak * tilt[1]
        out.foot_tilt[:] = tilts
        # 4. foot force difference in double support
        heights = out.foot_height.tolist()
        dz = 0.0
        scheduled_double = all(reference.scheduled_contact.tolist())
        if loaded[0] and loaded[1] and scheduled_double:
            desired_difference = (2.0 * ratio - 1.0) * self.weight_n
            measured_difference = forces[0][2] - forces[1][2]
            dz = cfg.force_difference_gain * (desired_difference - measured_difference)
        height_max, leak = cfg.force_difference_max_m, dt / cfg.force_difference_leak_s
        for side, sign in ((0, -0.5), (1, 0.5)):
            value = heights[side] + dt * sign * dz
            if side == self._landing and scheduled_double and not loaded[side]:
                # the landing foot bears nothing in double support (lifted by the stance
                # ankle's roll, or not down yet): lowered toward its share of the weight
                share = (ratio if side == 0 else 1.0 - ratio) * self.weight_n
                value -= dt * cfg.force_difference_gain * (share - max(0.0, forces[side][2]))
            value -= leak * value
            heights[side] = min(height_max, max(-height_max, value))
        out.foot_height[:] = heights
        self._admit_com(zmp_measured)
        return out

    def _admit_com(self, zmp_measured: np.ndarray | None) -> None:
        """5. CoM admittance: the CoM offset moved by the desired ZMP's error."""
        cfg, out = self.config, self.out
        if (
            cfg.com_admittance > 0.0
            and zmp_measured is not None
            and np.all(np.isfinite(zmp_measured))
        ):
            out.com_offset -= self.dt_s * cfg.com_admittance * (out.zmp_desired - zmp_measured)
            np.clip(out.com_offset, -cfg.com_offset_max_m, cfg.com_offset_max_m, out=out.com_offset)

    def _hold_edge(
        self, errors: list[float], desired: list[float], cop: tuple, sole: list[float]
    ) -> None:
        """``hold_edge_cop``: zero the torque errors (roll, pitch) that pull a CoP off an edge.

        Per sole axis: when the desired ZMP is beyond the shrunk sole and the measured CoP
        lies beyond the target on the same side, the ankle leaves the CoP where it is.
        """
        c, s = math.cos(sole[3]), math.sin(sole[3])
        dx, dy = desired[0] - sole[0], desired[1] - sole[1]
        px, py = cop[0] - sole[0], cop[1] - sole[1]
        local_desired = (c * dx + s * dy, -s * dx + c * dy)  # along, across the sole
        local_cop = (c * px + s * py, -s * px + c * py)
        # the roll error (index 0) moves the CoP across the sole, the pitch error along it
        for error_index, axis in ((0, 1), (1, 0)):
            half = self._inner_half[axis]
            wanted, at = local_desired[axis], local_cop[axis]
            if (wanted > half and at > half) or (wanted < -half and at < -half):
                errors[error_index] = 0.0

    def _nearest_in_sole(self, point: list[float], sole: list[float]) -> tuple[float, float]:
        """The point of the sole (x, y, z, yaw; shrunk by the margin) nearest ``point``, world."""
        c, s = math.cos(sole[3]), math.sin(sole[3])
        dx, dy = point[0] - sole[0], point[1] - sole[1]
        hx, hy = self._inner_half
        lx = min(hx, max(-hx, c * dx + s * dy))
        ly = min(hy, max(-hy, -s * dx + c * dy))
        return (sole[0] + c * lx - s * ly, sole[1] + s * lx + c * ly)
