"""The comparison of section VI: every registered controller from the same initial condition."""

from collections.abc import Callable

from satrise_drake.assembly.controllers import controller_names, controller_spec
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.run import Run
from satrise_drake.runs.simulate import ProgressCallback, simulate


def compare(
    scenario: Scenario,
    controllers=None,
    *,
    duration_s: float | None = None,
    progress: Callable[[str], ProgressCallback | None] | None = None,
) -> dict[str, Run]:
    """Runs ``controllers`` (registry names; default: every registered controller, in table
    order, section VI's a) PID, b) adaptive, c) saturated RISE first) on ``scenario``;
    returns their runs by name.

    Args:
        progress: given a controller name, returns the progress callback for its run.
    """
    names = controller_names() if controllers is None else list(controllers)
    for name in names:
        controller_spec(name)  # an unknown name fails before any run
    return {name: simulate(scenario, name, duration_s=duration_s,
                           progress=progress(name) if progress else None)
            for name in names}
