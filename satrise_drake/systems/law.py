"""The machinery every tracking controller here shares: ports, and the same law run either
in continuous time or sampled at a fixed period.

A subclass gives its law as two functions of its state ``x`` and the input values: the
state derivative ``f(x, inputs)`` and the control ``g(x, inputs)``.

- ``period = 0``: ``x`` is continuous state; ``control`` is ``g`` evaluated continuously.
- ``period = T > 0``: ``x`` is discrete state, updated at ``t_k = k T`` by the trapezoidal
  rule on the integrand, as in the authors' real-time program,
  ``x_{k+1} = clamp(x_k + T/2 (f_k + f_{k-1}))`` with ``f_k = f(x_k, inputs(t_k))`` (and
  ``f_{-1} = f_0``); then ``u_k = g(x_{k+1}, inputs(t_k))`` is held until ``t_{k+1}``
  (zero-order hold): ``control`` is that held value, a discrete state of its own, so
  Drake reads it without calling back into Python.

Speed. Drake calls these callbacks tens of thousands of times per simulated second, and
from Python each binding call costs about a microsecond, so each Context's inputs and state
are read once, into a cache entry (``_terms``, shared by the derivative, the outputs and the
witnesses), and the law works on Python floats, which for arms of a few joints beat numpy's
per-call overhead several times over.
"""

import numpy as np
from pydrake.common.cpp_template import TemplateClass
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector,
    BasicVector_,
    Context,
    ContinuousState,
    EventStatus,
    LeafSystem_,
    State,
    ValueProducer,
)

from satrise_drake.systems.scalars import SCALARS, math_for


class _TrackingLaw:
    """Base of the tracking controllers: ``estimated_state``, ``desired_state`` in,
    ``control`` out, continuous or sampled (see the module docstring).

    Subclasses give ``_calc_terms`` (what the law needs of one Context, computed once and
    cached; it keeps the inputs it was made from as ``terms.inputs``),
    ``_derivative_from_terms`` and ``_control_from_terms`` (or ``_control_from_state``),
    with the elementary functions of ``self._math``, so that the same code runs on floats
    and, scalar-converted, on ``AutoDiffXd``. A law defined with Drake's ``TemplateSystem``
    over ``TrackingLaw_`` (as the shipped laws are, and ``docs/contributing.md`` shows)
    converts; a plain subclass of ``TrackingLaw`` runs in float only.
    """

    # Whether the control reads the inputs. A continuous law whose output is a function of
    # its continuous state alone sets this False, so that evaluating ``control`` depends on
    # that state only and does not evaluate the diagram upstream of the inputs.
    _CONTROL_READS_INPUTS = True

    def __init__(self, num_joints: int, x0, *, period: float = 0.0, extra_inputs=(),
                 extra_discrete=(), converter=None):
        if converter is None:
            LeafSystem_[self._scalar].__init__(self)
        else:
            LeafSystem_[self._scalar].__init__(self, converter)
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
        # Extra discrete values of the subclass (name, initial values), kept in one group
        # with the sampled law's own: ``_extra_slice(name)`` says where.
        self._extra_layout = {}
        extra_values = []
        offset = 0 if period == 0.0 else 2 * self._m
        for name, values in extra_discrete:
            values = np.asarray(values, dtype=float)
            self._extra_layout[name] = slice(offset, offset + values.size)
            offset += values.size
            extra_values.append(values)
        if period == 0.0:
            self.DeclareContinuousState(BasicVector_[self._scalar](x0))
            law_state_ticket = self.xc_ticket()
            self._discrete_index = (self.DeclareDiscreteState(np.concatenate(extra_values))
                                    if extra_values else None)
        else:
            # [x, f_{k-1}, extra...] in one group, so a sample writes it once; the held
            # control in a group of its own, which the control port outputs directly.
            self._discrete_index = self.DeclareDiscreteState(
                np.concatenate([x0, np.zeros(self._m)] + extra_values))
            self._u_index = self.DeclareDiscreteState(np.zeros(num_joints))
            self.DeclareInitializationUnrestrictedUpdateEvent(self._InitializeSampled)
            self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._Sample)
            # The same sample on demand (``ExecuteForcedEvents``): a driver loop samples
            # once per status it receives (``lab.drive``), without a Simulator's steps.
            self.DeclareForcedUnrestrictedUpdateEvent(self._Sample)
            law_state_ticket = self.xd_ticket()
        self._terms = self.DeclareCacheEntry(
            "the law's terms of this Context", ValueProducer(
                allocate=AbstractValue.Make(None).Clone, calc=self._CalcTerms),
            prerequisites_of_calc={law_state_ticket, self.all_input_ports_ticket()})
        if period == 0.0:
            control_prerequisites = ({law_state_ticket, self.all_input_ports_ticket()}
                                     if self._CONTROL_READS_INPUTS else {law_state_ticket})
            self._control = self.DeclareVectorOutputPort(
                "control", num_joints, self._CalcControl,
                prerequisites_of_calc=control_prerequisites)
        else:
            self._control = self.DeclareStateOutputPort("control", self._u_index)

    # ----- for subclasses --------------------------------------------------------------

    def _calc_terms(self, x: list, estimated: list, desired: list, extra: dict):
        """What the law needs of one Context (any object), from its state and inputs as
        lists of floats; cached per Context."""
        raise NotImplementedError

    def _derivative_from_terms(self, terms, context: Context) -> list:
        """``f``, the state derivative, from the cached terms."""
        raise NotImplementedError

    def _control_from_terms(self, terms) -> list:
        """``g``, the control, from the cached terms."""
        raise NotImplementedError

    def _control_from_state(self, x: list) -> list:
        """The control from the state alone (``_CONTROL_READS_INPUTS`` False)."""
        raise NotImplementedError

    def _control_after_update(self, x_new: list, terms) -> list:
        """The sampled law's held control ``g(x_{k+1}, inputs(t_k))``; ``terms`` are those
        of ``x_k`` and the same inputs (``terms.inputs``)."""
        return self._control_from_terms(self._calc_terms(x_new, *terms.inputs))

    def _clamp(self, x: list) -> list:
        """Projects a sampled update back into the state's box (default: no box)."""
        return x

    def _on_sample(self, terms, extra: np.ndarray) -> None:
        """Called at each sample with that sample's terms and the extra discrete values
        (writable, in ``extra_discrete`` order), e.g. to count sign changes."""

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
            return context.get_discrete_state(self._discrete_index).CopyToVector()[: self._m]
        return context.get_continuous_state_vector().CopyToVector()

    def set_law_state(self, context: Context, x) -> None:
        x = np.asarray(x, dtype=float)
        if self.is_sampled:
            values = context.get_discrete_state(self._discrete_index).CopyToVector()
            values[: self._m] = x
            context.SetDiscreteState(self._discrete_index, values)
        else:
            context.SetContinuousState(x)

    def _extra_values(self, context: Context, name: str) -> np.ndarray:
        """The extra discrete values ``name`` in ``context``, a copy."""
        return context.get_discrete_state(self._discrete_index).CopyToVector()[
            self._extra_layout[name]].copy()

    def _set_extra_values(self, context: Context, name: str, values) -> None:
        all_values = context.get_discrete_state(self._discrete_index).CopyToVector()
        all_values[self._extra_layout[name]] = values
        context.SetDiscreteState(self._discrete_index, all_values)

    def terms(self, context: Context):
        """The law's terms in ``context`` (the cached object ``_calc_terms`` made)."""
        return self._terms.Eval(context)

    def _state_list(self, context: Context) -> list:
        if self._period > 0:
            return context.get_discrete_state(self._discrete_index).CopyToVector()[: self._m].tolist()
        return context.get_continuous_state_vector().CopyToVector().tolist()

    def _CalcTerms(self, context: Context, value: AbstractValue) -> None:
        extra = ({name: port.Eval(context).tolist() for name, port in self._extra_inputs.items()}
                 if self._extra_inputs else {})
        value.set_value(self._calc_terms(self._state_list(context),
                                         self._estimated_state.Eval(context).tolist(),
                                         self._desired_state.Eval(context).tolist(), extra))

    def _CalcControl(self, context: Context, output: BasicVector) -> None:
        if self._CONTROL_READS_INPUTS:
            output.SetFromVector(self._control_from_terms(self._terms.Eval(context)))
        else:
            output.SetFromVector(self._control_from_state(self._state_list(context)))

    def DoCalcTimeDerivatives(self, context: Context, derivatives: ContinuousState) -> None:
        if self._period > 0:
            return  # No continuous state (Drake still calls this override).
        derivatives.get_mutable_vector().SetFromVector(
            self._derivative_from_terms(self._terms.Eval(context), context))

    def _InitializeSampled(self, context: Context, state: State) -> EventStatus:
        terms = self._terms.Eval(context)
        values = state.get_mutable_discrete_state(self._discrete_index)
        all_values = values.CopyToVector()
        all_values[self._m: 2 * self._m] = self._derivative_from_terms(terms, context)
        extra = all_values[2 * self._m:]
        self._on_initialize(terms, extra)
        values.SetFromVector(all_values)
        state.get_mutable_discrete_state(self._u_index).SetFromVector(
            self._control_from_terms(terms))
        return EventStatus.Succeeded()

    def _on_initialize(self, terms, extra: np.ndarray) -> None:
        """Called at initialization of the sampled form (e.g. to set a mode from e2)."""

    def _Sample(self, context: Context, state: State) -> EventStatus:
        """One control period: trapezoidal update of x, then the held control."""
        m, half_period = self._m, 0.5 * self._period
        terms = self._terms.Eval(context)
        f = self._derivative_from_terms(terms, context)
        values = context.get_discrete_state(self._discrete_index).CopyToVector()
        x, f_previous = values[:m].tolist(), values[m: 2 * m].tolist()
        x_new = self._clamp([x[i] + half_period * (f[i] + f_previous[i]) for i in range(m)])
        extra = values[2 * m:].copy()
        self._on_sample(terms, extra)
        state.get_mutable_discrete_state(self._discrete_index).SetFromVector(
            x_new + list(f) + extra.tolist())
        state.get_mutable_discrete_state(self._u_index).SetFromVector(
            self._control_after_update(x_new, terms))
        return EventStatus.Succeeded()


@TemplateClass.define("TrackingLaw_", param_list=[(T,) for T in SCALARS])
def TrackingLaw_(param):
    """``TrackingLaw`` for the scalar type ``T`` of ``SCALARS``."""
    T, = param

    class TrackingLaw(_TrackingLaw, LeafSystem_[T]):
        __doc__ = _TrackingLaw.__doc__
        _scalar = T
        _math = math_for(T)

    return TrackingLaw


TrackingLaw = TrackingLaw_[float]
