"""The benchmark's variants of the paper scenario (30 s, saturated RISE) and their references.

Each variant is run once and measured: wall time, real-time factor, integrator steps,
derivative evaluations, switch events, and its accuracy: the largest deviation of e1 on the
1 ms output grid from a tight-tolerance run of the same equations (its *reference*).

- ``witness``: the continuous law, sgn(e2) a mode flipped by witness functions (the default);
- ``plain``: the continuous law, sgn(e2) evaluated inside the derivative, same settings;
- ``sampled``: the law sampled at 1 kHz (trapezoidal rule, zero-order hold), ideal sensors;
- ``hardware``: the ``paper-experiment-hardware`` scenario, the sampled law behind its sensor
  chain (noise, encoder counts, filtered backward difference);
- ``peer``: the same closed loop as one numpy right-hand side under ``solve_ivp`` (``peer.py``),
  at the loosest of a ladder of tolerances whose accuracy matches the witness variant's.

References: the continuous equations (witness, plain, peer) share one, the witness form at
accuracy 1e-6 and switch resolution 1e-5 s; the sampled law and the hardware scenario have
their own, their plant integrated at accuracy 1e-8. They take minutes, so they are stored
under ``docs/results/bench/reference-*.npz`` with the settings and the scenario they came from, and
recomputed when either changes.
"""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from satrise_drake.assembly.registry import DEFAULT_CONTROLLER
from satrise_drake.assembly.scenario import Scenario, load_scenario
from satrise_drake.bench.peer import run_peer
from satrise_drake.outputs.files import atomic_file
from satrise_drake.runs.simulate import simulate

CONTINUOUS_REFERENCE = {"accuracy": 1e-6, "switch_resolution_s": 1e-5}
SAMPLED_REFERENCE = {"accuracy": 1e-8}
SAMPLED_PERIOD_S = 1e-3
HARDWARE_SCENARIO = "paper-experiment-hardware"
# Drake variants and the reference family each is measured against.
DRAKE_VARIANTS = {"witness": "continuous", "plain": "continuous", "sampled": "sampled",
                  "hardware": "hardware"}
# solve_ivp tolerances tried for the peer, loosest first (atol = rtol / 100 [rad]).
PEER_RTOLS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5)


@dataclass
class Measurement:
    """One variant's figures."""

    variant: str
    description: str
    wall_time_s: float
    real_time_factor: float
    integrator_steps: int
    derivative_evaluations: int
    switch_events: list[int]
    max_e1_deviation_deg: float
    settings: str

    def to_dict(self) -> dict:
        return asdict(self)


def variant_scenario(scenario: Scenario, variant: str) -> Scenario:
    """The scenario as run by a Drake variant (``DRAKE_VARIANTS``); ``hardware`` is the
    hardware scenario, run for as long as ``scenario``."""
    s = copy.deepcopy(scenario)
    if variant == "plain":
        s.controllers[DEFAULT_CONTROLLER].sign_mode = "plain"
    elif variant == "sampled":
        s.control_period_s = SAMPLED_PERIOD_S
    elif variant == "hardware":
        s = load_scenario(HARDWARE_SCENARIO)
        s.duration_s = scenario.duration_s
        s.steady_state_from_s = min(s.steady_state_from_s, scenario.steady_state_from_s)
    elif variant != "witness":
        raise ValueError(f"unknown Drake variant {variant!r}")
    return s


def _fingerprint(scenario: Scenario, settings: dict) -> str:
    """A hash of what the saturated RISE run depends on (not the baselines' gains)."""
    fields = {key: value for key, value in asdict(scenario).items()
              if key not in ("name", "reference_scenario")}
    fields["controllers"] = fields["controllers"].get(DEFAULT_CONTROLLER)
    text = json.dumps({"scenario": fields, "settings": settings}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def reference_e1(scenario: Scenario, family: str, directory: Path, *, log=print) -> np.ndarray:
    """e1 [rad] on the 1 ms grid of the tight reference run of ``family`` (``continuous`` or
    ``sampled``), from ``directory`` if stored for this scenario, else computed and stored."""
    if family == "continuous":
        settings, reference = CONTINUOUS_REFERENCE, variant_scenario(scenario, "witness")
    elif family in ("sampled", "hardware"):
        settings, reference = SAMPLED_REFERENCE, variant_scenario(scenario, family)
    else:
        raise ValueError(f"unknown reference family {family!r}")
    for key, value in settings.items():
        if key == "accuracy":
            reference.simulation.simulator.accuracy = value
        else:
            setattr(reference.simulation, key, value)
    fingerprint = _fingerprint(reference, settings)
    path = Path(directory) / f"reference-{family}.npz"
    if path.exists():
        stored = np.load(path)
        if str(stored["fingerprint"]) == fingerprint:
            return stored["e1"]
        log(f"{path}: made for another scenario or settings; recomputing")
    log(f"computing the {family} reference ({settings}); this takes minutes, once")
    run = simulate(reference)
    if not run.summary.all_finite:
        raise RuntimeError(f"the {family} reference run failed: {run.failure}")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_file(str(path)) as tmp, open(tmp, "wb") as f:
        np.savez_compressed(f, e1=run["e1"], t=run.t, fingerprint=fingerprint,
                            settings=json.dumps(settings), wall_time_s=run.summary.wall_time_s)
    return run["e1"]


def max_deviation_deg(e1: np.ndarray, reference: np.ndarray) -> float:
    """``max |e1 - e1_ref|`` [deg] over the common grid."""
    k = min(len(e1), len(reference))
    return float(np.degrees(np.max(np.abs(e1[:k] - reference[:k]))))


def measure_drake(scenario: Scenario, variant: str, reference: np.ndarray) -> Measurement:
    s = variant_scenario(scenario, variant)
    run = simulate(s)
    if not run.summary.all_finite:
        raise RuntimeError(f"variant {variant!r} failed: {run.failure}")
    sim = s.simulation
    descriptions = {
        "witness": "continuous, sgn(e2) as a mode with witness functions",
        "plain": "continuous, sgn(e2) inside the derivative",
        "sampled": f"sampled at {1 / SAMPLED_PERIOD_S:g} Hz, trapezoidal rule, ZOH",
        "hardware": f"{HARDWARE_SCENARIO}: sampled, encoder counts, noise, filtered velocity",
    }
    drake = sim.simulator
    settings = (f"{drake.integration_scheme}, accuracy {drake.accuracy:g}, "
                f"max step {drake.max_step_size:g} s")
    if variant == "witness":
        settings += f", switch resolution {sim.switch_resolution_s:g} s"
    return Measurement(
        variant=variant, description=descriptions[variant],
        wall_time_s=run.summary.wall_time_s, real_time_factor=run.summary.real_time_factor,
        integrator_steps=int(run.stats["integrator_steps"]),
        derivative_evaluations=int(run.stats["derivative_evaluations"]),
        switch_events=list(run.summary.sign_switch_events),
        max_e1_deviation_deg=max_deviation_deg(run["e1"], reference), settings=settings)


def measure_peer(scenario: Scenario, reference: np.ndarray, target_deg: float, *,
                 rtols=PEER_RTOLS, log=print) -> tuple[Measurement, list[Measurement]]:
    """The peer at each tolerance of ``rtols`` until its deviation is <= ``target_deg``.

    Returns the matched run (or the tightest tried, if none matched) and all runs tried."""

    tried = []
    for rtol in rtols:
        result = run_peer(scenario, rtol=rtol, atol=rtol / 100)
        deviation = max_deviation_deg(result.e1, reference)
        measurement = Measurement(
            variant="peer", description="numpy right-hand side, scipy solve_ivp",
            wall_time_s=result.wall_time_s,
            real_time_factor=scenario.duration_s / result.wall_time_s,
            integrator_steps=result.steps, derivative_evaluations=result.derivative_evaluations,
            switch_events=result.sign_switches, max_e1_deviation_deg=deviation,
            settings=f"RK45, rtol {rtol:g}, atol {rtol / 100:g}")
        tried.append(measurement)
        log(f"  peer rtol {rtol:g}: {result.wall_time_s:.1f} s, deviation {deviation:.3g} deg")
        if deviation <= target_deg:
            return measurement, tried
    return tried[-1], tried
