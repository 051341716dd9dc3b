"""An additive disturbance torque: sinusoids plus a step or a pulse, per joint."""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.systems.per_joint import describe
from satrise_drake.systems.scalars import SCALARS, math_for


def disturbance_arrays(num_joints: int, sine_amplitude_nm=(), sine_frequency_rad_s=(),
                       step_amplitude_nm=(), step_start_s: float = 0.0,
                       step_duration_s: float = np.inf,
                       sine_phase_rad=()) -> tuple[np.ndarray, ...]:
    """``(A, w, phi, B)`` per joint, checked; an empty list means none (zeros). The sine needs
    its amplitude and frequency both or neither; its phase is optional (empty: zero phase), and
    given only with them.

    Raises:
        ValueError: one line naming the first bad field.
    """
    if bool(len(sine_amplitude_nm)) != bool(len(sine_frequency_rad_s)):
        raise ValueError("disturbance needs both sine_amplitude_nm and sine_frequency_rad_s, "
                         "or neither")
    if len(sine_phase_rad) and not len(sine_amplitude_nm):
        raise ValueError("disturbance 'sine_phase_rad' is the phase of a sine: give "
                         "sine_amplitude_nm and sine_frequency_rad_s too, or no phase")
    arrays = []
    for name, value in (("sine_amplitude_nm", sine_amplitude_nm),
                        ("sine_frequency_rad_s", sine_frequency_rad_s),
                        ("sine_phase_rad", sine_phase_rad),
                        ("step_amplitude_nm", step_amplitude_nm)):
        array = np.asarray(value, dtype=float) if len(value) else np.zeros(num_joints)
        if array.shape != (num_joints,) or not np.all(np.isfinite(array)):
            raise ValueError(f"disturbance '{name}' must hold {num_joints} finite numbers; "
                             f"got {describe(list(value))}")
        arrays.append(array)
    if not (math.isfinite(step_start_s) and step_start_s >= 0 and step_duration_s > 0):
        raise ValueError("disturbance needs step_start_s >= 0 and step_duration_s > 0")
    return tuple(arrays)


class _DisturbanceTorque:
    """``d_i(t) = A_i sin(w_i t + phi_i) + B_i [t_0 <= t < t_0 + D]`` [N m], on top of the
    friction (``phi_i = pi/2``: a cosine).

    .. pydrake_system::

        name: DisturbanceTorque
        output_ports:
        - generalized_force

    Args:
        sine_amplitude_nm, sine_frequency_rad_s: ``A`` and ``w`` per joint.
        sine_phase_rad: ``phi`` per joint [rad]; empty for zero phase.
        step_amplitude_nm: ``B`` per joint.
        step_start_s: ``t_0``.
        step_duration_s: ``D``; infinite for a step, finite for a pulse.
        num_joints: n; by default the length of ``sine_amplitude_nm`` (or of the step's).
        (Empty lists mean none; see ``disturbance_arrays``.)
    """

    def _construct(self, sine_amplitude_nm=(), sine_frequency_rad_s=(), step_amplitude_nm=(),
                   step_start_s: float = 0.0, step_duration_s: float = np.inf, *,
                   sine_phase_rad=(), num_joints: int | None = None, converter=None):
        LeafSystem_[self._scalar].__init__(self, converter)
        self._arguments = (sine_amplitude_nm, sine_frequency_rad_s, step_amplitude_nm,
                           step_start_s, step_duration_s, sine_phase_rad, num_joints)
        n = num_joints or len(sine_amplitude_nm) or len(step_amplitude_nm)
        arrays = disturbance_arrays(n, sine_amplitude_nm, sine_frequency_rad_s, step_amplitude_nm,
                                    step_start_s, step_duration_s, sine_phase_rad)
        self._a, self._w, self._phi, self._b = arrays
        self._per_joint = list(zip(*(array.tolist() for array in arrays)))
        self._t0, self._t1 = float(step_start_s), float(step_start_s + step_duration_s)
        self._n = n
        self.DeclareVectorOutputPort("generalized_force", n, self._CalcForce,
                                     prerequisites_of_calc={self.time_ticket()})

    def _values(self, t, sin) -> list:
        """``d_i(t)`` per joint, with the ``sin`` of the time's scalar type."""
        on = 1.0 if self._t0 <= t < self._t1 else 0.0
        return [a * sin(w * t + phi) + b * on for a, w, phi, b in self._per_joint]

    def torque(self, t: float) -> np.ndarray:
        """``d(t)`` [N m], what ``generalized_force`` outputs at ``t``."""
        return np.array(self._values(float(t), math.sin))

    def _CalcForce(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._values(context.get_time(), self._math.sin))


@TemplateSystem.define("DisturbanceTorque_", T_list=SCALARS)
def DisturbanceTorque_(T):
    """``DisturbanceTorque`` for the scalar type ``T`` of ``SCALARS``."""

    class DisturbanceTorque(_DisturbanceTorque, LeafSystem_[T]):
        __doc__ = _DisturbanceTorque.__doc__
        _scalar = T
        _math = math_for(T)
        _construct = _DisturbanceTorque._construct

        def _construct_copy(self, other, converter=None):
            *arguments, sine_phase_rad, num_joints = other._arguments
            _DisturbanceTorque._construct(self, *arguments, sine_phase_rad=sine_phase_rad,
                                          num_joints=num_joints, converter=converter)

    return DisturbanceTorque


DisturbanceTorque = DisturbanceTorque_[None]
