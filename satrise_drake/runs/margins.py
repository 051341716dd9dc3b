"""Loop margins of a scenario from its Drake diagram: will these gains survive this sensor
chain?

The scenario runs (closed loop) to its steady state; at ``points`` times spread over one
period of the desired trajectory its Context is copied into the same diagram with the loop
broken (at the plant's torque input, at the law's output, or at the measured state) and
linearised there
(``assembly.linearization``; sampled loops as the exact map of one control period). At each
point and for each channel of the break, the return ratio ``L_i`` (the other channels
closed) gives the gain crossover and phase margin and the gain margins (python-control's
``stability_margins`` on its frequency response, ``margins_of``). For a sampled scenario the same is done for
its continuous counterpart (no control period, no sensors), and the phase the sampled chain
costs at the crossover is reported (``delay_phase_deg``), with the delay it amounts to.

The encoder's rounding and the position noise are left out of the linear loop (they are
disturbances, not dynamics: the rounding's derivative is zero almost everywhere), as is a
sensor fault; ``without_friction`` also removes the arm's friction (the paper's analysis,
and the closed form of ``linearized_error_poles``).

Frequency responses are evaluated with python-control (``pip install
'satrise-drake[analysis]'``), whose ``StateSpace`` objects ``MarginsResult.loop`` returns.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.assembly.experiment import build_experiment, with_controller_block
from satrise_drake.assembly.linearization import (
    LinearModel,
    linear_scenario,
    linearize,
    to_autodiff,
)
from satrise_drake.assembly.loop import BREAK_POINTS
from satrise_drake.assembly.registry import DEFAULT_CONTROLLER
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.runs.integration import arm_stiffness
from satrise_drake.runs.simulate import make_simulator

# An output at this fraction of its bound or more counts as at the bound (the loop open).
SATURATED = 0.99

def require_control(what: str = "margins"):
    """python-control, or a one-line ValueError naming what needs it and the extra that
    installs it."""
    try:
        import control
    except ImportError:
        raise ValueError(f"{what} needs python-control, the package's 'analysis' extra: "
                         "pip install 'satrise-drake[analysis]'") from None
    return control


@dataclass
class Margins:
    """The margins of one return ratio ``L`` (negative feedback, ``1 + L = 0``)."""

    # Gain crossover |L| = 1 with the smallest phase margin [rad/s] (nan: none).
    crossover_rad_s: float
    # 180 deg + angle L there, in (-180, 180] [deg] (inf: no crossover); negative: the
    # linear loop is unstable there.
    phase_margin_deg: float
    # How much more gain the loop takes before a phase crossover reaches -1 [dB] (inf: none).
    gain_margin_up_db: float
    # How much less gain it takes (a conditionally stable loop) [dB, <= 0] (-inf: none).
    gain_margin_down_db: float


def _response(model_abcd, period: float, omega: np.ndarray) -> np.ndarray:
    """``L`` at ``s = j w`` (or ``z = exp(j w T)``), by python-control."""
    control = require_control()
    a, b, c, d = model_abcd
    system = control.ss(a, b, c, d, max(0, period))
    return np.asarray(system(np.exp(1j * omega * period) if period > 0 else 1j * omega)).reshape(-1)


def frequency_grid(period: float, count: int = 1500) -> np.ndarray:
    """Frequencies [rad/s] from 0.01 rad/s to 1e4 rad/s, or (sampled) to 0.999 of Nyquist."""
    top = 0.999 * math.pi / period if period > 0 else 1e4
    return np.logspace(-2, math.log10(top), count)


def margins_of(model_abcd, period: float, omega: np.ndarray | None = None) -> Margins:
    """The margins of the return ratio ``(A, B, C, D)`` (``LinearModel.loop_at``), by
    python-control's ``stability_margins`` on the loop's frequency response over ``omega``
    (default ``frequency_grid``; its ``frd`` method, which locates the crossings between the
    grid's points). Its default polynomial method does not serve these loops: on the shipped
    scenarios' return ratios (transfer functions of order 20 and more) it reports spurious
    crossings at w = 0 and near 1e9 rad/s, and tens of spurious gain crossovers below
    5 rad/s on the sampled loop, while its ``frd`` method agrees with a bisection on the
    response to the digits reported.

    Of several gain crossovers the one nearest to -1 is reported (the phase margin of least
    magnitude, the margin in (-180, 180]); of the phase crossovers, the smallest gain margin
    above 0 dB (up) and the largest below (down).
    """
    control = require_control()
    omega = frequency_grid(period) if omega is None else omega
    a, b, c, d = model_abcd
    system = control.ss(a, b, c, d, max(0, period))
    response = control.frd(system, omega)
    data = getattr(response, "frdata", None)  # python-control >= 0.10.1
    if not np.any(np.abs(np.asarray(response.fresp if data is None else data).reshape(-1))):
        # The loop does not pass through this channel (a sampled loop's measured velocity,
        # which its estimator replaces): no crossover, infinite margins.
        return Margins(math.nan, math.inf, math.inf, -math.inf)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # python-control warns of FRD interpolation
        gm, pm, _, _, wgc, _ = control.stability_margins(response, returnall=True, method="frd")
    gm, pm, wgc = (np.atleast_1d(np.asarray(v, dtype=float)) for v in (gm, pm, wgc))
    crossings = np.isfinite(pm) & np.isfinite(wgc)
    if crossings.any():
        wrapped = np.array([_wrap(float(value)) for value in pm])
        # The crossover nearest to -1: the phase margin (in (-180, 180]) of least magnitude.
        worst = int(np.argmin(np.where(crossings, np.abs(wrapped), np.inf)))
        crossover, phase_margin = float(wgc[worst]), float(wrapped[worst])
    else:
        crossover, phase_margin = math.nan, math.inf
    with np.errstate(divide="ignore"):
        gains_db = 20.0 * np.log10(gm[np.isfinite(gm) & (gm > 0)])
    up, down = gains_db[gains_db > 0], gains_db[gains_db <= 0]
    return Margins(crossover_rad_s=crossover, phase_margin_deg=phase_margin,
                   gain_margin_up_db=float(up.min()) if up.size else math.inf,
                   gain_margin_down_db=float(down.max()) if down.size else -math.inf)


def _wrap(degrees: float) -> float:
    """``degrees`` in (-180, 180]."""
    wrapped = (degrees + 180.0) % 360.0 - 180.0
    return 180.0 if wrapped == -180.0 else wrapped


def phase_at(model_abcd, period: float, omega: float) -> float:
    """The angle of ``L`` at ``omega`` [deg]."""
    return math.degrees(np.angle(_response(model_abcd, period, np.array([omega]))[0]))


@dataclass
class MarginsResult:
    """Margins of a scenario's loop at its operating points."""

    scenario: str
    controller: str
    break_at: str
    # The control period [s]; 0 for a continuous loop.
    period: float
    # The channels of the break: the joints by the model's names (torque, control) or "q
    # NAME", ..., "qdot NAME", ... (state).
    channels: list[str]
    # The operating points' times [s].
    times: list[float]
    # The linear loops there.
    models: list[LinearModel] = field(repr=False)
    # margins[point][channel].
    margins: list[list[Margins]]
    # Whether the linear loop, all channels closed, is stable at each point.
    stable: list[bool]
    # Per point and joint: the controller's output at its a-priori bound there (the saturated
    # RISE law at gamma1: the loop open through that joint, its margin none).
    saturated: list[list[bool]] = field(default_factory=list)
    without_friction: bool = False
    # For a sampled loop: the same of its continuous counterpart, and per point and channel
    # the phase the sampled chain costs at the counterpart's crossover [deg].
    continuous: MarginsResult | None = None
    delay_phase_deg: list[list[float]] | None = None

    def loop(self, point: int, channel: int):
        """The return ratio at one point and channel, a python-control ``StateSpace``."""
        control = require_control()
        model = self.models[point]
        return control.ss(*model.loop_at(channel), model.period if model.sampled else 0)

    def unstable(self) -> dict[float, list[str]]:
        """Per operating point whose closed linear loop is unstable, its time and the
        channels whose own loop has a negative phase margin there (the joints that make it
        so; empty where no single channel does)."""
        return {self.times[k]: [channel for i, channel in enumerate(self.channels)
                                if self.margins[k][i].phase_margin_deg < 0]
                for k, stable in enumerate(self.stable) if not stable}

    def column(self, channel: int, name: str) -> np.ndarray:
        """One ``Margins`` field of one channel over the points."""
        return np.array([getattr(point[channel], name) for point in self.margins])

    def summary(self) -> list[dict]:
        """Per channel: worst (smallest) and median phase margin, crossover (median,
        range), gain margins (worst), and for a sampled loop the phase and delay the sampled
        chain costs (medians) and the continuous counterpart's phase margin (median)."""
        rows = []
        for i, channel in enumerate(self.channels):
            pm = self.column(i, "phase_margin_deg")
            wc = self.column(i, "crossover_rad_s")
            up = self.column(i, "gain_margin_up_db")
            down = self.column(i, "gain_margin_down_db")
            row = {
                "channel": channel,
                "phase_margin_deg": {"worst": float(np.min(pm)), "median": float(np.median(pm))},
                "crossover_rad_s": {"median": float(np.nanmedian(wc)) if np.isfinite(wc).any()
                                    else math.nan,
                                    "min": float(np.nanmin(wc)) if np.isfinite(wc).any()
                                    else math.nan,
                                    "max": float(np.nanmax(wc)) if np.isfinite(wc).any()
                                    else math.nan},
                "gain_margin_up_db": {"worst": float(np.min(up))},
                "gain_margin_down_db": {"worst": float(np.max(down))},
            }
            if self.continuous is not None and self.delay_phase_deg is not None:
                phase = np.array([point[i] for point in self.delay_phase_deg])
                counterpart_pm = self.continuous.column(i, "phase_margin_deg")
                counterpart_wc = self.continuous.column(i, "crossover_rad_s")
                row["delay_phase_deg"] = float(np.median(phase))
                row["delay_ms"] = float(np.median(np.radians(phase) / counterpart_wc) * 1e3)
                row["continuous_phase_margin_deg"] = float(np.median(counterpart_pm))
                row["continuous_crossover_rad_s"] = float(np.median(counterpart_wc))
            rows.append(row)
        return rows


def closed_loop_stable(model: LinearModel) -> bool:
    """Whether no pole of the closed linear loop is unstable: every ``|z| <= 1`` (sampled) or
    Re s <= 0, to a rounding tolerance (integrators and held modes sit on the boundary)."""
    poles = model.closed_loop_poles()
    tolerance = 1e-9 * max(1.0, float(np.abs(poles).max()))
    if model.sampled:
        return bool(np.all(np.abs(poles) <= 1.0 + tolerance))
    return bool(np.all(poles.real <= tolerance))


def operating_times(scenario: Scenario, points: int) -> list[float]:
    """``points`` times over one period of the desired trajectory (its slowest joint's; a
    waypoint trajectory: the rest of the run), from the steady state's start, within the
    run; multiples of the control period."""
    frequencies = ([] if scenario.trajectory.uses_waypoints
                   else [w for w in scenario.trajectory.frequency_rad_s if w > 0])
    start = scenario.steady_state_from_s
    span = 2 * math.pi / min(frequencies) if frequencies else scenario.duration_s - start
    span = min(span, scenario.duration_s - start)
    times = start + span * np.arange(points) / points
    period = scenario.control_period_s
    if period > 0:
        times = np.round(times / period) * period
    return sorted({float(t) for t in times})


def scenario_margins(scenario: Scenario, controller: str = DEFAULT_CONTROLLER, *,
                     break_at: str = "torque", points: int = 12,
                     without_friction: bool = False, counterpart: bool = True,
                     progress=None) -> MarginsResult:
    """The margins of ``scenario``'s loop with ``controller`` (see the module docstring).

    Args:
        break_at: ``"torque"`` (the plant's torque input), ``"control"`` (the law's
            output, before the inertia shaping: the loop of the paper's analysis) or
            ``"state"`` (the measured state).
        points: operating points over one period of the desired trajectory.
        without_friction: linearise the arm without its friction.
        counterpart: for a sampled scenario, also its continuous counterpart.
        progress: called with (points done, points) as the run advances.

    Raises:
        ValueError: one line, for a bad option or a loop that cannot be linearised.
    """
    require_control()
    if break_at not in BREAK_POINTS:
        raise ValueError(f"break_at must be one of {', '.join(BREAK_POINTS)}; got {break_at!r}")
    if not (isinstance(points, int) and 1 <= points <= 1000):
        raise ValueError(f"points must be a whole number from 1 to 1000; got {points!r}")
    linear = linear_scenario(with_controller_block(scenario, controller),
                             without_friction=without_friction)
    result = _margins_along(linear, controller, break_at, points, progress)
    result.without_friction = without_friction
    if counterpart and linear.control_period_s > 0 and break_at != "state":
        # (At the measured state the channels differ: a sampled loop reads no velocity.)
        continuous = _margins_along(linear_scenario(linear, continuous=True), controller,
                                    break_at, points, None)
        continuous.without_friction = without_friction
        result.continuous = continuous
        result.delay_phase_deg = [
            [_wrap(phase_at(c_model.loop_at(i), 0.0, c_margins[i].crossover_rad_s)
                   - phase_at(s_model.loop_at(i), s_model.period, c_margins[i].crossover_rad_s))
             for i in range(len(result.channels))]
            for s_model, c_model, c_margins in zip(result.models, continuous.models,
                                                   continuous.margins)]
    return result


def _margins_along(scenario: Scenario, controller: str, break_at: str, points: int,
                   progress) -> MarginsResult:
    closed = build_experiment(scenario, controller, log=False)
    opened = build_experiment(scenario, controller, log=False, break_at=break_at)
    converted = to_autodiff(opened.diagram)  # before the run: a system that does not convert
    names = list(closed.scenario.model_facts().joint_names)
    channels = ([f"q {name}" for name in names] + [f"qdot {name}" for name in names]
                if break_at == "state" else names)
    simulator = make_simulator(closed, scenario)
    simulator.Initialize()
    period = scenario.control_period_s
    times = operating_times(scenario, points)
    # A stiff arm's flow over one period needs steps its fastest mode allows (RK3's bound
    # 2.51, with room).
    rate = arm_stiffness(scenario, closed.loop.plant).rate_per_s if period > 0 else 0.0
    substeps = max(10, math.ceil(rate * period / 1.25))
    spec = closed.spec
    block = closed.scenario.controllers.get(controller)
    bound = (np.asarray(spec.control_bound(block), dtype=float)
             if spec.control_bound is not None and block is not None else None)
    controller_system = closed.loop.controller
    models, margins, stable, saturated = [], [], [], []
    for k, t in enumerate(times):
        simulator.AdvanceTo(t)
        context = opened.diagram.CreateDefaultContext()
        context.SetTimeStateAndParametersFrom(simulator.get_context())
        model = linearize(opened.diagram, context, period=period, converted=converted,
                          substeps=substeps)
        models.append(model)
        margins.append([margins_of(model.loop_at(i), period) for i in range(len(channels))])
        stable.append(closed_loop_stable(model))
        if bound is not None:
            control = controller_system.GetOutputPort("control").Eval(
                controller_system.GetMyContextFromRoot(simulator.get_context()))
            saturated.append([bool(v) for v in np.abs(control) >= SATURATED * bound])
        else:
            saturated.append([False] * len(names))
        if progress is not None:
            progress(k + 1, len(times))
    return MarginsResult(scenario=scenario.name, controller=controller, break_at=break_at,
                         period=period, channels=channels, times=times, models=models,
                         margins=margins, stable=stable, saturated=saturated)
