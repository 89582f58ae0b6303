"""What the pattern generator is parametrised by.

The weights of eq. (7) and (9) of the paper (docs/model.md), the horizon, the gait, the
constraints and the solver; the defaults are the paper's where it gives them.
"""

from dataclasses import dataclass, field

from sim.planner.constraints import FootHull, SupportPolygon
from sim.planner.qp import SolverSettings
from sim.planner.steps import GaitTiming

#: Horizons a run accepts [samples]. Below one step (0.8 s) the plan cannot see the next
#: foothold land; 128 (12.8 s) is the longest the bench measures (docs/benchmarks.md).
MIN_HORIZON, MAX_HORIZON = 8, 128


@dataclass(frozen=True)
class MpcWeights:
    """Weights of eq. (7) and eq. (9).

    Eq. (7)'s three terms plus one on the horizon-mean velocity; with a terminal DCM
    constraint (GeneratorConfig.terminal_dcm) that term cannot be met by a CoM running
    away at the horizon's end. The CoP weight is high because a real robot needs its
    planned ZMP away from the sole edges. Why these values, and what others gave:
    docs/departures.md and docs/benchmarks.md.

    Attributes:
        velocity: α, CoM velocity tracking, sample by sample [1/(m/s)²].
        mean_velocity: weight on the error of the CoM velocity averaged over the horizon,
            per sample [1/(m/s)²]. The sample-by-sample term alone makes the optimum walk
            too slowly when the gait needs a large sway (sidewalking): the sway costs it
            more than the lost mean speed.
        mean_velocity_window_s: the mean is taken over the horizon's first
            min(N_p, window / T) samples [s]. 1.6 s: one gait cycle (two steps), over
            which the sway averages out, and the paper's whole horizon. A mean over a
            longer horizon reaches past the run's last step, where the CoM must stop, and
            the optimum walks faster before it to keep the mean.
        cop: β, CoP centring on the footholds [1/m²].
        cop_at_rest: β when the command is zero over the horizon, so the robot comes to
            rest with its CoM between the feet.
        jerk: γ, CoM jerk [1/(m/s³)²].
        yaw_rate: α of eq. (9) [1/(rad/s)²].
        yaw_jerk: jerk regularisation of eq. (9) [1/(rad/s³)²].
    """

    velocity: float = 2.0
    mean_velocity: float = 10.0
    mean_velocity_window_s: float = 1.6
    cop: float = 10.0
    cop_at_rest: float = 100.0
    jerk: float = 1e-5
    yaw_rate: float = 1.0
    yaw_jerk: float = 1e-4


@dataclass(frozen=True)
class GeneratorConfig:
    """Everything the pattern generator is parametrised by (defaults: the paper's).

    Attributes:
        com_height_m: LIPM height h [m].
        period_s: sampling period T [s].
        horizon: N_p.
        timing: step durations.
        polygon: CoP region around a foot.
        hull: kinematic hull of the footholds.
        weights: cost weights.
        solver: proxsuite settings.
        terminal_dcm: hold the DCM at the horizon's end in the last support region.
        cop_samples: the CoP rows (eq. 10) hold over the first min(N_p, cop_samples)
            samples; past them the CoP is shaped by the cost alone. 16 (1.6 s, the
            paper's whole horizon) changes nothing at N_p <= 16. Over a longer horizon a
            basis with few functions cannot meet the CoP box at every sample, and the far
            samples are re-planned many times before they are executed (what else was
            tried: docs/benchmarks.md, "Longer horizons").
        cost_orthonormal: solve for coefficients in which the cost's coefficient block is
            the identity (the same plan; far fewer solver iterations on long horizons,
            see ``condensed.orthonormalising``). False: Φ's own coefficients.
    """

    com_height_m: float = 0.877
    period_s: float = 0.1
    horizon: int = 16
    timing: GaitTiming = field(default_factory=GaitTiming)
    polygon: SupportPolygon = field(default_factory=SupportPolygon)
    hull: FootHull = field(default_factory=FootHull)
    weights: MpcWeights = field(default_factory=MpcWeights)
    solver: SolverSettings = field(default_factory=SolverSettings)
    terminal_dcm: bool = True
    cop_samples: int = 16
    cost_orthonormal: bool = True


def mean_window_samples(config: GeneratorConfig) -> int:
    """Samples of the horizon the mean-velocity term averages over (at least 1)."""
    window = round(config.weights.mean_velocity_window_s / config.period_s)
    return max(1, min(config.horizon, window))
