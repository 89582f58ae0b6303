"""Step timing adaptation: when and where the swing foot lands, chosen together from the DCM.

After a push the DCM ξ diverges from the stance foot u₀ as ξ(τ) = u₀ + (ξ - u₀) e^{ωτ}
(the LIPM with its CoP on the stance foot). Moving only *where* the foot lands catches it
while the foot can still reach the spot the divergence needs; landing *sooner* stops the
divergence earlier, so a shorter step catches the same push, and the step after (taken
from the new foot, sooner too) catches the rest. This follows Khadiv et al., "Walking
control based on step timing adaptation" (IEEE T-RO 2020): the landing position u and
the time τ to landing are decided together so that the DCM offset at touchdown,
b = ξ(τ) - u, stays the nominal one.

Here τ is searched over a grid (a few tens of candidates, closed form each) instead of
the paper's QP in e^{ωτ}: for each τ the foothold u*(τ) that keeps the nominal offset is
projected onto what the foot can do (its kinematic hull around the stance foot, whose
inner bound keeps it from crossing the stance foot, and the distance the swing can still
travel at ``swing_speed_m_s``), and the τ whose unreachable part of u*(τ) is smallest,
plus a cost on moving τ off the plan, wins.

Only the DCM error beyond the step adjustment's dead band drives it, so an unpushed walk,
whose error stays within the band, keeps its timing and footholds exactly.
"""

from dataclasses import dataclass

import numpy as np

from sim.planner.constraints import FootHull
from sim.planner.steps import LEFT


@dataclass(frozen=True)
class TimingLimits:
    """What the swing may do when its timing is adapted.

    Attributes:
        min_single_support_s: shortest single support, lift-off to touchdown [s].
        max_single_support_s: longest single support [s].
        min_remaining_s: shortest time left to touchdown when the landing is moved [s]
            (the swing's still time before touchdown plus some travel).
        swing_speed_m_s: mean horizontal speed the swing foot may travel at to its new
            foothold over the time left, minus its still time before touchdown [m/s].
        swing_forward_speed_m_s: the same along the stance foot, where the leg swings
            freely (0: ``swing_speed_m_s``); ``swing_speed_m_s`` is across it [m/s].
        timing_cost_m_s: what moving the landing by 1 s costs, as an unreachable DCM
            offset [m/s]: 0.2 puts 0.1 s of timing change on a par with 2 cm of DCM
            offset the step cannot catch.
        grid_s: resolution of the landing times tried [s].
        latest_delay_phase: a landing may be moved later only up to this phase of the
            single support (0.5: the apex). Past it the foot is descending: slowed down
            there, it skims the ground while it travels to the new foothold, touches
            down short of it and is dragged on (with the stance foot: a mid-swing
            backward push of 0.3 m/s fell so).
    """

    min_single_support_s: float = 0.45
    max_single_support_s: float = 0.8
    min_remaining_s: float = 0.15
    swing_speed_m_s: float = 0.5
    swing_forward_speed_m_s: float = 0.0
    timing_cost_m_s: float = 0.2
    grid_s: float = 0.01
    latest_delay_phase: float = 0.5


@dataclass(frozen=True)
class StepDecision:
    """The landing chosen for the swing foot.

    Attributes:
        remaining_s: time from now to touchdown [s].
        target_xy: (2,) where it lands, world frame [m].
        unreachable_m: the part of the ideal foothold the foot could not reach [m].
    """

    remaining_s: float
    target_xy: np.ndarray
    unreachable_m: float


def project_foothold(
    target_xy: np.ndarray,
    stance: np.ndarray,
    side: int,
    hull: FootHull,
    yaw_rad: float,
    swing_xy: np.ndarray,
    reach_m: np.ndarray,
) -> np.ndarray:
    """(n, 2) targets moved into the hull of ``stance`` (x, y, yaw) and the swing's reach.

    Both are boxes in the stance foot's frame (the hull's, and ±reach per axis around the
    swing foot), so per axis the target is clipped to the reach, then to the hull: the
    nearest point of their intersection when there is one, else the hull's point nearest
    the reach (the hull last: never crossing).

    Args:
        target_xy: (n, 2) ideal footholds [m].
        stance: (3,) the stance foothold.
        side: the landing foot's side (``LEFT`` or ``RIGHT``).
        hull: the kinematic hull.
        yaw_rad: the landing foot's yaw (widens the hull's inner bound when turned).
        swing_xy: (2,) where the swing foot is now [m].
        reach_m: (n,) or (n, 2) how far it can still travel, along and across the stance
            foot [m].
    """
    lo, hi = hull.bounds(side, closing=False)
    inner = float(hull.inner_width_m(yaw_rad - stance[2]))
    if side == LEFT:
        lo = np.array([lo[0], max(lo[1], inner)])
    else:
        hi = np.array([hi[0], min(hi[1], -inner)])
    c, s = np.cos(stance[2]), np.sin(stance[2])
    rotation = np.array([[c, -s], [s, c]])
    reach = np.asarray(reach_m, dtype=float)
    if reach.ndim == 1:
        reach = reach[:, None]
    local = (np.asarray(target_xy, dtype=float) - stance[:2]) @ rotation
    swing = (np.asarray(swing_xy, dtype=float) - stance[:2]) @ rotation
    local = np.clip(np.clip(local, swing - reach, swing + reach), lo, hi)
    return stance[:2] + local @ rotation.T


def decide_landing(
    limits: TimingLimits,
    omega: float,
    gain: float,
    excess_m: np.ndarray,
    xi_ref: np.ndarray,
    stance: np.ndarray,
    planned: np.ndarray,
    side: int,
    hull: FootHull,
    swing_xy: np.ndarray,
    flat_s: float,
    remaining_s: float,
    elapsed_s: float,
) -> StepDecision:
    """The time to touchdown and the foothold that best keep the nominal DCM offset.

    Args:
        limits: the swing's limits and the cost of moving the landing.
        omega: the LIPM's natural frequency [1/s].
        gain: the step adjustment's gain on the excess (``step_dcm_gain``).
        excess_m: (2,) DCM error beyond the dead band (what the step must catch) [m].
        xi_ref: (2,) the reference DCM now [m].
        stance: (3,) x, y, yaw of the stance foothold.
        planned: (3,) the swing foot's planned foothold (its nominal landing).
        side: the swing foot's side.
        hull: the kinematic hull of the footholds.
        swing_xy: (2,) the swing foot's reference position now [m].
        flat_s: the swing's still time before touchdown [s].
        remaining_s: time to the planned touchdown [s].
        elapsed_s: time since lift-off [s].
    """
    nominal = remaining_s
    lower = max(limits.min_remaining_s, limits.min_single_support_s - elapsed_s)
    upper = max(nominal, limits.max_single_support_s - elapsed_s)
    if elapsed_s > limits.latest_delay_phase * (elapsed_s + remaining_s):
        upper = nominal  # descending: not later
    lower = min(lower, nominal)
    taus = np.arange(lower, upper + 0.5 * limits.grid_s, limits.grid_s)
    taus = np.union1d(taus, [nominal])
    growth = np.exp(omega * (taus - nominal))[:, None]
    # the plan's foothold moves with the reference DCM's own divergence from the stance
    # foot, ξ_ref(τ) - ξ_ref(τ_nominal), and the adjustment's gain times the excess grows
    # (or shrinks) with the time to touchdown: at the planned timing the foothold is the
    # location-only adjustment's
    nominal_shift = (xi_ref - stance[:2]) * np.exp(omega * nominal) * (growth - 1.0)
    ideal = planned[:2] + nominal_shift + gain * excess_m * growth
    along = limits.swing_forward_speed_m_s or limits.swing_speed_m_s
    speeds = np.array([along, limits.swing_speed_m_s])
    reach = np.maximum(0.0, taus - flat_s)[:, None] * speeds
    reachable = project_foothold(ideal, stance, side, hull, planned[2], swing_xy, reach)
    unreachable = np.linalg.norm(ideal - reachable, axis=1)
    # what this step cannot catch goes on diverging until the next step catches it, the
    # sooner the sooner this one lands: weighed by its growth over τ (an inward push,
    # which the hull's inner bound blocks, is answered by landing at once)
    missed = unreachable * np.exp(omega * (taus - nominal))
    cost = missed**2 + (limits.timing_cost_m_s * (taus - nominal)) ** 2
    best = int(np.argmin(cost))
    return StepDecision(float(taus[best]), reachable[best], float(unreachable[best]))
