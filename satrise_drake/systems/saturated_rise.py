"""The saturated RISE controller of Fischer, Kan, Kamalapurkar and Dixon (TAC 2014).

Equations (5)-(8), (11) and (12) of the paper, as a Drake LeafSystem for n joints.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from pydrake.systems.framework import (
    Context,
    EventStatus,
    State,
    UnrestrictedUpdateEvent_,
    WitnessFunctionDirection,
)
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.systems.box import project_derivative
from satrise_drake.systems.gains import SaturatedRiseGains, StateProjection
from satrise_drake.systems.law import TrackingLaw_
from satrise_drake.systems.scalars import SCALARS

SIGN_MODES = ("witness", "plain")
# The layout of the ``signals`` output: these four, n entries each.
SIGNALS = ("e1", "e2", "tanh_e_f", "tanh_v")


def check_sign_mode(sign_mode: str) -> str:
    """``sign_mode`` if it is one of ``SIGN_MODES``; else a one-line ValueError."""
    if sign_mode not in SIGN_MODES:
        raise ValueError(f"sign_mode must be one of {', '.join(SIGN_MODES)}; got {sign_mode!r}")
    return sign_mode


def initial_filter_vector(name: str, value, num_joints: int) -> list:
    """An initial e_f or v, one number per joint (not NaN; infinite is allowed in tanh
    coordinates); None or empty means zeros."""
    if value is None or (np.ndim(value) > 0 and len(value) == 0):
        return [0.0] * num_joints
    try:
        array = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        array = None
    if array is None or array.size != num_joints or np.any(np.isnan(array)):
        raise ValueError(f"{name} must hold {num_joints} numbers; got {value!r}")
    return array.tolist()

# What a witness reports for an e2_i that is exactly zero: the smallest double on the side
# of the held sign, so that "crossed" always means "strictly on the other side".
_TIE = 5e-324
# cosh(x) overflows a double for |x| above about 710.5; the literal law (raw coordinates,
# no bounds) is meant to reach that and go non-finite, not to raise.
_COSH_LIMIT = 710.0


class RiseTerms:
    """What the law needs of one Context: eqs. (5), (6) and the saturated filter states."""

    __slots__ = ("e1", "e2", "inputs", "s", "tanh_e1", "x")

    def __init__(self, e1, e2, tanh_e1, s, x, inputs):
        self.e1 = e1            # eq. (5), per joint
        self.e2 = e2            # eq. (6), per joint
        self.tanh_e1 = tanh_e1  # Tanh(e1)
        self.s = s              # [Tanh(e_f), Tanh(v)], from the state clamped to its box
        self.x = x              # the integrator's state (coordinates of the projection)
        self.inputs = inputs    # (estimated_state, desired_state, extra) they came from


class _SaturatedRise:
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
    ``signals`` is ``[e1, e2, Tanh(e_f), Tanh(v)]`` (``SIGNALS``, size 4n), eqs. (5), (6).

    The state holds the filter states e_f, eq. (8), and v, eq. (12), in the coordinates of
    ``projection`` (see ``StateProjection``): by default ``Tanh(e_f)`` and ``Tanh(v)``, which
    keeps them finite where the literal equations escape to infinity.

    In continuous time (``period = 0``) the ``sgn(e2)`` of eq. (12) is, with
    ``sign_mode="witness"`` (default), a mode held in the discrete state, flipped by a witness
    function on each ``e2_i`` at its zero crossing, so the right-hand side is smooth between
    events. A witness reports an ``e2_i`` that is exactly zero on the side of the held sign,
    so a crossing is always a strict change of side and the mode, set from ``e2`` at
    initialization, always agrees with it at the start of a step (no per-step check is
    needed, even when the arm starts on the trajectory with ``e2(0) = 0``). With
    ``sign_mode="plain"`` the sign is evaluated inside the derivative; the mode is then only
    tracked, once per integrator step, to count sign changes. Sampled (``period > 0``, see
    ``TrackingLaw``) the sign is that of ``e2`` at each sample, as on the hardware, and the
    states are integrated by the trapezoidal rule and clamped to the projection's box.
    Always ``switch_counts(context)`` gives the sign switches per joint.

    One Context's ``e1``, ``e2`` and saturated states are computed once (``terms``) and
    shared by the derivative, ``signals`` and the witnesses; ``control`` reads the state
    alone, so it never evaluates the diagram upstream of the inputs.

    Args:
        gains: per-joint gains (``SaturatedRiseGains``); their length sets n.
        projection: how e_f and v are kept finite (``StateProjection``).
        sign_mode: ``"witness"`` or ``"plain"`` (continuous time only).
        initial_e_f: e_f(0), default 0 (section VI).
        initial_v: v(0), default 0, so that u(0) = 0 (section VI).
        period: 0 for continuous time, else the sampling period [s].

    ``SaturatedRiseController_[AutoDiffXd]`` is the same law on ``AutoDiffXd`` (Drake's
    scalar conversion makes it, e.g. ``ToAutoDiffXd`` of a diagram holding the law).
    """

    _CONTROL_READS_INPUTS = False

    def _construct(
        self,
        gains: SaturatedRiseGains,
        *,
        projection: StateProjection | None = None,
        sign_mode: str = "witness",
        initial_e_f=None,
        initial_v=None,
        period: float = 0.0,
        converter=None,
    ):
        if not isinstance(gains, SaturatedRiseGains):
            raise TypeError(f"gains must be SaturatedRiseGains; got {type(gains).__name__}")
        g = gains.arrays()
        n = gains.num_joints
        self._n = n
        self._gains = gains
        self._alpha1, self._alpha2, self._alpha3 = (g[k].tolist() for k in ("alpha1", "alpha2",
                                                                            "alpha3"))
        self._gamma1, self._gamma2, self._beta = (g[k].tolist() for k in ("gamma1", "gamma2",
                                                                         "beta"))
        self._projection = (projection or StateProjection()).validate()
        self._sign_mode = check_sign_mode(sign_mode)
        self._tanh_coordinates = self._projection.coordinates == "tanh"
        bounds = [self._projection.e_f_bound] * n + [self._projection.v_bound] * n
        # Box on the integrated state, in the integrator's coordinates.
        self._upper = [math.tanh(b) for b in bounds] if self._tanh_coordinates else bounds
        self._lower = [-b for b in self._upper]
        self._inner = min(self._upper)  # |x_k| < this for every k: inside the box
        self._initial = (initial_e_f, initial_v)
        x0 = self._to_state(initial_filter_vector("initial_e_f", initial_e_f, n),
                            initial_filter_vector("initial_v", initial_v, n))
        TrackingLaw_[self._scalar].__init__(
            self, n, x0, period=period,
            extra_discrete=(("sign", np.ones(n)), ("count", np.zeros(n))), converter=converter)
        self._sign_slice = self._extra_layout["sign"]
        self._count_slice = self._extra_layout["count"]
        self._held_sign = sign_mode == "witness" and not self.is_sampled
        self._signals = self.DeclareVectorOutputPort(
            "signals", len(SIGNALS) * n, self._CalcSignals,
            prerequisites_of_calc={self.xd_ticket() if self.is_sampled else self.xc_ticket(),
                                   self.all_input_ports_ticket()})
        self._witnesses = []
        if not self.is_sampled:
            self.DeclareInitializationUnrestrictedUpdateEvent(self._InitializeSignMode)
            if sign_mode == "witness":
                for i in range(n):
                    self._witnesses.append(self.MakeWitnessFunction(
                        f"e2[{i}] crosses zero",
                        WitnessFunctionDirection.kCrossesZero,
                        functools.partial(self._CalcE2Witness, i),
                        UnrestrictedUpdateEvent_[self._scalar](
                            functools.partial(self._OnSignSwitch, i))))
            else:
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
        return self._extra_values(context, "count").astype(int)

    def set_sign_mode_values(self, context: Context, signs) -> None:
        """Sets the held sign (normally set from e2 at initialization and by the witnesses)."""
        self._set_extra_values(context, "sign", np.asarray(signs, dtype=float))

    def filter_states(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        """``(Tanh(e_f), Tanh(v))`` after projection."""
        s = self._saturated(self._clamp(self._state_list(context)))
        return np.array(s[: self._n]), np.array(s[self._n:])

    def set_initial_filter_state(self, context: Context, e_f=None, v=None) -> None:
        """Sets e_f and v (defaults 0) in ``context``; may be infinite in tanh coordinates."""
        self.set_law_state(context, self._to_state(initial_filter_vector("e_f", e_f, self._n),
                                                   initial_filter_vector("v", v, self._n)))

    # ----- the law ---------------------------------------------------------------------

    def _to_state(self, e_f: list, v: list) -> np.ndarray:
        x = e_f + v
        if self._tanh_coordinates:
            x = [math.tanh(value) for value in x]
        return np.array(self._clamp(x))

    def _clamp(self, x: list) -> list:
        """``x`` clamped to the state box (also the sampled update's projection)."""
        if -self._inner < min(x) and max(x) < self._inner:
            return x  # strictly inside: nothing to clamp (the common case)
        lower, upper = self._lower, self._upper
        return [lower[k] if value < lower[k] else min(value, upper[k])
                for k, value in enumerate(x)]

    def _saturated(self, clamped: list) -> list:
        """``[Tanh(e_f), Tanh(v)]`` from the clamped integrator state."""
        if self._tanh_coordinates:
            return clamped
        tanh = self._math.tanh
        return [tanh(value) for value in clamped]

    def _calc_terms(self, x: list, estimated: list, desired: list, extra: dict) -> RiseTerms:
        """e1, eq. (5), and e2, eq. (6), with the saturated filter states."""
        n, alpha1, tanh = self._n, self._alpha1, self._math.tanh
        s = self._saturated(self._clamp(x))
        e1 = [desired[i] - estimated[i] for i in range(n)]
        tanh_e1 = [tanh(value) for value in e1]
        e2 = [(desired[n + i] - estimated[n + i]) + alpha1[i] * tanh_e1[i] + s[i]
              for i in range(n)]
        return RiseTerms(e1, e2, tanh_e1, s, x, (estimated, desired, extra))

    def _control_from_state(self, x: list) -> list:
        """u = gamma1 Tanh(v), eq. (11)."""
        n, gamma1 = self._n, self._gamma1
        s = self._saturated(self._clamp(x))
        return [gamma1[i] * s[n + i] for i in range(n)]

    def _control_from_terms(self, terms: RiseTerms) -> list:
        n, gamma1 = self._n, self._gamma1
        return [gamma1[i] * terms.s[n + i] for i in range(n)]

    def _control_after_update(self, x_new: list, terms: RiseTerms) -> list:
        return self._control_from_state(x_new)

    def _CalcSignals(self, context: Context, output) -> None:
        terms = self._terms.Eval(context)
        output.SetFromVector(terms.e1 + terms.e2 + terms.s)

    def _derivative_from_terms(self, terms: RiseTerms, context: Context) -> list:
        """The filter (8) and the RISE integrator (12), projected onto the state box."""
        n = self._n
        if self._held_sign:
            sign = context.get_discrete_state(self._discrete_index).CopyToVector()[
                self._sign_slice].tolist()
        else:
            sign = [1.0 if e > 0.0 else (-1.0 if e < 0.0 else 0.0) for e in terms.e2]
        alpha1, alpha2, alpha3 = self._alpha1, self._alpha2, self._alpha3
        gamma1, gamma2, beta = self._gamma1, self._gamma2, self._beta
        lower, upper, tanh = self._lower, self._upper, self._math.tanh
        e2, tanh_e1, s, x = terms.e2, terms.tanh_e1, terms.s, terms.x
        xdot = [0.0] * (2 * n)
        for i in range(n):
            e, t = e2[i], tanh_e1[i]
            # Eq. (8) without its Cosh^2(e_f) factor: the derivative of Tanh(e_f).
            xdot[i] = -gamma1[i] * e + t - gamma2[i] * s[i]
            # Eq. (12) without its Cosh^2(v) factor: the derivative of Tanh(v).
            # (Cosh^-2(e1) as 1 - Tanh^2(e1): the same value, without overflow for large e1.)
            xdot[n + i] = (alpha2[i] * tanh(e) + alpha3[i] * e + beta[i] * sign[i]
                           - alpha1[i] * (1.0 - t * t) * e + gamma2[i] * e)
        if not self._tanh_coordinates:
            # The Cosh^2 factor at the clamped state: a step that overshot the box must not
            # overflow. Unbounded (the literal law) it does overflow: that is its point.
            cosh_of = self._math.cosh
            for k, c in enumerate(self._clamp(x)):
                cosh = cosh_of(c) if abs(c) < _COSH_LIMIT else math.inf
                xdot[k] = cosh * cosh * xdot[k]
        return project_derivative(x, xdot, lower, upper)

    # ----- the sign mode ---------------------------------------------------------------

    def DoGetWitnessFunctions(self, context: Context):
        return self._witnesses

    def _CalcE2Witness(self, i: int, context: Context) -> float:
        """e2_i, with an exact zero reported on the side of the held sign."""
        e2 = self._terms.Eval(context).e2[i]
        if e2 != 0.0:
            return e2
        return _TIE * context.get_discrete_state(self._discrete_index).GetAtIndex(
            self._sign_slice.start + i)

    @staticmethod
    def _signs_from(e2: list, old: list) -> list:
        """The sign of each e2_i, keeping ``old`` where e2_i is exactly zero."""
        return [-1.0 if e < 0.0 else (1.0 if e > 0.0 else o) for e, o in zip(e2, old)]

    def _InitializeSignMode(self, context: Context, state: State) -> EventStatus:
        values = state.get_mutable_discrete_state(self._discrete_index)
        all_values = values.CopyToVector()
        all_values[self._sign_slice] = self._signs_from(self._terms.Eval(context).e2,
                                                        [1.0] * self._n)
        all_values[self._count_slice] = 0.0
        values.SetFromVector(all_values)
        return EventStatus.Succeeded()

    def _on_initialize(self, terms: RiseTerms, extra: np.ndarray) -> None:
        """Sampled form: the mode starts at the sign of e2(0), no switches counted."""
        n = self._n
        extra[:n] = self._signs_from(terms.e2, [1.0] * n)
        extra[n:] = 0.0

    def _OnSignSwitch(self, i: int, context: Context, event, state: State) -> EventStatus:
        """Witness event: e2_i has crossed zero; hold its new sign.

        Several witnesses may trigger in one step; their handlers run in turn on the same
        ``state``, so each reads and writes the mode there, never from ``context``.
        """
        values = state.get_mutable_discrete_state(self._discrete_index)
        sign_index, count_index = self._sign_slice.start + i, self._count_slice.start + i
        old = values.GetAtIndex(sign_index)
        e2_i = self._terms.Eval(context).e2[i]
        new = -1.0 if e2_i < 0.0 else (1.0 if e2_i > 0.0 else -old)
        if new != old:
            values.SetAtIndex(sign_index, new)
            values.SetAtIndex(count_index, values.GetAtIndex(count_index) + 1)
        return EventStatus.Succeeded()

    def _count_changes(self, e2: list, sign: list, count: list) -> bool:
        """Notes the sign of e2 in ``sign`` and counts the joints that changed; True if any."""
        changed = False
        for i, new in enumerate(self._signs_from(e2, sign)):
            if new != sign[i]:
                sign[i] = new
                count[i] += 1
                changed = True
        return changed

    def _TrackSign(self, context: Context, state: State) -> EventStatus:
        """Plain form, once per step: count the sign changes of e2 (nothing to do, and so
        nothing for the Simulator to copy back, when none changed)."""
        values = context.get_discrete_state(self._discrete_index).CopyToVector()
        sign = values[self._sign_slice].tolist()
        count = values[self._count_slice].tolist()
        if not self._count_changes(self._terms.Eval(context).e2, sign, count):
            return EventStatus.DidNothing()
        all_values = values.copy()
        all_values[self._sign_slice] = sign
        all_values[self._count_slice] = count
        state.get_mutable_discrete_state(self._discrete_index).SetFromVector(all_values)
        return EventStatus.Succeeded()

    def _on_sample(self, terms: RiseTerms, extra: np.ndarray) -> None:
        """Sampled form: the sign used at this sample is that of e2_k."""
        n = self._n
        sign, count = extra[:n].tolist(), extra[n:].tolist()
        if self._count_changes(terms.e2, sign, count):
            extra[:n] = sign
            extra[n:] = count


@TemplateSystem.define("SaturatedRiseController_", T_list=SCALARS)
def SaturatedRiseController_(T):
    """``SaturatedRiseController`` for the scalar type ``T`` of ``SCALARS``."""

    class SaturatedRiseController(_SaturatedRise, TrackingLaw_[T]):
        __doc__ = _SaturatedRise.__doc__
        _construct = _SaturatedRise._construct

        def _construct_copy(self, other, converter=None):
            _SaturatedRise._construct(
                self, other._gains, projection=other._projection, sign_mode=other._sign_mode,
                initial_e_f=other._initial[0], initial_v=other._initial[1],
                period=other._period, converter=converter)

    return SaturatedRiseController


SaturatedRiseController = SaturatedRiseController_[None]
