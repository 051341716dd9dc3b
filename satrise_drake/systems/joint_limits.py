"""Joint position limits for a continuous-time plant, as penalty forces.

Drake's continuous ``MultibodyPlant`` does not enforce its joints' position limits (a
discrete one does, as constraints); a discrete plant at the robot's 1 ms period changes the
arm's dynamics (measured on the Panda: the steady-state tracking error 50-70 % larger than
the continuous plant's), so the robot stand-in keeps the continuous plant and adds this
force element: inside the limits it is zero, so the arm is the one ``simulate`` integrates;
past a limit, a one-sided spring and damper on that joint, ``tau_i = -m_i w^2 d_i - 2 m_i w
qdot_i`` (never pulling towards the limit), ``d_i`` the penetration and ``m_i`` the joint's
own inertia ``M_ii``, critically damped with the natural frequency ``w`` (a period of
``natural_period_s``): the stop of a penalty contact, as Drake's discrete TAMSI solver
models a joint limit.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem


class JointLimits(LeafSystem):
    """Penalty forces at the joints' position limits (module docstring).

    .. pydrake_system::

        name: JointLimits
        input_ports:
        - state
        output_ports:
        - generalized_force
    """

    def __init__(self, lower, upper, inertia, natural_period_s: float):
        LeafSystem.__init__(self)
        lower, upper = (np.asarray(v, dtype=float) for v in (lower, upper))
        inertia = np.asarray(inertia, dtype=float)
        n = lower.size
        if upper.shape != (n,) or inertia.shape != (n,) or not np.all(inertia > 0):
            raise ValueError("joint limits need lower, upper and positive inertias per joint")
        if not (math.isfinite(natural_period_s) and natural_period_s > 0):
            raise ValueError(f"the limits' natural period must be positive; got "
                             f"{natural_period_s}")
        w = 2 * math.pi / natural_period_s
        self._n = n
        # As Python floats: the force is evaluated at every derivative of the robot.
        self._joints = [(i, float(lower[i]), float(upper[i]), float(inertia[i] * w * w),
                         float(2 * inertia[i] * w))
                        for i in range(n) if math.isfinite(lower[i]) or math.isfinite(upper[i])]
        self.DeclareVectorInputPort("state", 2 * n)
        self.DeclareVectorOutputPort("generalized_force", n, self._CalcForce)

    def get_state_input_port(self):
        return self.get_input_port(0)

    def get_generalized_force_output_port(self):
        return self.get_output_port(0)

    def _CalcForce(self, context: Context, output: BasicVector) -> None:
        x = self.get_input_port(0).Eval(context)
        n = self._n
        tau = [0.0] * n
        for i, low, high, k, d in self._joints:
            q, v = x[i], x[n + i]
            if q > high:
                tau[i] = min(0.0, -k * (q - high) - d * v)
            elif q < low:
                tau[i] = max(0.0, -k * (q - low) - d * v)
        output.SetFromVector(tau)


def joint_limits_of(plant, context, natural_period_s: float) -> JointLimits | None:
    """``JointLimits`` from ``plant``'s position limits, each joint's inertia ``M_ii`` at the
    pose in ``context`` (the plant's own); None where no joint has a finite limit (nothing to
    evaluate at every derivative)."""
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    if not (np.any(np.isfinite(lower)) or np.any(np.isfinite(upper))):
        return None
    inertia = np.diag(plant.CalcMassMatrix(context)).copy()
    return JointLimits(lower, upper, inertia, natural_period_s)
