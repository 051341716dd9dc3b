"""The bounds (18) on ``N_d`` and its derivative along a scenario's desired trajectory.

Section V writes the arm as ``x'' = f(x, x') + d + u`` with ``u = M^-1(q) tau`` (eq. (31) and
what follows it), and eq. (15) defines ``N_d = x_d''' - f_d' - d'``, with ``f_d`` and ``d``
evaluated on the desired trajectory. With the inertia shaping ``tau = M_hat(q) u (+
g_hat(q))`` and an exact model, what acts on the joints besides ``u`` is::

    h(q, q', t) = M^-1(q) (-C(q, q') q' + tau_e(q, q') - F(q') - G(q) + g_hat(q) + tau_dist(t))

(Coriolis and centrifugal terms, the plant's own joint force elements ``tau_e``: the
description's joint damping ``-D q'`` and any joint spring, friction, the gravity and the
damping the feedforwards leave, the known disturbance torque), so ``N_d = q_d''' - dh_d/dt`` and ``N_d' = q_d'''' - d^2 h_d/dt^2`` with
``h_d(t) = h(q_d(t), q_d'(t), t)``. ``nd_bounds`` takes ``h_d`` from the simulated plant on a
grid and its time derivatives by central differences, per joint (the gains are diagonal and
each joint is checked with its own bound, as ``check_gain_conditions`` does).

Following the trajectory asks ``u_d = q_d'' - h_d`` of the law (``NdBounds.demand``, its
largest magnitude per joint): since ``|u_i| <= gamma1_i`` (11), a ``gamma1_i`` below it
leaves the joint at its bound, behind its trajectory, whatever the other gains.

Where the bound does not exist it is infinite, and ``NdBounds.reasons`` says why: a waypoint
spline's third derivative steps (``q_d''''`` is not bounded), a step disturbance jumps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.tree import MultibodyForces

from satrise_drake.assembly.arm import joint_damping
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.systems.disturbance import disturbance_arrays
from satrise_drake.systems.friction import friction_torque
from satrise_drake.systems.trajectory import DesiredTrajectory


@dataclass(frozen=True)
class NdBounds:
    """``zeta_Nd1``, ``zeta_Nd2`` of (18) per joint [rad/s^3, rad/s^4] (inf: no bound)."""

    zeta_nd1: np.ndarray
    zeta_nd2: np.ndarray
    reasons: list[str] = field(default_factory=list)
    # max_t |q_d'' - h_d| per joint [rad/s^2]: the acceleration the trajectory asks of the
    # law (see the module docstring).
    demand: np.ndarray = field(default_factory=lambda: np.zeros(0))


def nd_bounds(scenario: Scenario, *, step_s: float = 1e-3, margin: float = 0.02) -> NdBounds:
    """``sup |N_d,i|`` and ``sup |N_d,i'|`` over the run of ``scenario`` (see the module
    docstring), enlarged by ``margin`` (relative) for what the grid misses."""
    trajectory = DesiredTrajectory(scenario.trajectory)
    times = np.arange(-2 * step_s, scenario.duration_s + 3 * step_s, step_s)
    d = trajectory.derivatives_at(np.maximum(times, 0.0))
    plant = scenario.load_arm()
    model = scenario.load_arm(controller=True)
    context, model_context = plant.CreateDefaultContext(), model.CreateDefaultContext()
    model_damping = joint_damping(model)
    n = plant.num_velocities()
    friction = scenario.friction.arrays(n)
    amplitude, frequency, phase, step = disturbance_arrays(
        n, scenario.disturbance.sine_amplitude_nm, scenario.disturbance.sine_frequency_rad_s,
        scenario.disturbance.step_amplitude_nm, scenario.disturbance.step_start_s,
        scenario.disturbance.step_duration_s, scenario.disturbance.sine_phase_rad)
    h = np.zeros((times.size, n))
    elements = MultibodyForces(plant)
    for k, t in enumerate(times):
        q, qd = d[k, 0], d[k, 1]
        plant.SetPositions(context, q)
        plant.SetVelocities(context, qd)
        elements.SetZero()
        # The joints' damping and springs (Drake's force elements; gravity comes apart).
        plant.CalcForceElementsContribution(context, elements)
        force = (-plant.CalcBiasTerm(context) - friction_torque(friction, qd)
                 + elements.generalized_forces()
                 + plant.CalcGravityGeneralizedForces(context)
                 + amplitude * np.sin(frequency * t + phase))
        if scenario.gravity_feedforward:
            model.SetPositions(model_context, q)
            force -= scenario.controller_inertia_scale * model.CalcGravityGeneralizedForces(
                model_context)
        if scenario.damping_feedforward:
            force += model_damping * qd
        h[k] = np.linalg.solve(plant.CalcMassMatrix(context), force)
    h1 = (h[2:] - h[:-2]) / (2 * step_s)
    h2 = (h[2:] - 2 * h[1:-1] + h[:-2]) / step_s ** 2
    inside = slice(1, -1)  # the grid points with both neighbours
    keep = times[inside] >= 0.0
    nd1 = np.abs(d[inside, 3][keep] - h1[keep]).max(axis=0)
    nd2 = np.abs(d[inside, 4][keep] - h2[keep]).max(axis=0)
    demand = np.abs(d[:, 2] - h)[times >= 0.0].max(axis=0)
    reasons = []
    if trajectory.smooth_order < 4:
        nd2 = np.full(n, np.inf)
        reasons.append("the waypoint spline's third derivative steps at its waypoints, so "
                       "N_d' is not bounded (Assumption 2 holds only between waypoints)")
    if np.any(step != 0):
        nd1, nd2 = np.full(n, np.inf), np.full(n, np.inf)
        reasons.append("the step disturbance jumps, so N_d is not bounded (Assumption 1)")
    return NdBounds((1 + margin) * nd1, (1 + margin) * nd2, reasons, (1 + margin) * demand)
