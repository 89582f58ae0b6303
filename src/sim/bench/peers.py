"""``python -m sim bench-peers``: our MPC cycle beside qpmpc's and placo's, same machine.

- **ours**: the whole cycle (yaw QP, then position QP over both axes and the free
  footholds; build + solve) of the LIPM ``forward`` run at N_p = 16, pulse basis.
- **qpmpc** (``pip install -e ".[peers]"``, in the same process): the single-axis walking
  QP of each of those cycles in qpmpc's form. State x = (c, ċ, c̈) along x, input the jerk,
  the CoP ``c - h/g c̈`` inside the support box at every sample (the boxes our plan stood
  on, footholds fixed), cost ``||x_k - x_ref,k||² + w_u ||u||²`` with x_ref = (centre,
  command, 0). It is smaller than ours (one axis, no free footholds, no yaw QP). Two rows:
  ``solve_mpc`` as qpmpc's examples call it (it condenses the QP at every call), and the
  QP condensed once with only its vectors updated per cycle (``MPCQP.update_*``), both
  solved by qpsolvers' ``proxqp`` (the one solver qpmpc's examples use).
- **placo** (``--placo-python PY``, a Python with placo: placo pins its own Pinocchio, so
  it runs as a separate process, ``sim/bench/placo_peer.py``): its walk pattern
  generator's ``plan`` over a 2-step sequence (3.1 s), which builds and solves its QP from
  scratch at every call.

The repeats interleave ours and qpmpc's; the medians pool every solve. Prints a markdown
table; ``--json`` writes the rows.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from sim import scenario as scenarios
from sim.maths import GRAVITY_M_S2
from sim.planner.basis_choice import BasisChoice
from sim.planner.constraints import SupportPolygon
from sim.runs.lipm import simulate_lipm

SCENARIO = "forward"
HORIZON = 16
INPUT_WEIGHT = 1e-6  # qpmpc needs a positive input weight; the jerks' small cost


def our_run():
    """One LIPM run of the forward scenario at N_p = 16, pulse; (result, cycle ms per solve)."""
    scenario = scenarios.load(SCENARIO).with_horizon(HORIZON)
    result = simulate_lipm(scenario, BasisChoice("pulse").build(HORIZON), "pulse")
    return result, [p.stats.cycle_ms for p in result.plans]


def single_axis_problems(result):
    """Per solve of a run: (x_init (3,), CoP box centres (N_p,), command v_x (N_p,))."""
    scenario, schedule = result.scenario, result.schedule
    period = scenario.config.period_s
    out = []
    for plan in result.plans:
        layout = schedule.layout(plan.k)
        centres = layout.weights @ plan.footholds[layout.footholds, 0]
        # held over the horizon, as the walker holds it
        command = np.full(HORIZON, scenario.velocity_at(plan.k * period)[0])
        out.append((plan.start_com[:, 0].copy(), centres, command))
    return out


class QpmpcPeer:
    """The single-axis walking QP in qpmpc's form (see the module docstring)."""

    def __init__(self, period_s: float, com_height_m: float):
        from qpmpc import MPCProblem  # optional: the [peers] extra

        t = period_s
        a = np.array([[1.0, t, t * t / 2], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
        b = np.array([[t**3 / 6], [t * t / 2], [t]])
        zeta = com_height_m / GRAVITY_M_S2
        self._c = np.array([[1.0, 0.0, -zeta], [-1.0, 0.0, zeta]])  # ±CoP <= e
        self._half = SupportPolygon().half_extents_m[0]
        self.problem = MPCProblem(
            transition_state_matrix=a,
            transition_input_matrix=b,
            ineq_state_matrix=self._c,
            ineq_input_matrix=None,
            ineq_vector=[np.ones(2)] * HORIZON,
            nb_timesteps=HORIZON,
            terminal_cost_weight=None,
            stage_state_cost_weight=1.0,
            stage_input_cost_weight=INPUT_WEIGHT,
            initial_state=np.zeros(3),
            target_states=np.zeros(3 * HORIZON),
        )
        self._qp = None

    def _set(self, x_init, centres, command) -> None:
        problem = self.problem
        problem.update_initial_state(x_init)
        # stage k constrains x_k, k = 0 .. N_p - 1; x_0 is given: left unconstrained
        e = [np.array([1e3, 1e3])]
        e += [np.array([c + self._half, self._half - c]) for c in centres[: HORIZON - 1]]
        problem.ineq_vector = e
        target = np.zeros((HORIZON, 3))
        target[:, 0], target[:, 1] = centres, command
        problem.update_target_states(target.ravel())

    def solve_mpc(self, x_init, centres, command) -> tuple[float, bool]:
        """Time ``qpmpc.solve_mpc`` (it condenses at every call): (ms, solved)."""
        from qpmpc import solve_mpc

        start = time.perf_counter()
        self._set(x_init, centres, command)
        plan = solve_mpc(self.problem, solver="proxqp")
        return (time.perf_counter() - start) * 1e3, plan.is_empty is False

    def solve_updated(self, x_init, centres, command) -> tuple[float, bool]:
        """The QP condensed once, its vectors updated (``MPCQP.update_*``): (ms, solved)."""
        from qpmpc import MPCQP
        from qpsolvers import solve_problem

        start = time.perf_counter()
        self._set(x_init, centres, command)
        if self._qp is None:
            self._qp = MPCQP(self.problem)
        else:
            self._qp.update_cost_vector(self.problem)
            self._qp.update_constraint_vector(self.problem)
        solution = solve_problem(self._qp.problem, solver="proxqp")
        return (time.perf_counter() - start) * 1e3, solution.found is True


def placo_row(python: str, repeats: int) -> dict:
    """Run ``placo_peer.py`` with ``python``; its JSON, or a row saying why it is missing."""
    from sim.robot.model import urdf_path

    script = Path(__file__).with_name("placo_peer.py")
    try:
        out = subprocess.run(
            [python, str(script), str(urdf_path()), "--repeats", str(repeats)],
            capture_output=True,
            text=True,
            timeout=600,
            check=True,
        )
        return json.loads(out.stdout.strip().splitlines()[-1])
    except (OSError, subprocess.SubprocessError, ValueError, IndexError) as error:
        return {"peer": "placo", "skipped": f"{type(error).__name__}: {error}"}


def _stats(values) -> dict:
    return {"median": float(np.median(values)), "p90": float(np.percentile(values, 90))}


def measure(repeats: int, placo_python: str | None) -> list[dict]:
    """The rows: ours, qpmpc's two (if installed), placo's (if given)."""
    try:
        import qpmpc  # noqa: F401
    except ImportError:
        qpmpc_missing = 'qpmpc is not installed here (pip install -e ".[peers]")'
    else:
        qpmpc_missing = None
    ours, by_call, updated, solved = [], [], [], []
    for _ in range(repeats):
        result, cycle_ms = our_run()
        ours += cycle_ms
        if qpmpc_missing:
            continue
        config = result.scenario.config
        peer = QpmpcPeer(config.period_s, config.com_height_m)
        for problem in single_axis_problems(result):
            ms, ok = peer.solve_mpc(*problem)
            by_call.append(ms)
            solved.append(ok)
            ms, ok = peer.solve_updated(*problem)
            updated.append(ms)
            solved.append(ok)
    rows = [
        {
            "peer": "ours",
            "problem": "x and y jerks + free footholds, then the yaw QP (N_p = 16, pulse)",
            "cycle_ms": _stats(ours),
            "solves": len(ours),
        }
    ]
    if qpmpc_missing:
        rows.append({"peer": "qpmpc", "skipped": qpmpc_missing})
    else:
        problem = "x jerks only, footholds fixed (N_p = 16)"
        rows.append(
            {
                "peer": "qpmpc solve_mpc",
                "problem": problem,
                "cycle_ms": _stats(by_call),
                "solves": len(by_call),
                "solved_pct": 100.0 * float(np.mean(solved)),
            }
        )
        rows.append(
            {
                "peer": "qpmpc MPCQP updated",
                "problem": problem,
                "cycle_ms": _stats(updated),
                "solves": len(updated),
            }
        )
    if placo_python:
        row = placo_row(placo_python, repeats)
        if "plan_ms" in row:
            row["cycle_ms"] = row.pop("plan_ms")
            row["problem"] = (
                f"x and y jerks, footholds fixed, {row['planned_s']:.1f} s ({row['steps']} steps)"
            )
        rows.append(row)
    else:
        rows.append({"peer": "placo", "skipped": "no --placo-python given"})
    for row in rows:
        if "cycle_ms" in row:
            row["ratio_to_ours"] = row["cycle_ms"]["median"] / rows[0]["cycle_ms"]["median"]
    return rows


def markdown(rows: list[dict]) -> str:
    """The rows as a markdown table."""
    lines = [
        "| peer | problem | cycle median [ms] | p90 [ms] | × ours |",
        "|---|---|---|---|---|",
    ]
    for row in rows:
        if "cycle_ms" in row:
            c = row["cycle_ms"]
            lines.append(
                f"| {row['peer']} | {row['problem']} | {c['median']:.3f} | {c['p90']:.3f} "
                f"| {row['ratio_to_ours']:.1f} |"
            )
        else:
            lines.append(f"| {row['peer']} | skipped: {row['skipped']} | | | |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m sim bench-peers``."""
    parser = argparse.ArgumentParser(prog="python -m sim bench-peers", description=__doc__)
    parser.add_argument("--repeats", type=int, default=5, help="LIPM runs (60 solves each)")
    parser.add_argument("--placo-python", default=None, help="a Python that has placo")
    parser.add_argument("--json", type=Path, default=None, help="write the rows here")
    args = parser.parse_args(argv)
    rows = measure(args.repeats, args.placo_python)
    print(markdown(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
