"""An additive disturbance torque: sinusoids plus a step or a pulse, per joint."""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem


class DisturbanceTorque(LeafSystem):
    """``d_i(t) = A_i sin(w_i t) + B_i [t_0 <= t < t_0 + D]`` [N m], on top of the friction.

    .. pydrake_system::

        name: DisturbanceTorque
        output_ports:
        - generalized_force

    Args:
        sine_amplitude_nm, sine_frequency_rad_s: ``A`` and ``w`` per joint.
        step_amplitude_nm: ``B`` per joint.
        step_start_s: ``t_0``.
        step_duration_s: ``D``; infinite for a step, finite for a pulse.
    """

    def __init__(self, sine_amplitude_nm, sine_frequency_rad_s, step_amplitude_nm,
                 step_start_s: float = 0.0, step_duration_s: float = np.inf):
        LeafSystem.__init__(self)
        arrays = [np.asarray(v, dtype=float) for v in (sine_amplitude_nm, sine_frequency_rad_s,
                                                        step_amplitude_nm)]
        n = arrays[0].size
        for name, array in zip(("sine_amplitude_nm", "sine_frequency_rad_s", "step_amplitude_nm"),
                               arrays):
            if array.shape != (n,) or not np.all(np.isfinite(array)):
                raise ValueError(f"disturbance '{name}' must hold {n} finite numbers")
        if not np.isfinite(step_start_s) or step_start_s < 0 or not step_duration_s > 0:
            raise ValueError("disturbance step needs step_start_s >= 0 and step_duration_s > 0")
        self._a, self._w, self._b = arrays
        self._per_joint = list(zip(*(array.tolist() for array in arrays)))
        self._t0, self._t1 = float(step_start_s), float(step_start_s + step_duration_s)
        self._n = n
        self.DeclareVectorOutputPort("generalized_force", n, self._CalcForce,
                                     prerequisites_of_calc={self.time_ticket()})

    def torque(self, t: float) -> np.ndarray:
        on = 1.0 if self._t0 <= t < self._t1 else 0.0
        return self._a * np.sin(self._w * t) + self._b * on

    def _CalcForce(self, context: Context, output: BasicVector) -> None:
        t = context.get_time()
        on = 1.0 if self._t0 <= t < self._t1 else 0.0
        output.SetFromVector([a * math.sin(w * t) + b * on for a, w, b in self._per_joint])
