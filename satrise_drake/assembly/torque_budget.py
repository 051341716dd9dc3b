"""What ``tau = M_hat(q) u + g_hat(q)`` can ask of the actuators, and the ``gamma1`` that
keeps it within their limits.

With the saturated RISE law's bound ``|u_j| <= gamma1_j`` (eq. (11)) the torque the loop
commands is bounded by ``|tau_i| <= sum_j max_q |M_hat_ij(q)| gamma1_j + max_q |g_hat_i(q)| +
D_hat_i max_t |q_d,i'(t)|`` (footnote 9, with the gravity and damping feedforwards where the
scenario has them), the maxima over the configurations the arm
passes through: here the box the desired trajectory and the initial position span (within
the joints' limits), sampled densely (the path itself every millisecond, the box's corners
and seeded draws inside it). ``propose_gamma1`` gives the largest ``gamma1`` of a fixed
shape that keeps that bound within the limits.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.arm import joint_damping
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.systems.trajectory import DesiredTrajectory

# Seeded draws inside the box, besides the path and the corners.
BOX_DRAWS = 4000
# The box's corners are all used up to this many joints (2^n of them).
MAX_CORNER_JOINTS = 10


@dataclass(frozen=True)
class ConfigurationRange:
    """The configurations a torque bound is taken over [rad]: ``points`` (rows), within the
    box ``[lower, upper]`` per joint."""

    lower: np.ndarray
    upper: np.ndarray
    points: np.ndarray


def configuration_range(scenario: Scenario, *, draws: int = BOX_DRAWS,
                        step_s: float = 1e-3, seed: int = 0) -> ConfigurationRange:
    """The box that ``scenario``'s desired trajectory over its run and its initial position
    span, clipped to the model's joint limits, and points that sample it densely."""
    facts = scenario.model_facts()
    times = np.append(np.arange(0.0, scenario.duration_s, step_s), scenario.duration_s)
    path = DesiredTrajectory(scenario.trajectory).derivatives_at(times, 0)[:, 0, :]
    start = np.radians(np.asarray(scenario.initial_position_deg, dtype=float))
    lower = np.maximum(np.minimum(path.min(axis=0), start), facts.position_lower)
    upper = np.minimum(np.maximum(path.max(axis=0), start), facts.position_upper)
    n = lower.size
    parts = [path, start[None, :]]
    if n <= MAX_CORNER_JOINTS:
        parts.append(np.array(list(itertools.product(*zip(lower, upper)))))
    parts.append(np.random.default_rng(seed).uniform(lower, upper, size=(draws, n)))
    return ConfigurationRange(lower, upper, np.vstack(parts))


@dataclass(frozen=True)
class TorqueBudget:
    """``max_q |M_hat_ij(q)|`` and ``max_q |g_hat_i(q)|`` over a ``ConfigurationRange``."""

    mass_abs_max: np.ndarray  # (n, n) [kg m^2]
    gravity_abs_max: np.ndarray  # (n,) [N m]; zeros without the feedforward
    # The largest |(M_hat^-1 g)_i| [rad/s^2]: the acceleration gravity asks of a law
    # without feedforward (informative with it).
    gravity_acceleration_max: np.ndarray
    # D_hat_i max_t |q_d,i'| [N m]: the damping feedforward's largest torque; zeros without.
    damping_abs_max: np.ndarray | None = None

    @property
    def feedforward_abs_max(self) -> np.ndarray:
        """The feedforwards' largest torque per joint, gravity and damping [N m]."""
        damping = 0.0 if self.damping_abs_max is None else self.damping_abs_max
        return self.gravity_abs_max + damping

    def bound(self, gamma1) -> np.ndarray:
        """``sum_j max|M_hat_ij| gamma1_j + max|g_hat_i| + max|D_hat_i q_d,i'|`` per joint
        [N m]."""
        return self.mass_abs_max @ np.asarray(gamma1, dtype=float) + self.feedforward_abs_max


def torque_budget(scenario: Scenario, points: np.ndarray | None = None) -> TorqueBudget:
    """The ``TorqueBudget`` of ``scenario``'s controller model (``M_hat`` with the
    scenario's ``controller_inertia_scale``; ``g_hat`` counted when the scenario has
    ``gravity_feedforward``) over ``points`` (default ``configuration_range``)."""
    if points is None:
        points = configuration_range(scenario).points
    plant = scenario.load_arm(controller=True)
    context = plant.CreateDefaultContext()
    n = plant.num_velocities()
    scale = scenario.controller_inertia_scale
    mass = np.zeros((n, n))
    gravity = np.zeros(n)
    acceleration = np.zeros(n)
    for q in points:
        plant.SetPositions(context, q)
        m = scale * plant.CalcMassMatrix(context)
        g = -scale * plant.CalcGravityGeneralizedForces(context)
        np.maximum(mass, np.abs(m), out=mass)
        np.maximum(gravity, np.abs(g), out=gravity)
        np.maximum(acceleration, np.abs(np.linalg.solve(m, g)), out=acceleration)
    damping = np.zeros(n)
    if scenario.damping_feedforward:
        times = np.append(np.arange(0.0, scenario.duration_s, 1e-3), scenario.duration_s)
        speed = np.abs(DesiredTrajectory(scenario.trajectory).derivatives_at(times, 1)[:, 1, :])
        damping = joint_damping(plant) * speed.max(axis=0)
    return TorqueBudget(mass, gravity if scenario.gravity_feedforward else np.zeros(n),
                        acceleration, damping)


def propose_gamma1(budget: TorqueBudget, limits, *, reserve: float = 0.05,
                   fixed: dict[int, float] | None = None,
                   names: list[str] | None = None) -> np.ndarray:
    """The largest ``gamma1`` of the shape ``a_j = (L_j - G_j) / max|M_hat_jj|`` (each joint
    its own budget over its own inertia) with ``budget.bound(gamma1) <= L``, where ``L`` are
    the ``limits`` less ``reserve`` (a fraction kept for what the model leaves out) and
    ``G = max|g_hat|``: ``gamma1 = c a`` with ``c = min_i (L_i - G_i) / sum_j max|M_hat_ij|
    a_j``. The joints of ``fixed`` (index -> gamma1) keep theirs, and the others share what
    they leave.

    Raises:
        ValueError: one line naming the joint whose gravity torque leaves nothing of its
            limit.
    """
    fixed = fixed or {}
    usable = np.asarray(limits, dtype=float) * (1.0 - reserve)
    room = usable - budget.feedforward_abs_max
    for i, left in enumerate(room):
        if left <= 0:
            raise ValueError(f"joint {names[i] if names else i + 1!r}: the feedforwards "
                             f"(gravity, damping) take up to "
                             f"{budget.feedforward_abs_max[i]:.4g} N m over the trajectory's "
                             f"range, which leaves nothing of its limit {usable[i]:.4g} N m "
                             "less the reserve; move or slow the trajectory or raise the limit")
    gamma1 = np.zeros(room.size)
    for j, value in fixed.items():
        gamma1[j] = value
    free = np.array([j not in fixed for j in range(room.size)])
    shape = np.where(free, room / np.diag(budget.mass_abs_max), 0.0)
    left = room - budget.mass_abs_max @ gamma1
    if not free.any():
        return gamma1
    scale = float(np.min(left / (budget.mass_abs_max @ shape)))
    return gamma1 + scale * shape
