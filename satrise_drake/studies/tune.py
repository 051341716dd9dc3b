"""``satrise-drake tune``: a baseline's gains by Optuna, trials evaluated on Dask.

The objective is the steady-state RMS error summed over joints (and over the scenarios, when
several are given); a trial whose run fails, goes non-finite or leaves the torque limits, or
whose gains the controller refuses (the adaptive law's a-priori bound), scores ``PENALTY``.
The search is over the fair coordinates of ``gain_space`` (equal loop speed), the same box the
shipped gains came from, starting from its centre point.
"""

import copy
import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.scenario import Scenario
from satrise_drake.studies.cluster import Task, run_tasks
from satrise_drake.studies.gain_space import GainSpace, gain_space

PENALTY = 1e6


@dataclass
class TuneResult:
    controller: str
    field: str  # the scenario field the gains belong to
    space: GainSpace
    best_gains: object
    best_value: float
    trials: list[dict] = field(default_factory=list)


def _with_gains(scenario: Scenario, space: GainSpace, gains, duration_s: float | None) -> Scenario:
    s = copy.deepcopy(scenario)
    setattr(s, space.field, gains)
    if duration_s:
        s.duration_s = duration_s
    return s


SAMPLERS = ("cmaes", "tpe")


def _sampler(name: str, space: GainSpace, keys: list[str], seed: int):
    import optuna

    if name == "cmaes":
        # CMA-ES from the box's start point, a step of a third of the widest side (log units).
        # (Optuna 4.9 deprecates x0 and sigma0 for removal in 6.0; without them CMA-ES starts
        # at the box's centre with a sixth of its narrowest side, far from the fair optimum.)
        sigma0 = float(np.max(space.upper - space.lower)) / 3.0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            return optuna.samplers.CmaEsSampler(x0=dict(zip(keys, space.start)), sigma0=sigma0,
                                                seed=seed)
    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}; got {name!r}")


def tune(controller: str, scenarios: list[Scenario], client, *, trials: int = 40,
         batch: int = 2, seed: int = 0, speed: str = "rise", duration_s: float | None = 20.0,
         sampler: str = "cmaes", progress=None) -> TuneResult:
    """Searches ``controller``'s gains with a seeded Optuna sampler (CMA-ES from the box's
    start point, or TPE), ``batch`` trials at a time (one Dask task per trial and scenario)."""
    try:
        import optuna
        if sampler == "cmaes":
            import cmaes  # noqa: F401 (Optuna's CmaEsSampler runs on it)
    except ImportError as error:
        raise ValueError(f"tune needs {error.name}: pip install 'satrise-drake[studies]'") from None
    if trials < 1:
        raise ValueError(f"trials must be >= 1; got {trials}")
    if not scenarios:
        raise ValueError("tune needs at least one scenario")
    space = gain_space(scenarios[0], controller, speed)
    keys = [f"x{i}" for i in range(len(space.names))]
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=_sampler(sampler, space, keys, seed))
    if sampler == "tpe":
        study.enqueue_trial(dict(zip(keys, space.start)))
    history = []
    while len(history) < trials:
        asked = [study.ask() for _ in range(min(batch, trials - len(history)))]
        points = [np.array([t.suggest_float(k, lo, hi) for k, lo, hi
                            in zip(keys, space.lower, space.upper)]) for t in asked]
        tasks = [Task(_with_gains(s, space, space.gains(x), duration_s), controller,
                      {"trial": t.number, "scenario": s.name})
                 for t, x in zip(asked, points) for s in scenarios]
        rows = run_tasks(client, tasks)
        for j, (trial, x) in enumerate(zip(asked, points)):
            mine = rows[j * len(scenarios):(j + 1) * len(scenarios)]
            feasible = all(r["status"] == "ok" and r["within_limits"]
                           and math.isfinite(r["rms_error_sum_deg"]) for r in mine)
            value = sum(r["rms_error_sum_deg"] for r in mine) if feasible else PENALTY
            study.tell(trial, value)
            gains = dataclasses.asdict(space.gains(x))
            record = {"trial": trial.number, "value": value, "feasible": feasible,
                      "message": "; ".join(r["message"] for r in mine if r["message"])}
            record.update({name: float(v) for name, v in zip(space.names, x)})
            for name, values in gains.items():
                if name in ("theta_lower", "theta_upper"):
                    continue
                record.update({f"{name}[{i}]": float(v) for i, v in enumerate(values)})
            for r in mine:
                for i in range(len(scenarios[0].initial_position_deg)):
                    record[f"{r['scenario']}: rms_error_deg[{i}]"] = r[f"rms_error_deg[{i}]"]
            history.append(record)
            if progress:
                progress(len(history), trials)
    best = min(history, key=lambda r: r["value"])
    x_best = np.array([best[name] for name in space.names])
    return TuneResult(controller, space.field, space, space.gains(x_best), best["value"], history)


def gains_document(result: TuneResult) -> dict:
    """The gains file: ``{field: {gain: [values per joint]}}``, as ``--gains`` reads it."""
    gains = {k: [float(v) for v in values]
             for k, values in dataclasses.asdict(result.best_gains).items()}
    return {result.field: gains}
