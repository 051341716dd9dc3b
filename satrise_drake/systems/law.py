"""The machinery every tracking controller here shares: ports, and the same law run either
in continuous time or sampled at a fixed period.

A subclass gives its law as two functions of its state ``x`` and the input values: the
state derivative ``f(x, inputs)`` and the control ``g(x, inputs)``.

- ``period = 0``: ``x`` is continuous state; ``control`` is ``g`` evaluated continuously.
- ``period = T > 0``: ``x`` is discrete state, updated at ``t_k = k T`` by the trapezoidal
  rule on the integrand, as in the authors' real-time program,
  ``x_{k+1} = clamp(x_k + T/2 (f_k + f_{k-1}))`` with ``f_k = f(x_k, inputs(t_k))`` (and
  ``f_{-1} = f_0``); then ``u_k = g(x_{k+1}, inputs(t_k))`` is held until ``t_{k+1}``
  (zero-order hold): ``control`` depends on the discrete state only.
"""

import numpy as np
from pydrake.systems.framework import (
    BasicVector,
    Context,
    ContinuousState,
    EventStatus,
    LeafSystem,
    State,
)


class TrackingLaw(LeafSystem):
    """Base of the tracking controllers: ``estimated_state``, ``desired_state`` in,
    ``control`` out, continuous or sampled (see the module docstring)."""

    # Whether ``_law_control`` reads the inputs; a continuous law whose output is a function
    # of its continuous state alone sets this False, so that evaluating ``control`` depends on
    # that state only and does not evaluate the diagram upstream of the inputs.
    _CONTROL_READS_INPUTS = True

    def __init__(self, num_joints: int, x0, *, period: float = 0.0, extra_inputs=()):
        LeafSystem.__init__(self)
        period = float(period)
        if not np.isfinite(period) or period < 0:
            raise ValueError(f"control period must be >= 0 (0 = continuous); got {period}")
        self._n = num_joints
        self._period = period
        x0 = np.asarray(x0, dtype=float)
        self._m = x0.size
        self._estimated_state = self.DeclareVectorInputPort("estimated_state", 2 * num_joints)
        self._desired_state = self.DeclareVectorInputPort("desired_state", 2 * num_joints)
        self._extra_inputs = {name: self.DeclareVectorInputPort(name, size)
                              for name, size in extra_inputs}
        if period == 0.0:
            self.DeclareContinuousState(BasicVector(x0))
            control_prerequisites = (
                {self.all_state_ticket(), self.all_input_ports_ticket()}
                if self._CONTROL_READS_INPUTS else {self.xc_ticket()})
        else:
            self._x_index = self.DeclareDiscreteState(x0)
            self._f_index = self.DeclareDiscreteState(np.zeros(self._m))
            self._u_index = self.DeclareDiscreteState(np.zeros(num_joints))
            self.DeclareInitializationUnrestrictedUpdateEvent(self._InitializeSampled)
            self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._Sample)
            control_prerequisites = {self.xd_ticket()}
        self._control = self.DeclareVectorOutputPort(
            "control", num_joints, self._CalcControl, prerequisites_of_calc=control_prerequisites)

    # ----- for subclasses --------------------------------------------------------------

    def _law_derivative(self, x: np.ndarray, inputs: dict, context: Context) -> np.ndarray:
        raise NotImplementedError

    def _law_control(self, x: np.ndarray, inputs: dict | None) -> np.ndarray:
        """The control at state ``x`` (``inputs`` is None if ``_CONTROL_READS_INPUTS`` is
        False)."""
        raise NotImplementedError

    def _clamp(self, x: np.ndarray) -> np.ndarray:
        """Projects a sampled update back into the state's box (default: no box)."""
        return x


    def _on_sample(self, context: Context, state: State, inputs: dict, x_new: np.ndarray) -> None:
        """Called at each sample after the update (e.g. to count sign changes)."""

    # ----- shared ----------------------------------------------------------------------

    @property
    def num_joints(self) -> int:
        return self._n

    @property
    def period(self) -> float:
        """The control period [s]; 0 for the continuous-time form."""
        return self._period

    @property
    def is_sampled(self) -> bool:
        return self._period > 0

    def get_estimated_state_input_port(self):
        return self._estimated_state

    def get_desired_state_input_port(self):
        return self._desired_state

    def get_control_output_port(self):
        return self._control

    def law_state(self, context: Context) -> np.ndarray:
        """The controller's state x (continuous or discrete), a copy."""
        if self.is_sampled:
            return context.get_discrete_state(self._x_index).CopyToVector()
        return context.get_continuous_state_vector().CopyToVector()

    def set_law_state(self, context: Context, x) -> None:
        if self.is_sampled:
            context.SetDiscreteState(self._x_index, np.asarray(x, dtype=float))
        else:
            context.SetContinuousState(np.asarray(x, dtype=float))

    def _inputs(self, context: Context) -> dict:
        values = {"estimated_state": self._estimated_state.Eval(context),
                  "desired_state": self._desired_state.Eval(context)}
        for name, port in self._extra_inputs.items():
            values[name] = port.Eval(context)
        return values

    def _CalcControl(self, context: Context, output: BasicVector) -> None:
        if self.is_sampled:
            output.SetFromVector(context.get_discrete_state(self._u_index).get_value())
        else:
            inputs = self._inputs(context) if self._CONTROL_READS_INPUTS else None
            output.SetFromVector(self._law_control(self.law_state(context), inputs))

    def DoCalcTimeDerivatives(self, context: Context, derivatives: ContinuousState) -> None:
        if self.is_sampled:
            return  # No continuous state (Drake still calls this override).
        x = context.get_continuous_state_vector().CopyToVector()
        derivatives.get_mutable_vector().SetFromVector(
            self._law_derivative(x, self._inputs(context), context))

    def _InitializeSampled(self, context: Context, state: State) -> EventStatus:
        inputs = self._inputs(context)
        x = self.law_state(context)
        state.get_mutable_discrete_state(self._f_index).SetFromVector(
            self._law_derivative(x, inputs, context))
        state.get_mutable_discrete_state(self._u_index).SetFromVector(self._law_control(x, inputs))
        return EventStatus.Succeeded()

    def _Sample(self, context: Context, state: State) -> EventStatus:
        """One control period: trapezoidal update of x, then the held control."""
        inputs = self._inputs(context)
        x = self.law_state(context)
        f = self._law_derivative(x, inputs, context)
        f_previous = context.get_discrete_state(self._f_index).get_value()
        x_new = self._clamp(x + 0.5 * self._period * (f + f_previous))
        state.get_mutable_discrete_state(self._x_index).SetFromVector(x_new)
        state.get_mutable_discrete_state(self._f_index).SetFromVector(f)
        state.get_mutable_discrete_state(self._u_index).SetFromVector(
            self._law_control(x_new, inputs))
        self._on_sample(context, state, inputs, x_new)
        return EventStatus.Succeeded()
