"""The command line shared by the one-component timings (``bench-ik``, ``bench-physics``)."""

import argparse
import json
from collections.abc import Callable


def timing_main(
    argv: list[str] | None, prog: str, description: str, measure: Callable[..., dict]
) -> int:
    """Parse ``--repeats``, run ``measure(repeats=...)`` and print its result as JSON."""
    parser = argparse.ArgumentParser(prog=prog, description=description)
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (default 5)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    print(json.dumps(measure(repeats=args.repeats), indent=2))
    return 0
