"""Command line: ``python -m sim run|teleop|bench|replay|robustness|sweep|figure|bench-*``.

Exit codes: 0 completed; 1 the robot fell, the run was interrupted (Ctrl-C) or
terminated (SIGTERM), or it failed; 2 bad input (one line on stderr, no traceback).
"""

import argparse
import sys
from pathlib import Path

from sim import interrupts
from sim.errors import BadInput, exit_code
from sim.planner.basis_choice import AXES, FAMILIES, BasisChoice, load_user_matrix
from sim.planner.config import MAX_HORIZON, MIN_HORIZON


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m sim",
        description="Humanoid walking with a basis-function linear MPC.",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = commands.add_parser("run", help="run a scenario headless and write its outputs")
    run.add_argument(
        "scenario",
        help="a shipped scenario (forward, sidewalk, turn, push, stand, stop_and_go, "
        "terrain_step_up, terrain_step_down, terrain_slope_up, terrain_slope_down, "
        "terrain_soft) or a .toml path",
    )
    run.add_argument(
        "--basis",
        default="pulse",
        help=f"{' | '.join(FAMILIES)}, or a .npy/.txt/.csv file holding your own N_c x n matrix Φ",
    )
    run.add_argument(
        "--basis-axes",
        default="x,yaw",
        help=f"comma-separated input channels that get the basis, of {','.join(AXES)} "
        "(default x,yaw; the others stay pulse)",
    )
    run.add_argument(
        "--horizon",
        type=int,
        default=None,
        help=f"MPC horizon N_p in samples of T = 0.1 s, {MIN_HORIZON}..{MAX_HORIZON} (default "
        "the scenario's, 16; the CoP constraints cover its first 1.6 s)",
    )
    run.add_argument("--laguerre-a", type=float, default=0.3, help="Laguerre pole a in [0, 1)")
    run.add_argument("--laguerre-n", type=int, default=10, help="number of Laguerre functions N")
    run.add_argument(
        "--haar-keep",
        type=int,
        default=None,
        help="Haar coefficients kept on every basis channel (default 13 on x/y, 14 on yaw)",
    )
    run.add_argument(
        "--model",
        default=None,
        help="full (Talos in MuJoCo, the default) or lipm (the LIPM itself, as in the paper)",
    )
    run.add_argument("--no-stabiliser", action="store_true", help="full model: no balance feedback")
    _output_arguments(
        run, "rerun recording (default ./recordings/<scenario>-<basis>.rrd; -lipm.rrd on the LIPM)"
    )
    run.add_argument(
        "--spawn",
        action="store_true",
        help="stream the run live to a new rerun viewer (on 127.0.0.1; needs a display)",
    )
    run.add_argument(
        "--connect",
        nargs="?",
        const="127.0.0.1:9876",
        default=None,
        metavar="ADDRESS",
        help="stream the run live to a running rerun viewer or server: PORT, HOST:PORT or "
        "rerun+http://HOST:PORT/proxy (default 127.0.0.1:9876)",
    )
    run.add_argument(
        "--live-batch-ms",
        type=float,
        default=20.0,
        help="simulated time between two batches of the live stream [ms] (default 20)",
    )
    _viewer_arguments(run)

    teleop = commands.add_parser(
        "teleop", help="walk Talos with the keyboard in MuJoCo's viewer (a display is needed)"
    )
    teleop.add_argument(
        "--duration", type=float, default=60.0, help="the session's length [s] (default 60)"
    )
    teleop.add_argument(
        "--save-scenario",
        type=Path,
        default=None,
        help="write the session as a scenario file (.toml) that re-runs it bit for bit",
    )
    _output_arguments(teleop, "rerun recording (default recordings/teleop-pulse.rrd)")
    _viewer_arguments(teleop, always=True)

    bench = commands.add_parser(
        "bench", help="the paper's Tables 1-4 and the horizon scaling, measured here"
    )
    bench.add_argument("--model", default="lipm", help="lipm or full")
    bench.add_argument("--json", type=Path, default=None, help="write the rows as JSON")
    bench.add_argument("--markdown", type=Path, default=None, help="write the tables as markdown")
    bench.add_argument(
        "--quick", action="store_true", help="a few repeats only (checks the structure)"
    )
    bench.add_argument(
        "--workers",
        type=int,
        default=None,
        help="--model full: runs at a time as Ray sweep tasks (default: the CPUs Ray has; "
        "1: one after the other here, without Ray)",
    )
    bench.add_argument(
        "--address", default=None, help="--model full: a running Ray cluster's address"
    )

    replay = commands.add_parser(
        "replay", help="open a recording (or summarise it without a display)"
    )
    replay.add_argument("file", type=Path, help="a .rrd file")

    for name, text in _DELEGATED.items():
        delegated = commands.add_parser(name, help=text[1], add_help=False)
        delegated.add_argument("arguments", nargs=argparse.REMAINDER, help="its own options")
    return parser


def _output_arguments(parser: argparse.ArgumentParser, out_help: str) -> None:
    """What a walk writes (recording, summary, trajectory) and its noise seed: run, teleop."""
    parser.add_argument("--out", type=Path, default=None, help=out_help)
    parser.add_argument("--no-record", action="store_true", help="write no rerun recording")
    parser.add_argument("--summary", type=Path, default=None, help="write the summary JSON here")
    parser.add_argument(
        "--trajectory", type=Path, default=None, help="write the trajectory NPZ here"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed")


def _viewer_arguments(parser: argparse.ArgumentParser, always: bool = False) -> None:
    if not always:
        parser.add_argument(
            "--viewer",
            action="store_true",
            help="show the run in MuJoCo's viewer as it is computed (a display is needed)",
        )
    parser.add_argument(
        "--speed",
        default="1",
        help="viewer: simulated seconds per wall-clock second, e.g. 0.25 (slow motion), 1 "
        "(real time, the default) or max (as fast as it goes)",
    )


#: Commands whose options their own module parses: command -> (module, help).
_DELEGATED = {
    "robustness": ("sim.bench.robustness", "largest pushes survived, model errors walked"),
    "sweep": ("sim.sweep.cli", 'many runs as Ray tasks, resumable (pip install -e ".[sweep]")'),
    "figure": ("sim.recording.figure", "the README's picture of a run (PNG)"),
    "bench-ik": ("sim.bench.ik", "time the whole-body IK alone"),
    "bench-ik-backends": ("sim.bench.ik_backends", "the IK's Python and C++ ticks side by side"),
    "bench-physics": ("sim.bench.physics", "time one MuJoCo control tick alone"),
    "bench-tick": ("sim.bench.tick", "time each stage of the 1 kHz tick of a walk"),
    "bench-peers": ("sim.bench.peers", "our MPC cycle beside qpmpc's and placo's"),
    "bench-accuracy": ("sim.bench.accuracy", "the bases compared at equal accuracy"),
}


def _delegate(args: argparse.Namespace) -> int:
    import importlib

    module = importlib.import_module(_DELEGATED[args.command][0])
    status = module.main(args.arguments)
    return 0 if status is None else int(status)


def _basis_choice(args: argparse.Namespace) -> BasisChoice:
    axes = tuple(a.strip() for a in args.basis_axes.split(",") if a.strip())
    unknown = set(axes) - set(AXES)
    if unknown or not axes:
        raise BadInput(
            f"--basis-axes: unknown channel(s) {sorted(unknown)}; choose from {','.join(AXES)}"
        )
    keep = BasisChoice().haar_keep
    if args.haar_keep is not None:
        keep = tuple((axis, args.haar_keep) for axis in AXES)
    if args.basis in FAMILIES:
        return BasisChoice(args.basis, axes, args.laguerre_a, args.laguerre_n, keep)
    path = Path(args.basis)
    if path.suffix in (".npy", ".txt", ".csv") and path.is_file():
        return BasisChoice("user", axes, user_matrix=load_user_matrix(str(path)))
    raise BadInput(
        f"--basis {args.basis!r}: choose from {', '.join(FAMILIES)} or give an existing "
        ".npy/.txt/.csv file with your own matrix"
    )


def _run(args: argparse.Namespace) -> int:
    from sim.cli.run import RunOptions, execute, print_summary
    from sim.cli.teleop import viewer_observers

    live = _live_url(args)
    options = RunOptions(
        scenario=args.scenario,
        basis=_basis_choice(args),
        model=args.model,
        horizon=args.horizon,
        out=args.out,
        summary=args.summary,
        trajectory=args.trajectory,
        record=not args.no_record,
        seed=args.seed,
        stabiliser=not args.no_stabiliser,
        progress=sys.stderr.isatty(),
        live=live,
        live_batch_s=args.live_batch_ms / 1e3,
    )
    if args.viewer and args.model == "lipm":
        raise BadInput("--viewer shows Talos in MuJoCo: it cannot go with --model lipm")
    observers = viewer_observers(args.speed) if args.viewer else ()
    result, summary = execute(options, observers=observers)
    print_summary(summary)
    late = interrupts.pending()
    if late is not None:  # came while the outputs were written: they are complete
        print(f"{interrupts.end_of(late())} (after the outputs were written)", file=sys.stderr)
        return 1
    return 1 if result.fell or result.end != "completed" else 0


def _teleop(args: argparse.Namespace) -> int:
    from sim.cli.teleop import teleop

    return teleop(args)


def _live_url(args: argparse.Namespace) -> str | None:
    """The viewer to stream to: a new local one (--spawn) or the one named (--connect)."""
    if args.spawn and args.connect is not None:
        raise BadInput("--spawn starts a viewer, --connect names one: give one of them")
    if not args.live_batch_ms > 0:
        raise BadInput(f"--live-batch-ms must be > 0, got {args.live_batch_ms:g}")
    if args.connect is None and not args.spawn:
        return None  # rerun is not even imported
    from sim.recording import live

    if args.connect is not None:
        url = live.grpc_url(args.connect)
        if not live.wait_for_port(url, timeout_s=3.0):
            raise BadInput(
                f"--connect: nothing listens at {url}; start a viewer first, e.g. "
                "rerun --bind 127.0.0.1 --port 9876"
            )
        return url
    from sim.recording import rrd as record

    viewer = record.viewer_executable() if record.has_display() else None
    if viewer is None:
        why = "no display" if not record.has_display() else "no rerun viewer executable"
        raise BadInput(
            f"--spawn: {why}; stream to a viewer elsewhere with --connect ADDRESS, or open "
            "the .rrd later with python -m sim replay"
        )
    url = live.spawn_viewer(viewer)
    if not live.wait_for_port(url):
        raise BadInput(f"--spawn: the rerun viewer did not start listening on {url}")
    return url


def _bench(args: argparse.Namespace) -> int:
    from sim.bench import tables as bench

    return bench.main(
        model=args.model,
        json_path=args.json,
        markdown_path=args.markdown,
        quick=args.quick,
        workers=args.workers,
        address=args.address,
    )


def _replay(args: argparse.Namespace) -> int:
    from sim.recording import rrd as record

    return record.replay(args.file)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in ("run", "teleop"):
        # first thing: SIGTERM ends the run like Ctrl-C; neither stops the outputs' writing
        interrupts.install()
    if argv and argv[0] in _DELEGATED:
        # its module parses everything after the command, options first included
        args = argparse.Namespace(command=argv[0], arguments=argv[1:])
        return exit_code(lambda: _delegate(args))
    args = _parser().parse_args(argv)
    handlers = {"run": _run, "bench": _bench, "replay": _replay, "teleop": _teleop}
    return exit_code(lambda: handlers[args.command](args))


def run_program() -> None:
    """``python -m sim``: :func:`main` on ``sys.argv``, then the process ends with its code.

    ``run`` and ``teleop`` end through :func:`sim.interrupts.exit_now` (their outputs are
    written, so no interpreter teardown a late SIGTERM could kill); the others through
    ``sys.exit``.
    """
    code = main()
    if sys.argv[1:2] in (["run"], ["teleop"]):
        interrupts.exit_now(code)
    sys.exit(code)
