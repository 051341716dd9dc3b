"""``satrise-drake tune``: a baseline's gains by a seeded search, trials evaluated on Dask.

The objective is the steady-state RMS error summed over joints (and over the scenarios, when
several are given); a trial whose run fails, goes non-finite or leaves the torque limits, or
whose gains the controller refuses (the adaptive law's a-priori bound), scores ``PENALTY``.
The search is over the controller's fair coordinates (its spec's ``gain_space``, equal loop
speed), starting from
the box's start point, by one of three samplers:

- ``compass``: the deterministic compass search of ``compass_search``, which derived the
  shipped baseline gains (their optimum lies on the box's faces, which it reaches directly);
- ``cmaes``: Optuna's CMA-ES;
- ``tpe``: Optuna's tree-structured Parzen estimator.
"""

import copy
import dataclasses
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.gain_space import GainSpace
from satrise_drake.assembly.limits import check_runs
from satrise_drake.assembly.registry import gain_space
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.studies.cluster import StudyInterrupted, Task, run_tasks

PENALTY = 1e6
SAMPLERS = ("compass", "cmaes", "tpe")


@dataclass
class TuneResult:
    space: GainSpace
    # The gains of the best trial (None if no trial ran).
    best_gains: object
    best_value: float
    trials: list[dict] = field(default_factory=list)
    # Trials that never ran (an interrupted search), and why it stopped.
    missing: int = 0
    interrupted: str = ""

    @property
    def feasible(self) -> bool:
        """Whether some trial was feasible (then ``best_gains`` are worth keeping)."""
        return any(t["feasible"] for t in self.trials)

    @property
    def controller(self) -> str:
        return self.space.controller

    def gains_document(self) -> dict:
        """The gains file: ``{controller: {gain: [values per joint]}}``, as ``--gains``
        reads it."""
        gains = {k: [float(v) for v in values]
                 for k, values in dataclasses.asdict(self.best_gains).items()}
        return {self.controller: gains}


def _with_gains(scenario: Scenario, space: GainSpace, gains) -> Scenario:
    s = copy.deepcopy(scenario)
    s.controllers[space.controller] = gains
    return s


def compass_search(evaluate, x0, lower, upper, *, evaluations: int, step: float = 1.0,
                   min_step: float = 1e-2, batch: int = 2, on_try=None):
    """Deterministic compass search in a box (a coordinate pattern search; Kolda, Lewis and
    Torczon, SIAM Review 45(3), 2003): for each coordinate in turn try ``x + step e_i``, then
    ``x - step e_i`` (clipped onto the box; a point that the clip leaves at ``x`` is skipped),
    and move to the first that improves; after a sweep with no move, halve the step. Stops
    after ``evaluations`` points or when the step falls to ``min_step``.

    ``evaluate(points) -> values`` evaluates a list of points (in parallel). With ``batch >= 2``
    both points of a coordinate are evaluated at once; when the first improves, the second is
    dropped as if never tried, so the path, the count and the result are those of the
    one-at-a-time search whatever ``batch``. Returns the tried ``[(x, f(x)), ...]`` in the
    order the one-at-a-time search tries them, each also passed to ``on_try(x, f(x))`` as it
    is settled."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    x = np.clip(np.asarray(x0, float), lower, upper)
    tried = []

    def settle(point, value):
        tried.append((point, value))
        if on_try:
            on_try(point, value)

    fx = evaluate([x])[0]
    settle(x, fx)
    while len(tried) < evaluations and step > min_step:
        moved = False
        for i in range(len(x)):
            points = []
            for sign in (1.0, -1.0):
                point = x.copy()
                point[i] = np.clip(point[i] + sign * step, lower[i], upper[i])
                if point[i] != x[i]:
                    points.append(point)
            points = points[:evaluations - len(tried)]
            values = []
            for k in range(0, len(points), max(1, batch)):
                values += evaluate(points[k:k + max(1, batch)])
                if any(v < fx for v in values):
                    break
            for point, value in zip(points, values):
                settle(point, value)
                if value < fx:
                    x, fx, moved = point, value, True
                    break
        if not moved:
            step /= 2
    return tried


def _optuna_sampler(name: str, space: GainSpace, keys: list[str], seed: int):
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
    return optuna.samplers.TPESampler(seed=seed)


def _check_installed(sampler: str):
    if sampler not in SAMPLERS:
        raise ValueError(f"sampler must be one of {', '.join(SAMPLERS)}; got {sampler!r}")
    if sampler == "compass":
        return
    try:
        import optuna  # noqa: F401
        if sampler == "cmaes":
            import cmaes  # noqa: F401 (Optuna's CmaEsSampler runs on it)
    except ImportError as error:
        raise ValueError(f"tune needs {error.name}: pip install 'satrise-drake[studies]'") from None


class _Trials:
    """Evaluates points of the gain space on the cluster (one task per point and scenario)
    and keeps the history of the trials that count."""

    def __init__(self, controller, scenarios, space, client, progress, total):
        self.controller = controller
        self.scenarios = scenarios
        self.space = space
        self.client = client
        self.progress = progress
        self.total = total
        self.history: list[dict] = []

    def records(self, points) -> list[dict]:
        gains = [self.space.gains(x) for x in points]
        tasks = [Task(_with_gains(s, self.space, g), self.controller,
                      {"point": j, "scenario": s.name})
                 for j, g in enumerate(gains) for s in self.scenarios]
        rows = run_tasks(self.client, tasks)
        n = len(self.scenarios)
        return [self._record(x, g, rows[j * n:(j + 1) * n])
                for j, (x, g) in enumerate(zip(points, gains))]

    def _record(self, x, gains, mine) -> dict:
        feasible = all(r["status"] == "ok" and r["within_limits"]
                       and math.isfinite(r["rms_error_sum_deg"]) for r in mine)
        value = sum(r["rms_error_sum_deg"] for r in mine) if feasible else PENALTY
        record = {"trial": None, "value": value, "feasible": feasible,
                  "message": "; ".join(r["message"] for r in mine if r["message"])}
        record.update({name: float(v) for name, v in zip(self.space.names, x)})
        record.update(self.space.columns(gains))
        for r in mine:
            for i in range(self.scenarios[0].num_joints):
                record[f"{r['scenario']}: rms_error_deg[{i}]"] = r[f"rms_error_deg[{i}]"]
        return record

    def keep(self, record: dict):
        record["trial"] = len(self.history)
        self.history.append(record)
        if self.progress:
            self.progress(len(self.history), self.total)


def _run_compass(trials: _Trials, space: GainSpace, count: int, batch: int):
    pending: dict[bytes, dict] = {}

    def evaluate(points):
        records = trials.records(points)
        for x, record in zip(points, records):
            pending[x.tobytes()] = record
        return [r["value"] for r in records]

    compass_search(evaluate, space.start, space.lower, space.upper, evaluations=count,
                   batch=batch, on_try=lambda x, _: trials.keep(dict(pending[x.tobytes()])))


def _run_optuna(trials: _Trials, space: GainSpace, sampler: str, count: int, batch: int,
                seed: int):
    import optuna

    keys = [f"x{i}" for i in range(len(space.names))]
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize",
                                sampler=_optuna_sampler(sampler, space, keys, seed))
    if sampler == "tpe":
        study.enqueue_trial(dict(zip(keys, space.start)))
    while len(trials.history) < count:
        asked = [study.ask() for _ in range(min(batch, count - len(trials.history)))]
        points = [np.array([t.suggest_float(k, lo, hi) for k, lo, hi
                            in zip(keys, space.lower, space.upper)]) for t in asked]
        for trial, record in zip(asked, trials.records(points)):
            study.tell(trial, record["value"])
            trials.keep(record)


def tune(controller: str, scenarios: list[Scenario], client, *, trials: int = 60,
         batch: int = 2, seed: int = 0, speed: str = "rise", duration_s: float | None = 20.0,
         steady_state_from_s: float | None = None, sampler: str = "compass",
         progress=None) -> TuneResult:
    """Searches ``controller``'s gains with ``sampler`` (``SAMPLERS``) from the box's start
    point, at most ``trials`` trials, ``batch`` at a time (the compass search: at most two at
    a time, its path independent of ``batch``; the Optuna samplers: seeded by ``seed``).
    Each trial runs ``duration_s`` (None: the scenario's) and is scored from
    ``steady_state_from_s`` (None: the scenario's)."""
    _check_installed(sampler)
    if trials < 1:
        raise ValueError(f"trials must be >= 1; got {trials}")
    check_runs(trials * max(len(scenarios), 1), "the search")
    if not scenarios:
        raise ValueError("tune needs at least one scenario")
    space = gain_space(scenarios[0], controller, speed)  # its bounds: the scenario's length
    scenarios = [s.with_run_window(duration_s, steady_state_from_s) for s in scenarios]
    evaluated = _Trials(controller, scenarios, space, client, progress, trials)
    missing, interrupted = 0, ""
    try:
        if sampler == "compass":
            _run_compass(evaluated, space, trials, batch)
        else:
            _run_optuna(evaluated, space, sampler, trials, batch, seed)
    except StudyInterrupted as stop:  # keep the trials that finished
        missing, interrupted = trials - len(evaluated.history), stop.reason
    history = evaluated.history
    if not history:
        return TuneResult(space, None, PENALTY, [], missing, interrupted)
    best = min(history, key=lambda r: r["value"])
    x_best = np.array([best[name] for name in space.names])
    return TuneResult(space, space.gains(x_best), best["value"], history, missing, interrupted)

