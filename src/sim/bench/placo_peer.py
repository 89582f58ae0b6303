"""placo's walk pattern generator, timed: run with a Python that has placo (not sim's).

placo pins its own Pinocchio, so it lives in a virtual environment of its own and this
file imports nothing from ``sim``: ``python -m sim bench-peers --placo-python PY`` runs

    PY placo_peer.py URDF [--steps N] [--plans N] [--repeats N]

which prints one JSON object: the time of each ``WalkPatternGenerator.plan`` call (which
builds its QP from scratch and solves it, as every ``replan`` does), at our gait (0.7 s
single support, 0.1 s double support, T = 0.1 s), walking forward 0.1 m per step (0.2 m/s
at 0.8 s per step, our forward scenario). placo plans over the whole support sequence it
is given (``planned_timesteps`` does not cut it), so the horizon is set by the number of
steps: 2 steps with the start and end double supports span 3.1 s (31 samples), the
smallest sequence that covers our 1.6 s horizon.
"""

import argparse
import json
import re
import sys
import tempfile
import time

#: placo's HumanoidRobot looks for these frames; on Talos they are the soles and the torso.
PLACO_FRAMES = (
    ("left_foot", "left_sole_link"),
    ("right_foot", "right_sole_link"),
    ("trunk", "torso_2_link"),
)


def placo_urdf(urdf_text: str) -> str:
    """Talos's URDF with placo's frame names added (fixed links) and no meshes."""
    extra = "".join(
        f'<link name="{name}"/><joint name="{name}_fixed" type="fixed"><parent link="{parent}"/>'
        f'<child link="{name}"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>'
        for name, parent in PLACO_FRAMES
    )
    text = re.sub(r"<(collision|visual)>.*?</\1>", "", urdf_text, flags=re.S)
    return text.replace("</robot>", extra + "</robot>")


def main(argv: list[str] | None = None) -> int:
    """Time placo's WPG; print the JSON on stdout."""
    import numpy as np
    import placo

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("urdf", help="Talos's URDF (talos_reduced.urdf)")
    parser.add_argument("--steps", type=int, default=2, help="steps in the planned sequence")
    parser.add_argument("--plans", type=int, default=60, help="plan calls per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--com-height-m", type=float, default=0.87)
    args = parser.parse_args(argv)
    with open(args.urdf) as f, tempfile.NamedTemporaryFile("w", suffix=".urdf") as tmp:
        tmp.write(placo_urdf(f.read()))
        tmp.flush()
        robot = placo.HumanoidRobot(tmp.name)
    p = placo.HumanoidParameters()
    p.single_support_duration = 0.7
    p.single_support_timesteps = 7  # dt = 0.1 s
    p.double_support_ratio = 0.1 / 0.7
    p.startend_double_support_ratio = 0.8 / 0.7
    p.planned_timesteps = 1000  # never the limit
    p.walk_com_height = args.com_height_m
    p.foot_length = 0.208
    p.foot_width = 0.124
    p.feet_spacing = 0.17
    p.zmp_margin = 0.02
    robot.update_kinematics()
    planner = placo.FootstepsPlannerRepetitive(p)
    planner.configure(0.1, 0.0, 0.0, args.steps)
    left = placo.flatten_on_floor(robot.get_T_world_left())
    right = placo.flatten_on_floor(robot.get_T_world_right())
    footsteps = planner.plan(placo.HumanoidRobot_Side.left, left, right)
    supports = placo.FootstepsPlanner.make_supports(
        footsteps, 0.0, True, p.has_double_support(), True
    )
    wpg = placo.WalkPatternGenerator(robot, p)
    com = np.array(robot.com_world())
    times_ms, per_repeat = [], []
    for _ in range(args.repeats):
        repeat = []
        for _ in range(args.plans):
            start = time.perf_counter()
            trajectory = wpg.plan(supports, com, 0.0)
            repeat.append((time.perf_counter() - start) * 1e3)
        times_ms += repeat
        per_repeat.append(float(np.median(repeat)))
    out = {
        "peer": "placo",
        "version": getattr(placo, "__version__", None),
        "steps": args.steps,
        "planned_s": float(trajectory.t_end),
        "dt_s": p.dt(),
        "plan_ms": {
            "median": float(np.median(times_ms)),
            "p90": float(np.percentile(times_ms, 90)),
        },
        "per_repeat_median_ms": per_repeat,
        "n_plans": len(times_ms),
    }
    json.dump(out, sys.stdout)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
