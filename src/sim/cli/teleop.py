"""``python -m sim teleop`` and ``run --viewer``: a run shown in MuJoCo's viewer, or driven."""

import argparse
import math
import sys
from pathlib import Path

from sim import files, interrupts
from sim.errors import BadInput
from sim.planner.basis_choice import BasisChoice


def speed_of(text: str) -> float:
    """``--speed``: a positive number, or ``max`` (as fast as it goes: ``inf``)."""
    if text.strip().lower() == "max":
        return math.inf
    try:
        speed = float(text)
    except ValueError:
        speed = math.nan
    if not (speed > 0 and math.isfinite(speed)):
        raise BadInput(f"--speed must be a positive number or max, got {text!r}")
    return speed


def viewer_observers(speed: str, key_callback=None, status=None) -> list:
    """The viewer as the run's observer, once a window can be opened (else exit 2)."""
    from sim.live.viewer import ViewerObserver, check_display

    pace = speed_of(speed)
    check_display()
    return [ViewerObserver(pace, key_callback=key_callback, status=status)]


def teleop(args: argparse.Namespace) -> int:
    """Walk Talos with the keyboard; the session is recorded like a run."""
    from sim.cli.run import RunOptions, check_distinct, execute, print_summary
    from sim.live import teleop as keyboard

    if not (args.duration > 0 and math.isfinite(args.duration)):
        raise BadInput(f"--duration must be a positive number of seconds, got {args.duration:g}")
    scenario = keyboard.teleop_scenario(
        math.ceil(args.duration * 10 - 1e-9) / 10  # whole MPC samples
    )
    if args.save_scenario is not None:
        if args.save_scenario.suffix != ".toml":
            raise BadInput(f"--save-scenario writes a .toml file, got {str(args.save_scenario)!r}")
        check_distinct(
            {
                "--save-scenario": args.save_scenario,
                "--out": args.out,
                "--summary": args.summary,
                "--trajectory": args.trajectory,
            }
        )
        files.check_writable(args.save_scenario)
    keys = keyboard.Teleop(scenario)
    observers = [keys, *viewer_observers(args.speed, key_callback=keys.key, status=keys.status)]
    print(
        "teleop: " + "; ".join(f"{key}: {what}" for key, what in keyboard.HELP),
        file=sys.stderr,
    )
    options = RunOptions(
        scenario="teleop",
        basis=BasisChoice(),
        out=args.out,
        summary=args.summary,
        trajectory=args.trajectory,
        record=not args.no_record,
        seed=args.seed,
    )
    result, summary = execute(options, observers=observers, command=keys, scenario=scenario)
    print_summary(summary)
    if args.save_scenario is not None:
        text = keyboard.scenario_toml(result.scenario)
        files.write_bytes(Path(args.save_scenario), text.encode())
        print(f"  scenario: {args.save_scenario} (python -m sim run {args.save_scenario})")
    late = interrupts.pending()
    if late is not None:
        print(f"{interrupts.end_of(late())} (after the outputs were written)", file=sys.stderr)
        return 1
    # closing the window is how a session ends: exit 0 unless the robot fell or it failed
    return 1 if result.fell or result.end not in ("completed", "interrupted") else 0
