"""simulate(scenario) -> Run: integrate a built diagram, record, summarise."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Context

from satrise_drake.assembly.experiment import (
    Experiment,
    attach_payload,
    build_experiment,
    set_context,
    structure_key,
)
from satrise_drake.assembly.registry import DEFAULT_CONTROLLER, controller_spec
from satrise_drake.assembly.scenario import Scenario, SimulationConfig, validate_scenario
from satrise_drake.runs.integration import Integration, choose_integration
from satrise_drake.runs.metrics import rms, steady_state_mask
from satrise_drake.runs.run import Run, Summary

ProgressCallback = Callable[[float, float], None]
# The wall time a paced run spends in Drake between returns to Python [s].
PACED_CHUNK_WALL_S = 0.1


def configure_simulator(simulator: Simulator, config: SimulationConfig | None = None) -> Simulator:
    """Sets ``simulator``'s integrator from ``config`` (default ``SimulationConfig()``), with
    what witness isolation needs: the accuracy in the Context, and the switch resolution as
    the integrator's requested minimum step (reached without throwing). Drake isolates a
    witness to ``max(minimum step, 0.01 * accuracy * 1 s)``. Returns ``simulator``."""
    config = config or SimulationConfig()
    ApplySimulatorConfig(config.simulator, simulator)
    integrator = simulator.get_mutable_integrator()
    integrator.set_requested_minimum_step_size(config.switch_resolution_s)
    integrator.set_throw_on_minimum_step_size_violation(False)
    simulator.get_mutable_context().SetAccuracy(config.simulator.accuracy)
    return simulator


def make_simulator(experiment: Experiment, scenario: Scenario | None = None) -> Simulator:
    """A Simulator on a new default Context of ``experiment``'s diagram, set to the
    integration settings of ``scenario`` (default: the experiment's; an implicit scheme for
    an arm too stiff for its own, ``runs.integration.choose_integration``) and to everything
    of it that the diagram takes from its Context: initial state, friction, a payload from
    the start (``assembly.experiment.CONTEXT_SETTERS``)."""
    return _simulator(experiment, scenario or experiment.scenario)[0]


def _simulator(experiment: Experiment, scenario: Scenario) -> tuple[Simulator, Integration]:
    config, integration = choose_integration(scenario, experiment.loop.plant)
    simulator = configure_simulator(Simulator(experiment.diagram), config)
    set_context(experiment, simulator.get_mutable_context(), scenario)
    return simulator, integration


class Runner:
    """One built experiment, reused for many runs.

    Each ``run`` starts a new Simulator on a new default Context of the diagram (so nothing
    of an earlier run's integrator, loggers or state carries over) and sets there what the
    run's scenario changes (``assembly.experiment.CONTEXT_FIELDS``: the initial state, the
    friction coefficients, a parameter of ``JointFriction``, and the payload). Building a
    diagram costs far more than a Context, and pydrake does not give all of a diagram's
    memory back, so a sweep keeps one ``Runner`` per structure (``structure_key``).
    """

    def __init__(self, scenario: Scenario, controller: str = DEFAULT_CONTROLLER):
        self.controller = controller
        self.experiment = build_experiment(scenario, controller)
        self.key = structure_key(self.experiment.scenario, controller)

    def accepts(self, scenario: Scenario) -> bool:
        """Whether ``scenario`` (resolved, with the controller's block where it has one)
        differs from this runner's only in ``CONTEXT_FIELDS``."""
        return structure_key(self._filled(scenario), self.controller) == self.key

    def _filled(self, scenario: Scenario) -> Scenario:
        """``scenario`` resolved, with the block the controller runs with (the runner's own
        when the scenario has none: a fair rule is formed once, when the runner is built)."""
        s = validate_scenario(scenario)
        if self.controller not in s.controllers and \
                self.controller in self.experiment.scenario.controllers:
            s.controllers[self.controller] = self.experiment.scenario.controllers[self.controller]
        return s

    def run(self, scenario: Scenario, *, duration_s: float | None = None,
            progress: ProgressCallback | None = None, chunk_s: float = 0.25) -> Run:
        """Simulates ``scenario`` (see ``simulate``) on this runner's diagram."""
        duration = scenario.duration_s if duration_s is None else float(duration_s)
        if not math.isfinite(duration) or duration <= 0:
            raise ValueError(f"duration must be positive; got {duration_s}")
        scenario = self._filled(scenario)
        if structure_key(scenario, self.controller) != self.key:
            raise ValueError("this Runner's diagram does not fit the scenario (it differs in "
                             "more than initial state, friction and payload)")
        experiment = self.experiment
        simulator, integration = _simulator(experiment, scenario)
        context = simulator.get_mutable_context()
        payload = scenario.payload
        attach_at = payload.attach_time_s if payload.mass_kg > 0 else math.inf
        pending = 0.0 < attach_at < duration
        # A paced run returns to Python at least every PACED_CHUNK_WALL_S of wall time, so
        # that a signal is heard while Drake sleeps to keep the pace.
        rate = scenario.simulation.simulator.target_realtime_rate
        if rate > 0:
            chunk_s = min(chunk_s, PACED_CHUNK_WALL_S * rate)
        wall_start = time.perf_counter()
        simulator.Initialize()
        failure = None
        t = 0.0
        while t < duration - 1e-12 and failure is None:
            t = min(t + chunk_s, duration)
            if pending and attach_at <= t:
                pending = False
                failure = _advance(simulator, attach_at)
                if failure:
                    break
                attach_payload(experiment.loop.plant, context, scenario)  # a parameter change between steps
            failure = _advance(simulator, t) or _non_finite(experiment, context)
            if progress is not None:
                progress(context.get_time(), duration)
        wall = time.perf_counter() - wall_start
        run = _collect(experiment, scenario, simulator, duration, wall, failure)
        run.summary.integration = integration.to_dict()
        return run


def simulate(
    scenario: Scenario,
    controller: str = DEFAULT_CONTROLLER,
    *,
    duration_s: float | None = None,
    progress: ProgressCallback | None = None,
    chunk_s: float = 0.25,
) -> Run:
    """Simulates ``scenario`` with the named controller and returns the recorded ``Run``.

    The run stops early, with ``summary.all_finite`` False and ``run.failure`` saying when
    and which signal, if the state goes non-finite or the integrator fails.

    Args:
        scenario: a scenario (see ``load_scenario``).
        controller: a name from the controller registry.
        duration_s: overrides ``scenario.duration_s``.
        progress: called as ``progress(t, duration)`` after each chunk of ``chunk_s``.
    """
    if duration_s is not None and not (math.isfinite(float(duration_s)) and duration_s > 0):
        raise ValueError(f"duration must be positive; got {duration_s}")
    runner = Runner(scenario, controller)
    return runner.run(runner.experiment.scenario, duration_s=duration_s, progress=progress,
                      chunk_s=chunk_s)


def _advance(simulator: Simulator, t: float) -> str | None:
    """Advances to ``t``; the integrator's failure as one line, or None."""
    try:
        simulator.AdvanceTo(t)
    except RuntimeError as error:
        return (f"integration failed at t = {simulator.get_context().get_time():.6g} s: "
                f"{str(error).strip().splitlines()[0]}")
    return None


def _non_finite(experiment: Experiment, context: Context) -> str | None:
    """Names the first non-finite state of the plant or the controller, or None."""
    for system in (experiment.loop.plant, experiment.loop.controller):
        sub = system.GetMyContextFromRoot(context)
        parts = [sub.get_continuous_state_vector().CopyToVector()]
        parts += [sub.get_discrete_state(i).get_value()
                  for i in range(sub.num_discrete_state_groups())]
        x = np.concatenate(parts)
        if not np.all(np.isfinite(x)):
            index = int(np.flatnonzero(~np.isfinite(x))[0])
            return (f"state {index} of {system.get_name()} became non-finite by "
                    f"t = {context.get_time():.6g} s")
    return None


def _collect(experiment: Experiment, scenario: Scenario, simulator: Simulator, duration: float,
             wall: float, failure: str | None) -> Run:
    loop = experiment.loop
    spec = experiment.spec
    context = simulator.get_context()
    n = loop.num_joints
    logs = {name: logger.FindLog(context) for name, logger in loop.loggers.items()}
    # Copies: the logs live in this run's Context, which goes when the Simulator does.
    t = logs["state"].sample_times().copy()
    state = logs["state"].data().T.copy()
    desired = logs["desired_state"].data().T.copy()
    arrays = {
        "q": state[:, :n], "qdot": state[:, n:],
        "q_desired": desired[:, :n], "qdot_desired": desired[:, n:],
        "e1": desired[:, :n] - state[:, :n],
        "u": logs["control"].data().T.copy(),
        "tau": logs["torque"].data().T.copy(),
    }
    for name, log in logs.items():
        if name == "estimated_state":
            arrays["q_measured"] = log.data().T.copy()[:, :n]
            arrays["qdot_measured"] = log.data().T.copy()[:, n:]
        elif name not in ("state", "desired_state", "control", "torque"):
            # The controller's other outputs, as its spec unpacks them.
            arrays.update(spec.unpack(name, log.data().T.copy(), n))
    controller = loop.controller
    switches = (spec.switch_counts(controller, controller.GetMyContextFromRoot(context))
                if spec.switch_counts else None)
    summary, failure = summarize(scenario, experiment.controller_name, t, arrays,
                                 float(context.get_time()), wall, switches, failure)
    integrator = simulator.get_integrator()
    stats = {
        "requested_duration_s": duration,
        "integrator_steps": integrator.get_num_steps_taken(),
        "derivative_evaluations": integrator.get_num_derivative_evaluations(),
        "step_size_rejections": integrator.get_num_step_shrinkages_from_error_control(),
        "smallest_step_s": integrator.get_smallest_adapted_step_size_taken(),
        "largest_step_s": integrator.get_largest_step_size_taken(),
    }
    return Run(summary=summary, t=t, arrays=arrays, stats=stats, failure=failure)


def summarize(scenario: Scenario, controller: str, t: np.ndarray, arrays: dict, end_time: float,
              wall: float, switches, failure: str | None) -> tuple[Summary, str | None]:
    """The ``Summary`` of a recorded run (``arrays`` by ``ARRAY_DOC``'s names, at least ``q``,
    ``qdot``, ``e1``, ``u``, ``tau``) that ended at ``end_time`` after ``wall`` seconds, and the
    failure (``failure``, or what the arrays show: a non-finite signal, an overflowed RMS).
    A driven run (``lab.drive``) is summarised alike."""
    n = arrays["q"].shape[1]
    all_finite = failure is None and all(np.all(np.isfinite(a)) for a in arrays.values())
    if failure is None and not all_finite:
        failure = "a recorded signal became non-finite"
    e1_deg = np.degrees(arrays["e1"])
    tau = arrays["tau"]
    try:
        mask = steady_state_mask(t, scenario.steady_state_from_s)
    except ValueError:  # the run ended before its steady state: no figures to form
        mask = None
        rms_error = rms_torque = np.full(n, np.nan)
    else:
        with np.errstate(over="ignore"):
            rms_error = rms(e1_deg[mask], axis=0)
            rms_torque = rms(tau[mask], axis=0)
        if all_finite and not (np.all(np.isfinite(rms_error))
                               and np.all(np.isfinite(rms_torque))):
            all_finite = False
            failure = "a steady-state RMS overflowed (the signals are finite, their squares not)"
    facts = scenario.model_facts()
    bound = _control_bound(scenario, controller)
    saturated = []
    if bound is not None and mask is not None:
        with np.errstate(invalid="ignore"):
            at_bound = np.abs(arrays["u"][mask]) >= 0.99 * bound
        saturated = [float(v) for v in at_bound.mean(axis=0)]
    summary = Summary(
        controller=controller,
        scenario=scenario.name,
        duration_s=end_time,
        steady_state_from_s=scenario.steady_state_from_s,
        rms_error_deg=_floats(rms_error),
        rms_torque_nm=_floats(rms_torque),
        max_abs_torque_nm=_floats(np.max(np.abs(tau), axis=0)),
        final_abs_error_deg=_floats(np.abs(e1_deg[-1])),
        sign_switch_events=switches,
        wall_time_s=wall,
        real_time_factor=end_time / wall if wall > 0 else math.inf,
        all_finite=bool(all_finite),
        max_abs_control=_floats(np.max(np.abs(arrays["u"]), axis=0)),
        limits_crossed=limits_crossed(t, arrays["q"], arrays["qdot"], facts),
        joint_names=list(facts.joint_names),
        model_notes=list(facts.notes),
        saturated_fraction=saturated,
    )
    return summary, failure


def _control_bound(scenario: Scenario, controller: str):
    """The a-priori bound on the controller's output per joint (its spec's
    ``control_bound``: the saturated RISE law's ``gamma1``, eq. (11)), or None."""
    spec = controller_spec(controller)
    block = scenario.controllers.get(controller)
    if spec.control_bound is None or block is None:
        return None
    bound = np.asarray(spec.control_bound(block), dtype=float)
    return bound if bound.shape == (scenario.num_joints,) else None


def limits_crossed(t: np.ndarray, q: np.ndarray, qdot: np.ndarray, facts) -> list[str]:
    """One line per joint limit of the model (``ModelFacts``) that the recorded ``q`` [rad]
    or ``qdot`` [rad/s] crossed: the joint, the limit, when first and the extreme value."""
    lines = []
    for i, name in enumerate(facts.joint_names):
        for values, limit, side, unit in (
                (q[:, i], facts.position_lower[i], "below", "deg"),
                (q[:, i], facts.position_upper[i], "above", "deg"),
                (np.abs(qdot[:, i]), facts.velocity_limit[i], "above", "deg/s")):
            if not math.isfinite(limit):
                continue
            crossed = values < limit if side == "below" else values > limit
            if np.any(crossed):
                first = int(np.argmax(crossed))
                extreme = values.min() if side == "below" else values.max()
                what = "position" if unit == "deg" else "speed"
                lines.append(f"joint {name!r}: {what} {side} its limit "
                             f"{math.degrees(limit):.4g} {unit} from t = {t[first]:.3f} s "
                             f"(extreme {math.degrees(extreme):.4g} {unit})")
    return lines


def _floats(values) -> list[float]:
    return [float(v) for v in np.asarray(values).reshape(-1)]
