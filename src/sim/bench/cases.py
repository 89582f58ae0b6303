"""What the benchmark runs: one :class:`Case` per table row (a scenario and a basis).

Tables 1-4 follow the paper's section 6 (docs/model.md) at N_p = 16, T = 0.1 s, on the LIPM (the
paper's simulation) or on the full robot (Talos in MuJoCo); the scaling table is LIPM
only. The scaling table runs
forward walking with the basis on both the x and y jerks at N_p = 16 ... 128, keeping

- Laguerre at N = 10 functions whatever the horizon, its pole a = 0.3 at N_p = 16 (the
  paper's) and 0.5 beyond. The CoP rows hold over the first 16 samples at any N_p
  (``GeneratorConfig.cop_samples``), so the functions must resolve those samples, not
  stretch over the horizon: a pole whose time scale 1 / (1 - a) is a fixed fraction of
  the horizon leaves most solves infeasible, and too small a pole some;
- Haar at 13/16 of N_p coefficients per axis (13 at N_p = 16, the paper's blocking):
  the same time resolution as the paper's. A fixed 13 coefficients over a long horizon
  would hold the jerk constant over long blocks and the loop would fail, so Haar's size
  grows with the horizon here.
"""

from dataclasses import dataclass

from sim.planner.basis_choice import BasisChoice

BASES = ("pulse", "haar", "laguerre")
HORIZONS = (16, 32, 64, 128)
QUICK_HORIZONS = (16, 32)
YAW_HAAR_KEEP = 14  # Table 4: Haar on the yaw jerk keeps 14 of 16

#: table id -> (scenario, channels that get the basis, title)
TABLES: dict[str, tuple[str, tuple[str, ...], str]] = {
    "1": ("forward", ("x",), "Walking forward, basis on the x jerk"),
    "2": ("forward", ("x", "y"), "Walking forward, basis on the x and y jerks"),
    "3": ("sidewalk", ("x",), "Sidewalking, basis on the x jerk"),
    "4": ("turn", ("x", "yaw"), "Turning, basis on the x jerk and (orientation QP) the yaw jerk"),
}


@dataclass(frozen=True)
class Case:
    """One closed-loop configuration.

    Attributes:
        table: ``"1"`` ... ``"4"`` or ``"scaling"``.
        scenario: scenario name.
        family: ``pulse``, ``haar`` or ``laguerre``.
        axes: input channels that get the basis (the others stay pulse).
        horizon: N_p.
        laguerre_pole: a.
        laguerre_functions: N.
        haar_keep: Haar coefficients kept on the x and y channels.
        model: ``lipm`` (the LIPM itself) or ``full`` (Talos in MuJoCo).
        duration_s: shorten the scenario to this [s] (None: its own duration).
    """

    table: str
    scenario: str
    family: str
    axes: tuple[str, ...]
    horizon: int = 16
    laguerre_pole: float = 0.3
    laguerre_functions: int = 10
    haar_keep: int = 13
    model: str = "lipm"
    duration_s: float | None = None

    @property
    def label(self) -> str:
        """Progress-line name, e.g. ``table 2 forward haar``."""
        if self.table == "scaling":
            return f"scaling N_p={self.horizon} {self.family}"
        return f"table {self.table} {self.scenario} {self.family}"

    @property
    def orientation(self) -> bool:
        """The yaw jerk has the basis: the orientation controller gets its own row."""
        return "yaw" in self.axes

    def choice(self) -> BasisChoice:
        """The basis choice this case runs with."""
        keep = (("x", self.haar_keep), ("y", self.haar_keep), ("yaw", YAW_HAAR_KEEP))
        return BasisChoice(
            self.family, self.axes, self.laguerre_pole, self.laguerre_functions, keep
        )


def table_cases(
    model: str = "lipm", tables: tuple[str, ...] | None = None, duration_s: float | None = None
) -> list[Case]:
    """Tables 1-4 (or ``tables``), the bases alternating within each table.

    Args:
        model: ``lipm`` or ``full``.
        tables: table ids to run (None: all four).
        duration_s: shorten every scenario to this [s] (None: the scenarios' own).
    """
    return [
        Case(table, scenario, family, axes, model=model, duration_s=duration_s)
        for table, (scenario, axes, _) in TABLES.items()
        if tables is None or table in tables
        for family in BASES
    ]


def scaling_cases(horizons: tuple[int, ...] = HORIZONS) -> list[Case]:
    """Forward walking, basis on x and y, at each horizon (see the module docstring)."""
    cases = []
    for n in horizons:
        for family in BASES:
            cases.append(
                Case(
                    "scaling",
                    "forward",
                    family,
                    ("x", "y"),
                    horizon=n,
                    laguerre_pole=0.3 if n <= 16 else 0.5,
                    haar_keep=13 * n // 16,
                )
            )
    return cases
