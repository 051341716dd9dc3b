"""How a scenario's loop is integrated: the scenario's own scheme, or an implicit one where the
arm's viscous terms are too fast for it.

A joint's viscous damping ``d`` (the description's ``<dynamics damping>``, kept by the plant)
and the friction's slope at rest (``g1 (g2 - g3) + g4 g5 + g6``, ``systems.friction``;
``assembly.viscous``) act on the joints' velocities as ``q'' = -M^-1(q) B q' + ...``, ``B = diag(d + slope)``: modes that
decay at the eigenvalues of ``M^-1 B``, up to ``lambda_max``. An explicit Runge-Kutta step
``h`` is stable on them only for ``lambda_max h`` below its stability bound on the negative
real axis (``EXPLICIT_BOUNDS``: 2 for RK2, 2.51 for RK3). The witness loop's steps are at
least the switch resolution (``simulation.switch_resolution_s`` is the integrator's minimum
step, so that sign switches are located to it and no finer), which on a light wrist with
Drake-typical damping (``I/d`` below 0.1 ms) is far above that bound: the explicit
integrator is then driven unstable at its minimum step and the run ends in NaN.

``choose_integration`` keeps the scenario's scheme where ``lambda_max * min step`` is within
``STIFF_FRACTION`` of the bound, and otherwise (``simulation.stiffness: auto``) takes Drake's
implicit scheme measured best for the loop (``STIFF_SCHEMES``): for the witness loop
``implicit_euler`` (on a 7-joint arm with wrist time constants of 70 us, at the 0.5 ms
switch resolution: 0.86x real time and within 0.023 deg of a reference at 10 us, where
``runge_kutta3`` at 10 us runs at 0.08x and ``radau3`` strays by degrees), for the sampled
loop ``radau3`` (one step per sample, within 2e-5 deg of the reference, 2.5x real time).
With ``simulation.stiffness: as-given`` such an arm is refused before the run, in one line
naming the joint, its damping and inertia, and the settings to change.

No scheme fits a mode faster than ``MAX_VISCOUS_RATE``: the loop through such a joint needs
gains in proportion (``systems.gain_design``: ``alpha3`` thousands of times its crossover),
and on the TIAGo arm's wrist (1 N m s/rad on 4e-6 kg m^2, 2.5e5 1/s) every scheme tried
fails (``implicit_euler`` and ``radau1`` in Drake's witness isolation, ``radau3`` sampled,
``velocity_implicit_euler`` in NaN), where the xArm 7's (1.4e4 1/s) runs in all. Such an arm
is refused before the design and the run (``check_integrable``), naming the joint, its
damping and its inertia: a real actuator's reflected rotor inertia, which the description
leaves out, is what bounds that mode (``model_options.rotor_inertia_kg_m2`` and
``gear_ratio``), or the joint can be locked.
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass

import numpy as np

from satrise_drake.assembly.scenario import Scenario, SimulationConfig
from satrise_drake.assembly.viscous import range_points, viscous_coefficients

# Stability bounds of Drake's explicit schemes on the negative real axis (|h lambda|).
EXPLICIT_BOUNDS = {"explicit_euler": 2.0, "semi_explicit_euler": 2.0, "runge_kutta2": 2.0,
                   "runge_kutta3": 2.51, "bogacki_shampine3": 2.51, "runge_kutta5": 3.3}
# The implicit scheme for a stiff arm, by loop (see the module docstring).
STIFF_SCHEMES = {"witness": "implicit_euler", "sampled": "radau3"}
# An explicit scheme is kept while lambda_max * its least step is below this fraction of its
# stability bound.
STIFF_FRACTION = 0.5
# The fastest viscous mode integrated at all [1/s] (see the module docstring).
MAX_VISCOUS_RATE = 1.0e5


@dataclass(frozen=True)
class Stiffness:
    """The arm's fastest viscous mode along the trajectory's range."""

    # lambda_max, the largest eigenvalue of M^-1(q) B [1/s] (0: no viscous term).
    rate_per_s: float
    # The joint that mode is mostly on, its viscous coefficient [N m s/rad] and the inertia
    # it acts on there, 1 / (M^-1)_ii [kg m^2].
    joint: str
    viscous: float
    inertia: float

    @property
    def time_constant_s(self) -> float:
        return 1.0 / self.rate_per_s if self.rate_per_s > 0 else math.inf


@dataclass(frozen=True)
class Integration:
    """What a run was integrated with (``summary.json``'s ``integration``)."""

    scheme: str
    # "scenario": the scenario's own scheme; "stiff": an implicit one chosen for the arm.
    choice: str
    # Why, in one line.
    reason: str
    fastest_time_constant_s: float
    joint: str

    def to_dict(self) -> dict:
        data = asdict(self)
        if not math.isfinite(data["fastest_time_constant_s"]):
            data["fastest_time_constant_s"] = None
        return data


def arm_stiffness(scenario: Scenario, plant=None) -> Stiffness:
    """``Stiffness`` of ``scenario``'s arm (``plant``: its plant, if built already)."""
    viscous = viscous_coefficients(scenario)
    facts = scenario.model_facts()
    if not np.any(viscous > 0):
        return Stiffness(0.0, "", 0.0, math.inf)
    plant = plant if plant is not None else scenario.load_arm()
    context = plant.CreateDefaultContext()
    best = (0.0, 0, math.inf)
    for q in range_points(scenario):
        plant.SetPositions(context, q)
        inverse = np.linalg.inv(plant.CalcMassMatrix(context))
        values, vectors = np.linalg.eig(inverse @ np.diag(viscous))
        k = int(np.argmax(values.real))
        if values[k].real > best[0]:
            joint = int(np.argmax(np.abs(vectors[:, k])))
            best = (float(values[k].real), joint, 1.0 / inverse[joint, joint])
    rate, joint, inertia = best
    return Stiffness(rate, facts.joint_names[joint], float(viscous[joint]), float(inertia))


def check_integrable(scenario: Scenario, plant=None) -> Stiffness:
    """The arm's ``Stiffness``, or one line naming the joint whose viscous mode is faster
    than ``MAX_VISCOUS_RATE`` (see the module docstring).

    Raises:
        ValueError: for such a joint.
    """
    stiffness = arm_stiffness(scenario, plant)
    if stiffness.rate_per_s > MAX_VISCOUS_RATE:
        raise ValueError(
            f"joint {stiffness.joint!r}: damping {stiffness.viscous:.3g} N m s/rad on "
            f"{stiffness.inertia:.3g} kg m^2 is a time constant of "
            f"{stiffness.time_constant_s:.2g} s, faster than any scheme here integrates in the "
            f"loop (at most {1 / MAX_VISCOUS_RATE:.2g} s); give its actuator's reflected "
            "inertia (model_options.rotor_inertia_kg_m2 and gear_ratio), or lock it "
            "(model_options.locked_joints)")
    return stiffness


def choose_integration(scenario: Scenario, plant=None, *,
                       loop: str | None = None) -> tuple[SimulationConfig, Integration]:
    """The simulation settings a run of ``scenario`` uses (see the module docstring) and
    what they are; ``loop`` ("witness" or "sampled", ``STIFF_SCHEMES``): the kind of loop,
    by default the scenario's (a robot behind driver messages, its torque held between
    commands, is "sampled").

    Raises:
        ValueError: one line, for a stiff arm with ``simulation.stiffness: as-given``, or
            one no scheme fits (``check_integrable``).
    """
    config = scenario.simulation
    scheme = config.simulator.integration_scheme
    bound = EXPLICIT_BOUNDS.get(scheme)
    loop = loop or ("sampled" if scenario.control_period_s > 0 else "witness")
    stiffness = check_integrable(scenario, plant)
    if bound is None:  # an implicit scheme: stable on any damping
        return config, Integration(scheme, "scenario", "the scenario's scheme",
                                   stiffness.time_constant_s, stiffness.joint)
    least_step = config.switch_resolution_s
    product = stiffness.rate_per_s * least_step
    if product <= STIFF_FRACTION * bound:
        return config, Integration(scheme, "scenario", "the scenario's scheme",
                                   stiffness.time_constant_s, stiffness.joint)
    what = (f"joint {stiffness.joint!r}: viscous {stiffness.viscous:.3g} N m s/rad on "
            f"{stiffness.inertia:.3g} kg m^2, a time constant of "
            f"{stiffness.time_constant_s:.2g} s")
    if config.stiffness != "auto":
        stable = STIFF_FRACTION * bound / stiffness.rate_per_s
        raise ValueError(f"{what}, too fast for {scheme} at its least step of "
                         f"{least_step:g} s (simulation.switch_resolution_s); set "
                         f"simulation.stiffness: auto (an implicit scheme) or "
                         f"simulation.switch_resolution_s at most {stable:.2g}")
    chosen = copy.deepcopy(config)
    chosen.simulator.integration_scheme = STIFF_SCHEMES[loop]
    return chosen, Integration(
        STIFF_SCHEMES[loop], "stiff",
        f"{what}, too fast for {scheme} at its least step of {least_step:g} s",
        stiffness.time_constant_s, stiffness.joint)
