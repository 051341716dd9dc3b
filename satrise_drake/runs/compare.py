"""The comparison of section VI: every controller that applies to the arm, from the same
initial condition."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field

from satrise_drake.assembly.experiment import controller_block, make_controller
from satrise_drake.assembly.registry import DEFAULT_CONTROLLER, controller_names, controller_spec
from satrise_drake.assembly.scenario import Scenario, validate_scenario
from satrise_drake.runs.run import Run
from satrise_drake.runs.simulate import ProgressCallback, simulate


@dataclass
class Comparison:
    """The runs of a comparison, and what it left out."""

    # The scenario compared (resolved).
    scenario: Scenario
    # The runs by controller name, in table order.
    runs: dict[str, Run]
    # Controllers left out, with the reason (one line each).
    left_out: dict[str, str] = field(default_factory=dict)
    # Where each run's gains came from: "scenario", "fair rule" or "defaults".
    gains_from: dict[str, str] = field(default_factory=dict)


def compare(
    scenario: Scenario,
    controllers=None,
    *,
    duration_s: float | None = None,
    progress: Callable[[str], ProgressCallback | None] | None = None,
) -> Comparison:
    """Runs ``controllers`` (registry names; default: every registered controller, in table
    order, section VI's a) PID, b) adaptive, c) saturated RISE first) on ``scenario``.

    A controller runs if it applies to the arm and has gains for it: the scenario's block,
    or its spec's fair rule (the PID's, from the saturated RISE loop's linearisation); the
    others are left out with the reason.

    Args:
        progress: given a controller name, returns the progress callback for its run.
    """
    names = controller_names() if controllers is None else list(controllers)
    for name in names:
        controller_spec(name)  # an unknown name fails before any run
    scenario = validate_scenario(scenario)
    if DEFAULT_CONTROLLER in names and not controller_spec(DEFAULT_CONTROLLER).applies_to(
            scenario):
        # The law the comparison is about, and the baselines' fair rules follow its loop:
        # without its gains (``design`` proposes them) there is nothing to compare.
        make_controller(scenario, DEFAULT_CONTROLLER)
    result = Comparison(scenario, {})
    filled = {}
    for name in names:
        reason = controller_spec(name).applies_to(scenario)
        if reason:
            result.left_out[name] = reason
            continue
        try:
            block, result.gains_from[name] = controller_block(scenario, name)
        except ValueError as error:
            result.left_out[name] = str(error)
            continue
        filled[name] = copy.deepcopy(scenario)
        if block is not None:
            filled[name].controllers[name] = block
    if not filled:
        raise ValueError(f"no controller can run on scenario {scenario.name!r}: "
                         + "; ".join(f"{name}: {why}" for name, why in result.left_out.items()))
    for name, s in filled.items():
        result.runs[name] = simulate(s, name, duration_s=duration_s,
                                     progress=progress(name) if progress else None)
    return result
