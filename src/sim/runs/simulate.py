"""Run a scenario on the model asked for: the LIPM, Talos walking, or Talos standing still.

This is the one place that picks the loop; the command line and :func:`sim.walk` go
through it.
"""

from collections.abc import Sequence
from typing import TYPE_CHECKING

from sim.errors import BadInput, ScenarioError
from sim.planner.basis_choice import BasisChoice
from sim.planner.config import MAX_HORIZON, MIN_HORIZON
from sim.runs.lipm import simulate_lipm
from sim.runs.results import RunResult
from sim.scenario import Scenario, load

if TYPE_CHECKING:  # the full model's modules load Pinocchio and MuJoCo: only when it runs
    from sim.planner.command import CommandSource
    from sim.runs.observers import RunObserver

MODELS = ("lipm", "full")


def with_horizon(scenario: Scenario, horizon: int) -> Scenario:
    """The scenario planned over ``horizon`` samples, checked against the allowed range."""
    if not MIN_HORIZON <= horizon <= MAX_HORIZON:
        raise BadInput(f"--horizon must be in {MIN_HORIZON}..{MAX_HORIZON}, got {horizon}")
    return scenario.with_horizon(horizon)


def check_model(model: str) -> str:
    """``model`` if it is one of :data:`MODELS`, else a :class:`BadInput`."""
    if model not in MODELS:
        raise BadInput(f"unknown model {model!r}; choose from {', '.join(MODELS)}")
    return model


def check_lipm_scenario(scenario: Scenario) -> None:
    """Refuse what the LIPM cannot simulate rather than ignore it: pushes and model errors.

    The LIPM is the generator's own model, exact by construction: it has no base to push,
    no torso mass, friction or sensors to get wrong.

    Raises:
        ScenarioError: the scenario has ``[[push]]`` or a non-nominal ``[model]``.
    """
    if scenario.pushes:
        raise ScenarioError(
            f"{scenario.name}: the LIPM cannot be pushed ({len(scenario.pushes)} [[push]]); "
            "run it with --model full, or remove the pushes"
        )
    if not scenario.model_errors.nominal:
        raise ScenarioError(
            f"{scenario.name}: [model] (model errors, sensor noise) applies to the full model "
            "only; run it with --model full, or remove [model]"
        )
    if scenario.terrain:
        raise ScenarioError(
            f"{scenario.name}: the LIPM walks on flat ground; [[terrain]] needs --model full"
        )


def simulate(
    scenario: Scenario,
    basis: BasisChoice,
    model: str = "full",
    stabiliser: bool = True,
    seed: int = 0,
    progress: bool = False,
    command: "CommandSource | None" = None,
    observers: "Sequence[RunObserver]" = (),
) -> RunResult:
    """Run ``scenario`` with ``basis`` on ``model`` (``lipm`` or ``full``).

    On the full model a scenario that never walks and is neither pushed nor perturbed
    stands still with no controller at all (:mod:`sim.runs.stand`); anything else is
    balanced by the walking controller.

    Args:
        scenario: what to do.
        basis: the basis choice for the x, y and yaw jerks.
        model: ``lipm`` (the LIPM itself) or ``full`` (Talos in MuJoCo).
        stabiliser: close the balance loop (full model).
        seed: seed of the sensor noise; the same seed gives the same run bit for bit.
        progress: show a progress bar on stderr (full model).
        command: the velocity command's source (full model; default the scenario's).
        observers: :class:`~sim.runs.observers.RunObserver` s of the full model's loop (a
            viewer, a live stream); a standing scenario is then balanced by the walking
            controller, so there is a loop to watch. The LIPM has none.
    """
    if check_model(model) == "lipm":
        check_lipm_scenario(scenario)
    bases = basis.build(scenario.config.horizon)
    if model == "lipm":
        return simulate_lipm(scenario, bases, basis.label)
    perturbed = bool(scenario.pushes or scenario.terrain) or not scenario.model_errors.nominal
    stepping = scenario.control.stepping == "throughout"
    if scenario.walking_until_s > 0.0 or perturbed or stepping or observers or command is not None:
        from sim.controller.stabiliser import StabiliserConfig
        from sim.runs.full import simulate_full

        return simulate_full(
            scenario,
            bases,
            basis.label,
            StabiliserConfig(enabled=stabiliser),
            progress=progress,
            seed=seed,
            command=command,
            observers=observers,
        )
    from sim.runs.stand import stand_result

    return stand_result(scenario, bases, basis.label)


def walk(
    scenario: str | Scenario = "forward",
    basis: str | BasisChoice = "pulse",
    model: str = "full",
    horizon: int | None = None,
    seed: int = 0,
    stabiliser: bool = True,
) -> RunResult:
    """Run a scenario and return what it produced; nothing is written to disk.

    Args:
        scenario: a shipped scenario's name, a TOML path, or a :class:`Scenario`.
        basis: ``pulse``, ``haar`` or ``laguerre`` (on the x and yaw jerks, default
            parameters), or a :class:`BasisChoice`.
        model: ``full`` (Talos in MuJoCo) or ``lipm`` (the LIPM itself).
        horizon: N_p, or None for the scenario's.
        seed: seed of the sensor noise.
        stabiliser: close the balance loop (full model).

    Returns:
        The run; ``result.summary`` is its summary, ``result.trajectory`` its arrays.
    """
    if not isinstance(scenario, Scenario):
        scenario = load(str(scenario))
    if horizon is not None:
        scenario = with_horizon(scenario, horizon)
    if not isinstance(basis, BasisChoice):
        basis = BasisChoice(basis)
    return simulate(scenario, basis, model, stabiliser=stabiliser, seed=seed)
