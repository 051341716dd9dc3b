"""Robustness matrix: every controller on a list of perturbed scenarios."""

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.arm import models_dir
from satrise_drake.assembly.experiment import applicable_controllers
from satrise_drake.assembly.registry import controller_spec
from satrise_drake.assembly.scenario import Scenario, apply_overrides, load_scenario
from satrise_drake.assembly.yaml_files import describe, read_yaml_file
from satrise_drake.runs.metrics import within_limits
from satrise_drake.runs.run import Run
from satrise_drake.runs.simulate import simulate

SHIPPED_CASES = "robustness.cases.yaml"


@dataclass
class Case:
    """One perturbed scenario (``error``: why the case does not fit its base, then
    ``scenario`` is the base and nothing runs)."""

    name: str
    scenario: Scenario
    error: str = ""


def load_cases(path: str | None = None, base: str | None = None) -> list[Case]:
    """Reads a case list: ``base`` (a scenario), optional ``duration_s`` and
    ``steady_state_from_s`` (the steady state must start within the runs), and ``cases``,
    each a ``name`` and ``overrides`` (fields of a scenario file). ``base`` given here
    replaces the file's; a case whose overrides do not fit that base (another joint count)
    is kept with its reason (``Case.error``) and runs nothing.

    Raises:
        ValueError: one line naming the case and the bad field.
    """
    path = path or os.path.join(models_dir(), SHIPPED_CASES)
    raw = read_yaml_file(path, "robustness case")
    if not isinstance(raw, dict) or not isinstance(raw.get("cases"), list) or not raw["cases"]:
        raise ValueError(f"robustness case file {path!r} needs a non-empty 'cases' list")
    known = ("base", "duration_s", "steady_state_from_s", "cases")
    unknown = set(raw) - set(known)
    if unknown:
        raise ValueError(f"robustness case file: unknown field {min(unknown)!r} "
                         f"(known: {', '.join(known)})")
    replaced = base is not None
    base_name = base if replaced else raw.get("base", "paper-experiment")
    if not isinstance(base_name, str) or not base_name:
        raise ValueError(f"robustness case file: 'base' must be a scenario name or file; got "
                         f"{describe(base_name)}")
    base = load_scenario(base_name)
    window = {}
    for key in ("duration_s", "steady_state_from_s"):
        if key in raw:
            value = raw[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value < 0 or (key == "duration_s" and value == 0):
                raise ValueError(f"robustness case file: '{key}' must be a "
                                 f"{'positive' if key == 'duration_s' else 'non-negative'} "
                                 f"number; got {describe(value)}")
            window[key] = float(value)
    try:
        base = base.with_run_window(window.get("duration_s"), window.get("steady_state_from_s"))
    except ValueError as error:
        raise ValueError(f"robustness case file: {error}") from None
    cases, names = [], set()
    for index, entry in enumerate(raw["cases"]):
        if not isinstance(entry, dict) or not isinstance(entry.get("name"), str):
            raise ValueError(f"robustness case {index} needs a 'name'")
        name = entry["name"]
        if name in names:
            raise ValueError(f"robustness case {name!r} appears twice")
        names.add(name)
        overrides = entry.get("overrides") or {}
        extra = set(entry) - {"name", "overrides"}
        if extra:
            raise ValueError(f"robustness case {name!r}: unknown field {min(extra)!r}")
        try:
            scenario = dataclasses.replace(apply_overrides(base, overrides),
                                           name=f"{base.name}/{name}")
        except ValueError as error:
            if not replaced:
                raise ValueError(f"robustness case {name!r}: {error}") from None
            cases.append(Case(name, base, error=f"the case does not fit {base.name!r}: {error}"))
            continue
        cases.append(Case(name, scenario))
    return cases


@dataclass
class CaseResult:
    case: Case
    runs: dict[str, Run]
    # Controllers that refused the case (their constructor's one-line reason).
    refused: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def actuator_limits(self) -> np.ndarray:
        return self.case.scenario.actuator_limits_nm

    def within_limits(self, name: str) -> bool:
        return within_limits(self.runs[name].summary.max_abs_torque_nm, self.actuator_limits)

    def best(self) -> str | None:
        """The controller with the lowest summed steady-state RMS error, if any has one."""
        scores = {name: float(np.sum(run.summary.rms_error_deg)) for name, run in self.runs.items()
                  if run.summary.all_finite and np.all(np.isfinite(run.summary.rms_error_deg))}
        return min(scores, key=scores.get) if scores else None


def robustness(cases: list[Case], controllers=None, *, progress=None) -> list[CaseResult]:
    """Runs ``controllers`` (default: every registered controller that applies to the
    cases' arm, in table order) on every case; ``progress(case_name, controller)`` if given.

    A controller that refuses a case (a ``ValueError`` from its construction, such as an
    a-priori bound above the limits) is recorded in ``refused`` and the matrix goes on.
    """
    if controllers is None:
        names = applicable_controllers(cases[0].scenario)[0] if cases else []
    else:
        names = list(controllers)
    for name in names:
        controller_spec(name)  # an unknown name fails before any run
    results = []
    for case in cases:
        result = CaseResult(case, {})
        if case.error:
            result.refused = dict.fromkeys(names, case.error)
            results.append(result)
            continue
        for name in names:
            if progress:
                progress(case.name, name)
            try:
                result.runs[name] = simulate(case.scenario, name)
            except ValueError as error:
                result.refused[name] = str(error)
        results.append(result)
    return results
