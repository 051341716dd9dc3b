"""The saturated RISE controller of Fischer, Kan, Kamalapurkar and Dixon (TAC 2014).

Equations (5)-(8), (11) and (12) of the paper, as a Drake LeafSystem for n joints.
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.systems.framework import (
    BasicVector,
    Context,
    EventStatus,
    State,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from satrise_drake.systems.box import project_derivative
from satrise_drake.systems.gains import SaturatedRiseGains, StateProjection
from satrise_drake.systems.law import TrackingLaw

SIGN_MODES = ("witness", "plain")


class SaturatedRiseController(TrackingLaw):
    r"""The saturated RISE tracking law, eqs. (5)-(8), (11), (12).

    .. pydrake_system::

        name: SaturatedRiseController
        input_ports:
        - estimated_state
        - desired_state
        output_ports:
        - control
        - signals

    ``estimated_state`` is ``[q, q']`` and ``desired_state`` is ``[q_d, q_d']`` (size 2n each).
    ``control`` is ``u = gamma1 Tanh(v)``, eq. (11), so ``|u_i| <= gamma1_i`` always; it is an
    acceleration-level input (section VI applies ``tau = M(q) u``, see ``InertiaShaping``).
    ``signals`` is ``[e1, e2, Tanh(e_f), Tanh(v)]`` (size 4n), eqs. (5), (6).

    The state holds the filter states e_f, eq. (8), and v, eq. (12), in the coordinates of
    ``projection`` (see ``StateProjection``): by default ``Tanh(e_f)`` and ``Tanh(v)``, which
    keeps them finite where the literal equations escape to infinity.

    In continuous time (``period = 0``) the ``sgn(e2)`` of eq. (12) is, with
    ``sign_mode="witness"`` (default), a mode held in the discrete state, flipped by a witness
    function on each ``e2_i`` at its zero crossing, so the right-hand side is smooth between
    events (and checked at each step's start, for a crossing from exactly zero, which a
    Drake witness does not report). With ``sign_mode="plain"`` the sign is evaluated inside
    the derivative; the mode is then only tracked, once per integrator step, to count sign
    changes. Sampled
    (``period > 0``, see ``TrackingLaw``) the sign is that of ``e2`` at each sample, as on
    the hardware, and the states are integrated by the trapezoidal rule and clamped to the
    projection's box. Always ``switch_counts(context)`` gives the sign switches per joint.

    Args:
        gains: per-joint gains (``SaturatedRiseGains``); their length sets n.
        projection: how e_f and v are kept finite (``StateProjection``).
        sign_mode: ``"witness"`` or ``"plain"`` (continuous time only).
        initial_e_f: e_f(0), default 0 (section VI).
        initial_v: v(0), default 0, so that u(0) = 0 (section VI).
        period: 0 for continuous time, else the sampling period [s].
    """

    def __init__(
        self,
        gains: SaturatedRiseGains,
        *,
        projection: StateProjection | None = None,
        sign_mode: str = "witness",
        initial_e_f=None,
        initial_v=None,
        period: float = 0.0,
    ):
        g = gains.arrays()
        n = gains.num_joints
        self._n = n
        self._gains = gains
        self._alpha1, self._alpha2, self._alpha3 = g["alpha1"], g["alpha2"], g["alpha3"]
        self._gamma1, self._gamma2, self._beta = g["gamma1"], g["gamma2"], g["beta"]
        self._projection = (projection or StateProjection()).validate()
        if sign_mode not in SIGN_MODES:
            raise ValueError(f"sign_mode must be one of {SIGN_MODES}; got {sign_mode!r}")
        self._sign_mode = sign_mode
        self._tanh_coordinates = self._projection.coordinates == "tanh"
        bounds = np.array([self._projection.e_f_bound] * n + [self._projection.v_bound] * n)
        # Box on the integrated state, in the integrator's coordinates.
        self._state_bound = np.tanh(bounds) if self._tanh_coordinates else bounds
        self._lower_bound = -self._state_bound
        x0 = self._to_state(self._initial_vector("initial_e_f", initial_e_f),
                            self._initial_vector("initial_v", initial_v))
        TrackingLaw.__init__(self, n, x0, period=period)

        self._sign_index = self.DeclareDiscreteState(np.ones(n))
        self._count_index = self.DeclareDiscreteState(np.zeros(n))
        # The signals do not depend on the held sign: in continuous time only on x_c and the
        # inputs, so the witnesses (which read e2 from here) share one evaluation per Context.
        law_state_ticket = self.xd_ticket() if self.is_sampled else self.xc_ticket()
        self._signals = self.DeclareVectorOutputPort(
            "signals", 4 * n, self._CalcSignals,
            prerequisites_of_calc={law_state_ticket, self.all_input_ports_ticket()})
        self.DeclareInitializationUnrestrictedUpdateEvent(self._InitializeSignMode)
        self._witnesses = []
        if self.is_sampled:
            pass  # The sign is sampled with the law (_on_sample).
        else:
            if sign_mode == "witness":
                for i in range(n):
                    self._witnesses.append(self.MakeWitnessFunction(
                        f"e2[{i}] crosses zero",
                        WitnessFunctionDirection.kCrossesZero,
                        functools.partial(self._e2_component, i),
                        UnrestrictedUpdateEvent(functools.partial(self._OnSignSwitch, i))))
            # Plain form: the count. Witness form: a safety net, since Drake's witness does
            # not trigger when e2_i is exactly zero at the start of a step (for example
            # e2(0) = 0 when the arm starts on the trajectory); the mode is then corrected
            # at the next step's start.
            self.DeclarePerStepUnrestrictedUpdateEvent(self._TrackSign)

    # ----- accessors -------------------------------------------------------------------

    def get_signals_output_port(self):
        return self._signals

    @property
    def gains(self) -> SaturatedRiseGains:
        return self._gains

    @property
    def projection(self) -> StateProjection:
        return self._projection

    @property
    def sign_mode(self) -> str:
        return "sampled" if self.is_sampled else self._sign_mode

    def switch_counts(self, context: Context) -> np.ndarray:
        """Sign switches of each e2_i so far in this Context (ints, one per joint)."""
        return context.get_discrete_state(self._count_index).get_value().astype(int)

    def sign_mode_values(self, context: Context) -> np.ndarray:
        """The sign held for ``sgn(e2)`` of eq. (12), +1 or -1 per joint."""
        return context.get_discrete_state(self._sign_index).get_value().copy()

    def set_sign_mode_values(self, context: Context, signs) -> None:
        """Sets the held sign (normally set from e2 at initialization and by the witnesses)."""
        context.SetDiscreteState(self._sign_index, np.asarray(signs, dtype=float))

    def filter_states(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """``(Tanh(e_f), Tanh(v))`` after projection."""
        s = self._saturated_states(self.law_state(context))
        return s[: self._n], s[self._n:]

    def set_initial_filter_state(self, context: Context, e_f=None, v=None) -> None:
        """Sets e_f and v (defaults 0) in ``context``; may be infinite in tanh coordinates."""
        self.set_law_state(context, self._to_state(self._initial_vector("e_f", e_f),
                                                   self._initial_vector("v", v)))

    # ----- the law ---------------------------------------------------------------------

    def _initial_vector(self, name, value) -> np.ndarray:
        if value is None:
            return np.zeros(self._n)
        array = np.asarray(value, dtype=float).reshape(-1)
        if array.size != self._n or np.any(np.isnan(array)):
            raise ValueError(f"{name} must hold {self._n} numbers; got {value!r}")
        return array

    def _to_state(self, e_f: np.ndarray, v: np.ndarray) -> np.ndarray:
        x = np.concatenate([e_f, v])
        if self._tanh_coordinates:
            x = np.tanh(x)
        return self._clamp(x)

    def _saturated_states(self, x: np.ndarray) -> np.ndarray:
        """``[Tanh(e_f), Tanh(v)]`` from the integrated state, clamped to the box."""
        x = self._clamp(x)
        return x if self._tanh_coordinates else np.tanh(x)

    def _errors(self, inputs: dict, tanh_e_f: np.ndarray):
        """e1, eq. (5), and e2, eq. (6)."""
        n = self._n
        x, xd = inputs["estimated_state"], inputs["desired_state"]
        e1 = xd[:n] - x[:n]
        e2 = (xd[n:] - x[n:]) + self._alpha1 * np.tanh(e1) + tanh_e_f
        return e1, e2

    def _current_e2(self, context: Context) -> np.ndarray:
        """e2 in ``context``, from the (cached) ``signals`` port."""
        return self._signals.Eval(context)[self._n: 2 * self._n]

    def _e2_component(self, i: int, context: Context) -> float:
        return float(self._current_e2(context)[i])

    _CONTROL_READS_INPUTS = False

    def _law_control(self, x: np.ndarray, inputs: dict | None) -> np.ndarray:
        """u = gamma1 Tanh(v), eq. (11)."""
        return self._gamma1 * self._saturated_states(x)[self._n:]

    def _clamp(self, x: np.ndarray) -> np.ndarray:
        """``x`` clamped to the state box (also the sampled update's projection)."""
        return np.minimum(np.maximum(x, self._lower_bound), self._state_bound)

    def _CalcSignals(self, context: Context, output: BasicVector) -> None:
        n = self._n
        s = self._saturated_states(self.law_state(context))
        e1, e2 = self._errors(self._inputs(context), s[:n])
        output.SetFromVector(np.concatenate([e1, e2, s[:n], s[n:]]))

    def _law_derivative(self, x: np.ndarray, inputs: dict, context: Context) -> np.ndarray:
        """The filter (8) and the RISE integrator (12), projected onto the state box."""
        tanh_e_f = self._saturated_states(x)[: self._n]
        e1, e2 = self._errors(inputs, tanh_e_f)
        return self._derivative(x, e1, e2, tanh_e_f, self._sign(context, e2))

    def _sign(self, context: Context, e2: np.ndarray) -> np.ndarray:
        """sgn(e2) of eq. (12): the held mode (witness form) or evaluated (plain, sampled)."""
        if self._sign_mode == "witness" and not self.is_sampled:
            return context.get_discrete_state(self._sign_index).get_value()
        return np.sign(e2)

    def _derivative(self, x, e1, e2, tanh_e_f, sign) -> np.ndarray:
        """Eqs. (8) and (12) at state ``x`` (integrator coordinates), projected."""
        # Eq. (8) without its Cosh^2(e_f) factor: the derivative of Tanh(e_f).
        tanh_e1 = np.tanh(e1)
        g_f = -self._gamma1 * e2 + tanh_e1 - self._gamma2 * tanh_e_f
        # Eq. (12) without its Cosh^2(v) factor: the derivative of Tanh(v).
        # (Cosh^-2(e1) as 1 - Tanh^2(e1): the same value, without overflow for large e1.)
        g_v = (self._alpha2 * np.tanh(e2) + self._alpha3 * e2 + self._beta * sign
               - self._alpha1 * (1.0 - tanh_e1 ** 2) * e2 + self._gamma2 * e2)
        xdot = np.concatenate([g_f, g_v])
        if not self._tanh_coordinates:
            # The Cosh^2 factor at the clamped state: a step that overshot the box must not
            # overflow. Unbounded (the literal law) it does overflow: that is its point.
            with np.errstate(over="ignore", invalid="ignore"):
                xdot = np.cosh(self._clamp(x)) ** 2 * xdot
        return project_derivative(x, xdot, self._lower_bound, self._state_bound)

    # ----- the sign mode ---------------------------------------------------------------

    def DoGetWitnessFunctions(self, context: Context):
        return self._witnesses

    def _InitializeSignMode(self, context: Context, state: State) -> EventStatus:
        e2 = self._current_e2(context)
        state.get_mutable_discrete_state(self._sign_index).SetFromVector(
            np.where(e2 < 0, -1.0, 1.0))
        state.get_mutable_discrete_state(self._count_index).SetFromVector(np.zeros(self._n))
        return EventStatus.Succeeded()

    def _OnSignSwitch(self, i: int, context: Context, event, state: State) -> EventStatus:
        """Witness event: e2_i has crossed zero; hold its new sign.

        Several witnesses may trigger in one step; their handlers run in turn on the same
        ``state``, so each reads and writes the mode there, never from ``context``.
        """
        sign_vector = state.get_mutable_discrete_state(self._sign_index)
        count_vector = state.get_mutable_discrete_state(self._count_index)
        old = sign_vector.GetAtIndex(i)
        e2_i = self._current_e2(context)[i]
        new = float(np.sign(e2_i)) if e2_i != 0.0 else -old
        if new != old:
            sign_vector.SetAtIndex(i, new)
            count_vector.SetAtIndex(i, count_vector.GetAtIndex(i) + 1)
        return EventStatus.Succeeded()

    def _record_sign(self, context: Context, state: State, e2: np.ndarray) -> None:
        """Notes the sign of e2 and counts the joints whose sign changed."""
        old = context.get_discrete_state(self._sign_index).get_value()
        new = np.where(e2 < 0, -1.0, np.where(e2 > 0, 1.0, old))
        changed = new != old
        if np.any(changed):
            counts = context.get_discrete_state(self._count_index).get_value() + changed
            state.get_mutable_discrete_state(self._count_index).SetFromVector(counts)
            state.get_mutable_discrete_state(self._sign_index).SetFromVector(new)

    def _TrackSign(self, context: Context, state: State) -> EventStatus:
        """Once per step: note sign changes of e2 (plain form: the count; witness form: the
        crossings a witness could not see)."""
        self._record_sign(context, state, self._current_e2(context))
        return EventStatus.Succeeded()

    def _on_sample(self, context: Context, state: State, inputs: dict, x_new: np.ndarray) -> None:
        """Sampled form: the sign used at this sample is that of e2_k."""
        s = self._saturated_states(self.law_state(context))
        self._record_sign(context, state, self._errors(inputs, s[: self._n])[1])
