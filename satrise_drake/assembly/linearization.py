"""The loop as a linear system at an operating point, from Drake's ``AutoDiffXd``.

A scenario's diagram built with the loop broken (``build_experiment(..., break_at=...)``)
has one input ``loop_input`` and one output ``loop_output``; the loop is closed by
``loop_input = loop_output``. ``linearize`` converts the diagram to ``AutoDiffXd`` (every
system of the package is a Drake ``TemplateSystem``; Drake's own convert) and takes the
Jacobians at a Context of the float diagram:

- a continuous loop: ``x' = A x + B w``, ``y = C x + D w`` from the time derivatives and the
  output, at the Context's time (frozen time: the desired trajectory is a function of time
  only, so it drops out). Discrete state is held: the mode of ``sgn(e2)`` of eq. (12) is a
  constant of the linear loop, as in the paper's analysis.
- a sampled loop (a ``period`` T > 0): the map of one period, ``x_{k+1} = A x_k + B w_k``,
  ``y_k = C x_k + D w_k``, with ``w`` held over the period (the loop input of a sampled loop
  is the zero-order hold's torque, constant between samples), obtained by simulating one
  period on ``AutoDiffXd`` from the Context at a sample time ``t_k`` (events at ``t_k`` not
  yet handled): the sample's updates (the law's trapezoidal step, the velocity difference,
  the filter, the hold) and the flow of the arm over the period, with a fixed-step
  third-order Runge-Kutta (``substeps`` per period). This is the exact zero-order-hold
  discretisation of the linearised hybrid loop, up to the integration error of the flow and
  the trajectory's change over one period.

The continuous branch is what Drake's ``FirstOrderTaylorApproximation`` computes, but that
function refuses a Context holding both continuous and discrete state (Drake 1.51:
"context.has_only_continuous_state() || is_discrete_system failed"), and the law's sign mode
is discrete state; so the Jacobians are taken here, on the diagram converted once for all the
operating points of a margins run. The sampled one-period map has no Drake counterpart.

States that the input cannot reach and the output cannot see, and that nothing else reads
(the constant states of Drake's ``SymbolicVectorSystem`` and the sign switch counters) are
dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff
from pydrake.systems.analysis import InitializeParams, ResetIntegratorFromFlags, Simulator_
from pydrake.systems.framework import Context, System

from satrise_drake.assembly.registry import sensor_spec
from satrise_drake.assembly.scenario import (
    DisturbanceConfig,
    PayloadConfig,
    Scenario,
    validate_scenario,
)
from satrise_drake.systems.friction import FrictionParams
from satrise_drake.systems.trajectory import DesiredTrajectory


@dataclass
class LinearModel:
    """``x' = A x + B w`` (``period`` 0) or ``x_{k+1} = A x_k + B w_k`` (``period`` T),
    ``y = C x + D w``; ``w`` is the loop input, ``y`` the loop output, the loop closed by
    ``w = y``. ``w0`` and ``y0`` are their values at the operating point, ``time`` its
    time; ``states`` name the kept states (``system name[index]``)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    period: float
    time: float
    w0: np.ndarray
    y0: np.ndarray
    states: list[str] = field(default_factory=list)
    # Where the kept states are in the Context's [continuous; discrete (sampled)] vector.
    indices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    @property
    def sampled(self) -> bool:
        return self.period > 0

    def closed_loop_poles(self) -> np.ndarray:
        """Eigenvalues of the loop closed by ``w = y`` (continuous: s; sampled: z)."""
        m = self.D.shape[0]
        feedback = np.linalg.solve(np.eye(m) - self.D, self.C)
        return np.linalg.eigvals(self.A + self.B @ feedback)

    def loop_at(self, channel: int):
        """The return ratio at one channel of the break, the others closed:
        ``(A, B, C, D)`` of ``L_i = -y_i / r`` with ``w_i = r`` and ``w_j = y_j`` (j != i),
        so that the loop closed at channel i is ``1 + L_i = 0`` (negative feedback)."""
        m = self.D.shape[0]
        others = np.eye(m)
        others[channel, channel] = 0.0
        unit = np.zeros((m, 1))
        unit[channel, 0] = 1.0
        solve = np.linalg.inv(np.eye(m) - self.D @ others)
        c_closed = solve @ self.C
        d_closed = solve @ self.D @ unit
        a = self.A + self.B @ others @ c_closed
        b = self.B @ (others @ d_closed + unit)
        return a, b, -c_closed[channel: channel + 1], -d_closed[channel: channel + 1]


def _discrete_vector(context: Context) -> np.ndarray:
    return np.concatenate([context.get_discrete_state(i).CopyToVector()
                           for i in range(context.num_discrete_state_groups())] or [[]])


def _set_discrete(context, values) -> None:
    offset = 0
    for i in range(context.num_discrete_state_groups()):
        size = context.get_discrete_state(i).size()
        context.SetDiscreteState(i, values[offset: offset + size])
        offset += size


def _state_names(system: System, context: Context, sampled: bool) -> list[str]:
    """``subsystem[index]`` for each continuous (then, sampled, discrete) state."""
    names = []
    for kind in ("continuous",) + (("discrete",) if sampled else ()):
        for sub in _leaves(system):
            sub_context = sub.GetMyContextFromRoot(context)
            if kind == "continuous":
                count = sub_context.num_continuous_states()
            else:
                count = sum(sub_context.get_discrete_state(i).size()
                            for i in range(sub_context.num_discrete_state_groups()))
            names += [f"{sub.get_name()}[{k}]" for k in range(count)]
    return names


def _leaves(system: System):
    """The leaf systems of a diagram in Drake's state order (depth first, in order)."""
    if hasattr(system, "GetSystems"):
        for sub in system.GetSystems():
            yield from _leaves(sub)
    else:
        yield system


def to_autodiff(system: System) -> System:
    """``system`` converted to ``AutoDiffXd``.

    Raises:
        ValueError: one line naming the first system that does not convert.
    """
    try:
        return system.ToAutoDiffXd()
    except RuntimeError as error:
        reason = str(error).split("because", 1)[-1].strip(" ()")
        raise ValueError(f"the loop cannot be linearised: {reason[:300]} (define it as a "
                         "TemplateSystem, docs/contributing.md)") from None


def linearize(system: System, context: Context, *, period: float = 0.0,
              substeps: int = 10, converted: System | None = None) -> LinearModel:
    """The linear loop of ``system`` (a diagram with ``loop_input`` and ``loop_output``) at
    ``context`` (see the module docstring); ``loop_input`` is taken at the value fixed in
    ``context``, or, if none is, at ``loop_output``'s (the closed loop's operating point).
    ``converted``: ``system`` already converted (``to_autodiff``), to convert it once for
    many points.

    Raises:
        ValueError: one line, if a system of the diagram does not convert to AutoDiffXd.
    """
    converted = converted or to_autodiff(system)
    loop_in = system.GetInputPort("loop_input")
    y0 = system.GetOutputPort("loop_output").Eval(context).copy()
    w0 = loop_in.Eval(context).copy() if loop_in.HasValue(context) else y0.copy()
    m = w0.size
    ad_context = converted.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    xc = context.get_continuous_state_vector().CopyToVector()
    if period <= 0:
        seeded = InitializeAutoDiff(np.concatenate([xc, w0]))
        nx = xc.size
        ad_context.SetContinuousState(seeded[:nx, 0])
        converted.GetInputPort("loop_input").FixValue(ad_context, seeded[nx:, 0])
        derivative = converted.EvalTimeDerivatives(ad_context).CopyToVector()
        output = converted.GetOutputPort("loop_output").Eval(ad_context)
        jx = _gradient(derivative, nx + m)
    else:
        xd = _discrete_vector(context)
        z = np.concatenate([xc, xd])
        nx = z.size
        seeded = InitializeAutoDiff(np.concatenate([z, w0]))[:, 0]
        ad_context.SetContinuousState(seeded[: xc.size])
        _set_discrete(ad_context, seeded[xc.size: nx])
        converted.GetInputPort("loop_input").FixValue(ad_context, seeded[nx:])
        simulator = Simulator_[AutoDiffXd](converted, ad_context)
        integrator = ResetIntegratorFromFlags(simulator, "runge_kutta3",
                                              AutoDiffXd(period / substeps))
        integrator.set_fixed_step_mode(True)
        params = InitializeParams()
        params.suppress_initialization_events = True
        simulator.Initialize(params)
        # Just past t_k: the sample's events handled, the flow not yet begun (it moves the
        # state by ~1e-9 T times its rate). The loop output of this period is read here:
        # the hold's new torque, or the state the sensors sampled.
        start = context.get_time()
        simulator.AdvanceTo(start + 1e-9 * period)
        output = converted.GetOutputPort("loop_output").Eval(simulator.get_context())
        simulator.AdvanceTo(start + period)
        end = simulator.get_context()
        after = np.concatenate([end.get_continuous_state_vector().CopyToVector(),
                                _discrete_vector(end)])
        jx = _gradient(after, nx + m)
    jy = _gradient(output, nx + m)
    model = LinearModel(A=jx[:, :nx], B=jx[:, nx:], C=jy[:, :nx], D=jy[:, nx:],
                        period=max(period, 0.0), time=float(context.get_time()),
                        w0=w0, y0=y0, states=_state_names(system, context, period > 0),
                        indices=np.arange(nx))
    return _without_idle_states(model)


def _gradient(values, size: int) -> np.ndarray:
    """The derivatives of ``values`` (AutoDiffXd) as rows of ``size`` (zeros where a value
    carries none: it does not depend on the seeded variables)."""
    rows = []
    for value in np.asarray(values).reshape(-1):
        derivatives = value.derivatives() if isinstance(value, AutoDiffXd) else []
        row = np.zeros(size)
        row[: len(derivatives)] = derivatives
        rows.append(row)
    return np.array(rows).reshape(len(rows), size)


def _without_idle_states(model: LinearModel) -> LinearModel:
    """``model`` without the states nothing else depends on and that depend on nothing
    else (their row and column of A off the diagonal, their row of B and column of C all
    zero)."""
    a = model.A
    off = a - np.diag(np.diag(a))
    idle = ((np.abs(off).sum(axis=0) == 0) & (np.abs(off).sum(axis=1) == 0)
            & (np.abs(model.B).sum(axis=1) == 0) & (np.abs(model.C).sum(axis=0) == 0))
    keep = ~idle
    names = [name for name, k in zip(model.states, keep) if k] if model.states else []
    return LinearModel(A=a[np.ix_(keep, keep)], B=model.B[keep], C=model.C[:, keep], D=model.D,
                       period=model.period, time=model.time, w0=model.w0, y0=model.y0,
                       states=names, indices=model.indices[keep])


def linear_scenario(scenario: Scenario, *, without_friction: bool = False,
                    continuous: bool = False, nominal: bool = False) -> Scenario:
    """``scenario`` as its loop is linearised: without the sensors that disturb the
    measurement (their spec's ``disturbance``: the encoder's rounding, noise, a fault: not
    dynamics, the rounding's derivative is zero almost everywhere); with
    ``without_friction``, without the arm's friction; ``continuous``, as its continuous
    counterpart (no control period, none of the sensors that need one); ``nominal``, all of
    that and at rest on the desired trajectory's start, without disturbance, payload or
    model mismatch (the loop the gains alone set, ``joint_poles``). Resolved (checked once,
    on the way in).
    """
    s = validate_scenario(scenario)
    continuous = continuous or nominal
    s.sensors = {name: block for name, block in s.sensors.items()
                 if not (sensor_spec(name).disturbance or nominal
                         or (continuous and sensor_spec(name).sampled_only))}
    if continuous:
        s.control_period_s = 0.0
    if without_friction or nominal:
        s.friction = FrictionParams.none().for_joints(s.num_joints)
    if nominal:
        q0, qdot0 = DesiredTrajectory(s.trajectory).derivatives(0.0, max_order=1)
        s.initial_position_deg = np.degrees(q0).tolist()
        s.initial_velocity_deg_s = np.degrees(qdot0).tolist()
        s.disturbance, s.payload = DisturbanceConfig(), PayloadConfig()
        s.controller_inertia_scale, s.controller_model, s.actuator_limit_scale = 1.0, "", 1.0
    return s  # still resolved: what was left out leaves every field valid
