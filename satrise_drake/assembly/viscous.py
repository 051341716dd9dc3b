"""The viscous terms of a scenario's arm that the law's model lacks: the description's joint
damping (kept by the plant) and the friction's slope (``systems.friction``).

On the joints they act as ``q'' = -M^-1(q) B q' + ...``, ``B = diag(b)``: in each joint's
loop a pole at ``a_i = b_i (M^-1)_ii`` (``viscous_poles``; ``systems.gain_design`` designs
with it), and for the integrator modes that decay at the eigenvalues of ``M^-1 B``
(``runs.integration``).
"""

from __future__ import annotations

import numpy as np

from satrise_drake.assembly.scenario import Scenario
from satrise_drake.assembly.torque_budget import configuration_range

# Configurations a median or a maximum over the trajectory's range is taken over.
RANGE_POINTS = 200


def viscous_coefficients(scenario: Scenario, *, at_rest: bool = True) -> np.ndarray:
    """Per joint, the plant's joint damping plus the friction's slope at rest (``at_rest``:
    its steepest, the Coulomb and Stribeck terms' too) or its viscous part alone [N m
    s/rad]."""
    facts = scenario.model_facts()
    n = facts.num_joints
    damping = np.asarray(facts.damping or [0.0] * n, dtype=float)
    f = scenario.friction.arrays(n)
    slope = f["viscous_nm_s_per_rad"]
    if at_rest:
        slope = slope + (f["stribeck_nm"] * (f["stribeck_fast_s_per_rad"]
                                             - f["stribeck_slow_s_per_rad"])
                         + f["coulomb_nm"] * f["coulomb_sharpness_s_per_rad"])
    return damping + slope


def range_points(scenario: Scenario) -> np.ndarray:
    """About ``RANGE_POINTS`` configurations along the trajectory's range (rows)."""
    points = configuration_range(scenario, draws=0).points
    return points[:: max(1, len(points) // RANGE_POINTS)]


def viscous_poles(scenario: Scenario, plant=None) -> np.ndarray:
    """Per joint, the pole ``a_i = b_i (M^-1)_ii`` its viscous terms put in its loop: ``b_i``
    the description's joint damping plus the friction's viscous part, ``(M^-1)_ii`` the
    median over the trajectory's range [1/s] (``plant``: the arm, if built already)."""
    viscous = viscous_coefficients(scenario, at_rest=False)
    if not np.any(viscous > 0):
        return np.zeros(scenario.num_joints)
    plant = plant if plant is not None else scenario.load_arm()
    context = plant.CreateDefaultContext()
    inverse = []
    for q in range_points(scenario):
        plant.SetPositions(context, q)
        inverse.append(np.diag(np.linalg.inv(plant.CalcMassMatrix(context))))
    return viscous * np.median(np.array(inverse), axis=0)
