"""One error hierarchy for the whole stack.

The command line turns a :class:`BadInput` into one line on stderr and exit code 2,
and any other :class:`SimError` into exit code 1.
"""


class SimError(Exception):
    """Base class of every error raised on purpose by sim."""


class BadInput(SimError):
    """The user asked for something invalid: a scenario, an option, a basis."""


class ScenarioError(BadInput):
    """A scenario name or file that cannot be used, with the reason."""


class BasisError(BadInput):
    """A basis that cannot parametrise the input (wrong shape, rank-deficient, bad parameter)."""


class NotAvailable(BadInput):
    """A feature that exists in the interface but is not built yet."""


class InfeasiblePlan(SimError):
    """The pattern generator found no plan satisfying its constraints."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C raises ``KeyboardInterrupt`` so the loops treat both alike.

    The command line's handler raises it (:mod:`sim.interrupts`); a run it stops ends
    ``terminated``.
    """


def exit_code(command) -> int:
    """Run ``command()`` (which returns an exit code) the way the command line reports errors.

    A :class:`BadInput` is one line on stderr and exit code 2; any other :class:`SimError`
    is one line and exit code 1; Ctrl-C is "interrupted", SIGTERM "terminated", exit code 1.
    """
    import sys

    try:
        return command()
    except BadInput as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except SimError as err:
        print(f"run failed: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as stop:
        print("terminated" if isinstance(stop, Terminated) else "interrupted", file=sys.stderr)
        return 1
