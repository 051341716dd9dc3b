"""Joint position limits for a continuous-time plant, as penalty forces.

Drake's continuous ``MultibodyPlant`` does not enforce its joints' position limits (a
discrete one does, as constraints); a discrete plant at the robot's 1 ms period changes the
arm's dynamics (measured on the Panda in lockstep over 4 s: joint 2's steady-state RMS error
0.048 deg continuous, 0.079 discrete), so the robot stand-in keeps the continuous plant and
adds this force element: inside the limits it is zero, so the arm is the one ``simulate``
integrates; past a limit, a one-sided spring and damper on that joint,
``tau_i = -m_i w^2 d_i - 2 m_i w qdot_i`` (never pulling towards the limit), ``d_i`` the
penetration and ``m_i`` the joint's own inertia ``M_ii``, critically damped with the
natural frequency ``w`` (a period of ``natural_period_s``): the stop of a penalty contact,
as Drake's discrete TAMSI solver models a joint limit.

It is evaluated at every derivative of the robot, so it is a Drake ``SymbolicVectorSystem``
(``systems.expressions``), evaluated in C++: as a Python system, calling back into Python
cost the Panda's robot 60-100 us per 1 ms period.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.symbolic import Variable, if_then_else, max, min

from satrise_drake.systems.expressions import expression_system


def joint_limits(lower, upper, inertia, natural_period_s: float):
    """The penalty forces (module docstring) as a system with one input, the plant's state
    ``[q, v]``, and one output, the generalized force; None where no joint has a finite
    limit (nothing to evaluate at every derivative).

    Raises:
        ValueError: sizes that differ, an inertia that is not positive, a period that is not.
    """
    lower, upper = (np.asarray(v, dtype=float) for v in (lower, upper))
    inertia = np.asarray(inertia, dtype=float)
    n = lower.size
    if upper.shape != (n,) or inertia.shape != (n,) or not np.all(inertia > 0):
        raise ValueError("joint limits need lower, upper and positive inertias per joint")
    if not (math.isfinite(natural_period_s) and natural_period_s > 0):
        raise ValueError(f"the limits' natural period must be positive; got "
                         f"{natural_period_s}")
    if not (np.any(np.isfinite(lower)) or np.any(np.isfinite(upper))):
        return None
    w = 2 * math.pi / natural_period_s
    q = [Variable(f"q{i}") for i in range(n)]
    v = [Variable(f"v{i}") for i in range(n)]
    forces = []
    for i in range(n):
        k, d = float(inertia[i] * w * w), float(2 * inertia[i] * w)
        force = 0.0 * q[i]
        if math.isfinite(lower[i]):
            force = if_then_else(q[i] < lower[i], max(0.0, -k * (q[i] - lower[i]) - d * v[i]),
                                 force)
        if math.isfinite(upper[i]):
            force = if_then_else(q[i] > upper[i], min(0.0, -k * (q[i] - upper[i]) - d * v[i]),
                                 force)
        forces.append(force)
    return expression_system(outputs=forces, inputs=q + v, name="joint_limits")


def joint_limits_of(plant, context, natural_period_s: float):
    """``joint_limits`` from ``plant``'s position limits, each joint's inertia ``M_ii`` at the
    pose in ``context`` (the plant's own)."""
    inertia = np.diag(plant.CalcMassMatrix(context)).copy()
    return joint_limits(plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits(),
                        inertia, natural_period_s)
