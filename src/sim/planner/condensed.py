"""The pieces of the condensed position QP that the generator builds once per layout.

A :class:`HorizonQp` is the position QP at one layout of the horizon with everything
but the state's share precomputed; the coefficient Hessian and its cost-orthonormal
change of variables are built here; :func:`followed_command` is the command the
generator follows over a horizon that reaches past the schedule's last landing.
"""

from dataclasses import dataclass

import numpy as np

from sim.planner.active_set import ActiveSetQp
from sim.planner.config import MpcWeights
from sim.planner.constraints import RotatedRows
from sim.planner.orientation import YawLimits
from sim.planner.steps import HorizonLayout


@dataclass
class HorizonQp:
    """The position QP at one layout, condensed: everything but the state's share.

    ``affine[β] @ known`` gives [g; the rows' offsets] except the command's share of g,
    with known = [com.ravel(), fixed footholds xy (row-major)]: a small map, as the
    command's share is the same at every layout (``PatternGenerator._command_gradient``).

    Index arrays into ``footholds.ravel()`` ((n_footholds, 3) x, y, yaw) read and write
    the footholds with one call each.
    """

    layout: HorizonLayout
    n_variables: int  # n_x + n_y + 2 free footholds
    hessian: dict[float, np.ndarray]  # per CoP weight β
    active_sets: dict[float, ActiveSetQp]  # per β solved with the guess: H and H⁻¹, made once
    affine: dict[float, np.ndarray]  # [K; offset map] per β
    known: np.ndarray
    rows: RotatedRows  # CoP rows, then two foot rows per free foothold
    no_active: np.ndarray  # the active-set guess with no row active (the first solve's)
    # what each row holds, ascending (``PatternGenerator._row_ids``): a CoP row its absolute
    # sample, a foot row its foothold and axis; the next solve's guess is matched on it
    row_ids: np.ndarray
    row_key: bytes  # row_ids.tobytes(): equal keys, the same rows
    n_cop_rows: int
    yaw_limits: YawLimits
    land: np.ndarray  # per involved foothold, its landing sample clipped at 0
    free: np.ndarray  # foothold indices of the free footholds
    fixed_xy: np.ndarray  # index of the fixed involved footholds' x, y (row-major)
    free_xy: np.ndarray  # index of the free footholds' x's, then their y's (as in z)
    involved_yaw: np.ndarray  # index of the involved footholds' yaws
    # the first horizon sample after the last landing. The command is held over the
    # horizon (a joystick's), but the schedule stands from there; followed there, the
    # horizon-mean velocity term would ask for the lost speed earlier and hurry the last
    # step before a stop
    stand_from: int


def followed_command(velocity_ref: np.ndarray, stand_from: int) -> np.ndarray:
    """The command the generator follows: ``velocity_ref``, zero from sample ``stand_from``.

    ``stand_from`` is ``SupportSchedule.first_standing_sample(k)``. A copy only when a
    non-zero command is cut.
    """
    if stand_from < len(velocity_ref) and np.count_nonzero(velocity_ref[stand_from:]):
        velocity_ref = velocity_ref.copy()
        velocity_ref[stand_from:] = 0.0
    return velocity_ref


def coefficient_hessian(phi, p_v, p_z, p_mean, n_mean: int, w: MpcWeights, beta: float):
    """Eq. (8)'s coefficient block of one axis, Φᵀ M Φ, at CoP weight β.

    Eq. (7)'s velocity, jerk and CoP terms plus the horizon-mean velocity term; P_v, P_z
    map the jerks to the sampled velocities and CoPs, ``p_mean`` to the mean velocity.
    """
    pv_phi, pz_phi, mean_phi = p_v @ phi, p_z @ phi, p_mean @ phi
    return (
        w.velocity * pv_phi.T @ pv_phi
        + w.mean_velocity * n_mean * np.outer(mean_phi, mean_phi)
        + w.jerk * phi.T @ phi
        + beta * pz_phi.T @ pz_phi
    )


def orthonormalising(h_cc: np.ndarray) -> np.ndarray:
    """T such that Tᵀ H_cc T = I: Φ T has an identity coefficient Hessian.

    ``H_cc = L Lᵀ`` (eq. 8's coefficient block at the walking CoP weight), T = L⁻ᵀ: the
    QP in d = T⁻¹ c plans the same jerks U = Φ c = (Φ T) d. The condensed LIPM makes
    H_cc badly conditioned, more so the longer the horizon, and proxsuite's iterations
    grow with it; in these coordinates they stay few at any horizon, with the same plans.
    """
    return np.linalg.inv(np.linalg.cholesky(h_cc)).T
