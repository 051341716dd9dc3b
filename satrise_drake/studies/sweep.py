"""``satrise-drake sweep``: a Monte Carlo or grid study of the tracking loop on Dask."""


import copy
import math
from dataclasses import dataclass, field

from pydrake.common.yaml import yaml_load_typed

from satrise_drake.assembly.experiment import controller_block
from satrise_drake.assembly.limits import check_runs
from satrise_drake.assembly.registry import controller_names, registered_controllers
from satrise_drake.assembly.scenario import Scenario, load_scenario
from satrise_drake.assembly.yaml_files import describe, read_yaml_file
from satrise_drake.studies.cluster import Task, run_tasks
from satrise_drake.studies.parameters import Parameter, cases, scenario_for


@dataclass
class SweepConfig:
    """A sweep file (YAML): ``base`` scenario, ``controllers``, optional ``duration_s`` and
    ``steady_state_from_s``, ``samples`` random draws with ``seed``, and ``parameters``
    (see ``Parameter``). Cases are the grid of the ``values`` parameters crossed with the
    draws of the others; every controller runs every case."""

    base: str = "paper-experiment"
    # Empty: every registered controller that applies to the base scenario's arm.
    controllers: list[str] = field(default_factory=list)
    duration_s: float = 0.0  # 0: the base scenario's
    steady_state_from_s: float = -1.0  # < 0: the base scenario's
    samples: int = 1
    seed: int = 0
    parameters: list[Parameter] = field(default_factory=list)


def load_sweep_config(path: str) -> tuple[SweepConfig, Scenario]:
    """Reads and checks a sweep file; returns it and its base scenario
    (``check_sweep_config``).

    Raises:
        ValueError: one line naming the file's problem.
    """
    raw = read_yaml_file(path, "sweep")
    if not isinstance(raw, dict):
        raise ValueError(f"sweep file {path!r} must be a mapping")
    known = set(SweepConfig.__dataclass_fields__)
    unknown = set(raw) - known
    if unknown:
        raise ValueError(f"sweep file: unknown field {min(unknown)!r} (known: {', '.join(sorted(known))})")
    for i, entry in enumerate(raw.get("parameters") or []):
        if not isinstance(entry, dict):
            raise ValueError(f"sweep file: parameters[{i}] must be a mapping")
        extra = set(entry) - set(Parameter.__dataclass_fields__)
        if extra:
            raise ValueError(f"sweep file: parameters[{i}]: unknown field {min(extra)!r}")
    for name in ("samples", "seed"):
        value = raw.get(name, 0)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"sweep file: '{name}' must be a whole number >= 0; got "
                             f"{describe(value)}")
    try:
        config = yaml_load_typed(schema=SweepConfig, filename=path, defaults=SweepConfig())
    except Exception as error:  # noqa: BLE001
        raise ValueError(f"invalid sweep file {path!r}: {' '.join(str(error).split())[:200]}"
                         ) from None
    return config, check_sweep_config(config)


def check_sweep_config(config: SweepConfig) -> Scenario:
    """Checks ``config`` against its base scenario; returns the base, with the sweep's
    timing and the block each controller runs with (its own, or its fair rule, formed once
    here for every case).

    Raises:
        ValueError: one line naming the bad field (or a controller that does not apply).
    """
    base = load_scenario(config.base)
    for name in config.controllers:
        if name not in controller_names():
            raise ValueError(f"sweep 'controllers': unknown controller {describe(name)} "
                             f"(known: {', '.join(controller_names())})")
    if not config.controllers:
        config.controllers = [spec.name for spec in registered_controllers()
                              if spec.applies_to(base) is None]
    if config.samples < 1:
        raise ValueError(f"sweep 'samples' must be >= 1; got {config.samples}")
    grid = math.prod(len(p.values) for p in config.parameters if p.values)
    check_runs(grid * config.samples * len(config.controllers), "the sweep")
    if config.duration_s < 0:
        raise ValueError(f"sweep 'duration_s' must be > 0 (or 0 for the base's); got {config.duration_s}")
    base = base.with_run_window(config.duration_s or None,
                                config.steady_state_from_s
                                if config.steady_state_from_s >= 0 else None)
    for name in config.controllers:
        try:
            block, _ = controller_block(base, name)
        except ValueError as error:
            raise ValueError(f"sweep 'controllers': {error}") from None
        if block is not None:
            base.controllers[name] = block
    paths = [p.path for p in config.parameters]
    duplicates = {p for p in paths if paths.count(p) > 1}
    if duplicates:
        raise ValueError(f"sweep parameter {min(duplicates)!r} appears twice")
    for parameter in config.parameters:
        parameter.check(base)
    return base


def sweep_tasks(config: SweepConfig, base: Scenario) -> list[Task]:
    """Every (case, controller) of ``config`` as a task, in a fixed order; ``base`` is what
    ``check_sweep_config(config)`` returned."""
    tasks = []
    for case_index, values in enumerate(cases(config.parameters, config.samples, config.seed)):
        try:
            scenario, error = scenario_for(base, config.parameters, values), ""
        except ValueError as invalid:  # recorded as a failed run; the sweep goes on
            scenario, error = base, f"case {case_index}: {invalid}"
        for controller in config.controllers:
            row = {"run": len(tasks), "case": case_index}
            row.update(values)
            tasks.append(Task(copy.deepcopy(scenario), controller, row, error))
    return tasks


def run_sweep(config: SweepConfig, base: Scenario, client, progress=None) -> list[dict]:
    """Runs the sweep on ``client``; one row per run, in run order (``base``: as for
    ``sweep_tasks``)."""
    return run_tasks(client, sweep_tasks(config, base), progress)
