"""The loop linearised from the Drake diagram: its Jacobians against finite differences of
the float diagram, its margins against loops known in closed form, the fair-gain bound
against ``linearized_error_poles``, and the ``margins`` command."""

import json
import math

import numpy as np
import pytest
from helpers import chain_urdf, require, run_cli
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.analysis import InitializeParams, ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import DiscreteTimeDelay, MatrixGain

from satrise_drake.assembly.experiment import build_experiment
from satrise_drake.assembly.gain_space import joint_poles, loop_speed_bound
from satrise_drake.assembly.linearization import LinearModel, linear_scenario, linearize
from satrise_drake.assembly.scenario import apply_overrides, load_scenario
from satrise_drake.runs.margins import closed_loop_stable, margins_of, scenario_margins
from satrise_drake.runs.simulate import make_simulator
from satrise_drake.systems.gain_conditions import linearized_error_poles

require("control")
RNG = np.random.default_rng(11)


def _operating_context(scenario, controller, t):
    """The broken loop's Context at time t of the closed loop's run."""
    closed = build_experiment(scenario, controller, log=False)
    opened = build_experiment(scenario, controller, log=False, break_at="torque")
    simulator = make_simulator(closed, scenario)
    simulator.Initialize()
    simulator.AdvanceTo(t)
    context = opened.diagram.CreateDefaultContext()
    context.SetTimeStateAndParametersFrom(simulator.get_context())
    return opened.diagram, context


@pytest.mark.parametrize("controller", ["saturated-rise", "pid-antiwindup", "adaptive-bounded"])
def test_the_continuous_jacobians_are_the_float_diagrams(controller):
    """At random states near a run's, A, B, C, D equal central differences of the float
    diagram's time derivatives and loop output (1e-6 relative)."""
    scenario = load_scenario("paper-experiment")
    diagram, context = _operating_context(scenario, controller, 0.4)
    x = context.get_continuous_state_vector().CopyToVector()
    plant_rows = slice(0, 4)
    x[plant_rows] += RNG.normal(0, 0.05, 4)  # another state, not the run's
    context.SetContinuousState(x)
    w = RNG.uniform(-5, 5, 2)
    diagram.GetInputPort("loop_input").FixValue(context, w)
    model = linearize(diagram, context)

    def f(z):
        c = context.Clone()
        c.SetContinuousState(z[: x.size])
        diagram.GetInputPort("loop_input").FixValue(c, z[x.size:])
        return np.concatenate([diagram.EvalTimeDerivatives(c).CopyToVector(),
                               diagram.GetOutputPort("loop_output").Eval(c)])

    z = np.concatenate([x, w])
    h = 1e-6 * np.maximum(1.0, np.abs(z))
    numeric = np.column_stack([(f(z + h[k] * e) - f(z - h[k] * e)) / (2 * h[k])
                               for k, e in enumerate(np.eye(z.size))])
    keep = model.indices
    analytic = np.block([[model.A, model.B], [model.C, model.D]])
    expected = numeric[np.r_[keep, x.size + np.arange(2)]][:, np.r_[keep, x.size + np.arange(2)]]
    scale = np.abs(expected).max()
    np.testing.assert_allclose(analytic, expected, rtol=1e-6, atol=1e-6 * scale)
    # What was dropped is idle: no row or column of the full Jacobian reaches it.
    dropped = np.setdiff1d(np.arange(x.size), keep)
    assert np.all(numeric[dropped][:, np.r_[keep, x.size:z.size]] == 0)


def test_the_sampled_period_map_is_the_float_diagrams():
    """The hardware loop's map of one control period against central differences of the
    float diagram simulated over the same period with the same fixed-step integrator."""
    scenario = linear_scenario(load_scenario("paper-experiment-hardware"))
    # Tracking (at 0.4 s the filter states are still on their box's faces, where the
    # differences would jump across the projection).
    diagram, context = _operating_context(scenario, "saturated-rise", 8.0)
    period = scenario.control_period_s
    # Off the run's state, so that no e2_i is near zero, where sgn(e2) (held by the linear
    # loop) would make the differences jump.
    x = context.get_continuous_state_vector().CopyToVector()
    x[:4] += RNG.normal(0, 0.05, 4)
    context.SetContinuousState(x)
    w = diagram.GetOutputPort("loop_output").Eval(context).copy()
    diagram.GetInputPort("loop_input").FixValue(context, w)
    model = linearize(diagram, context, period=period)
    nc = context.num_continuous_states()
    sizes = [context.get_discrete_state(i).size()
             for i in range(context.num_discrete_state_groups())]

    def split(z):
        return z[:nc], np.split(z[nc:nc + sum(sizes)], np.cumsum(sizes)[:-1])

    def period_map(z):
        c = context.Clone()
        xc, groups = split(z)
        c.SetContinuousState(xc)
        for i, values in enumerate(groups):
            c.SetDiscreteState(i, values)
        diagram.GetInputPort("loop_input").FixValue(c, z[nc + sum(sizes):])
        simulator = Simulator(diagram, c)
        ResetIntegratorFromFlags(simulator, "runge_kutta3", period / 10).set_fixed_step_mode(True)
        params = InitializeParams()
        params.suppress_initialization_events = True
        simulator.Initialize(params)
        simulator.AdvanceTo(c.get_time() + 1e-9 * period)
        y = diagram.GetOutputPort("loop_output").Eval(simulator.get_context()).copy()
        simulator.AdvanceTo(context.get_time() + period)
        end = simulator.get_context()
        after = np.concatenate([end.get_continuous_state_vector().CopyToVector()]
                               + [end.get_discrete_state(i).CopyToVector()
                                  for i in range(len(sizes))])
        return np.concatenate([after, y])

    z = np.concatenate([context.get_continuous_state_vector().CopyToVector()]
                       + [context.get_discrete_state(i).CopyToVector()
                          for i in range(len(sizes))] + [w])
    n = z.size - 2
    keep = np.r_[model.indices, n + np.arange(2)]
    columns = []
    for k in keep:
        h = 1e-6 * max(1.0, abs(z[k]))
        e = np.zeros(z.size)
        e[k] = h
        columns.append((period_map(z + e) - period_map(z - e)) / (2 * h))
    numeric = np.column_stack(columns)[np.r_[model.indices, n + np.arange(2)]]
    analytic = np.block([[model.A, model.B], [model.C, model.D]])
    np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-6 * np.abs(numeric).max())


def _one_link_loop(kp, kd, delay_samples=0, period=1e-3):
    """A one-link arm (inertia J about its joint) under PD, ``tau = -kp q - kd q'``, through
    a pure delay of ``delay_samples`` periods (Drake's DiscreteTimeDelay: the output over
    ``[t_k, t_k+1)`` is the input at ``t_k-d``), broken at the torque."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModelsFromString(chain_urdf(1), "urdf")
    plant.Finalize()
    pd = builder.AddSystem(MatrixGain(np.array([[-kp, -kd]])))
    builder.Connect(plant.get_state_output_port(), pd.get_input_port())
    output = pd.get_output_port()
    if delay_samples:
        delay = builder.AddSystem(DiscreteTimeDelay(period, delay_samples, 1))
        builder.Connect(output, delay.get_input_port())
        output = delay.get_output_port()
    builder.ExportOutput(output, "loop_output")
    builder.ExportInput(plant.get_actuation_input_port(), "loop_input")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("loop_input").FixValue(context, [0.0])
    return diagram, context


J = 1.0 * 0.3 ** 2 / 3  # chain_urdf(1): a 1 kg, 0.3 m uniform rod about its end


def test_pd_on_a_one_link_arm_matches_its_closed_form():
    kp, kd = 30.0, 1.2
    diagram, context = _one_link_loop(kp, kd)
    model = linearize(diagram, context)
    margins = margins_of(model.loop_at(0), 0.0)
    # L(s) = (kp + kd s) / (J s^2): |L| = 1 at w^2 = (kd^2 + sqrt(kd^4 + 4 J^2 kp^2)) / (2 J^2),
    # and the phase there is atan(kd w / kp) - 180 deg.
    crossover = math.sqrt((kd ** 2 + math.sqrt(kd ** 4 + 4 * J ** 2 * kp ** 2)) / (2 * J ** 2))
    assert margins.crossover_rad_s == pytest.approx(crossover, rel=1e-9)
    assert margins.phase_margin_deg == pytest.approx(
        math.degrees(math.atan(kd * crossover / kp)), rel=1e-9)
    assert margins.gain_margin_up_db == math.inf  # the phase never reaches -180 deg


@pytest.mark.parametrize("delay_samples", [1, 3])
def test_pd_through_a_pure_delay_matches_its_closed_form(delay_samples):
    """Sampled: L(z) = z^-d (kp T^2 (z + 1) / (2 J (z - 1)^2) + kd T / (J (z - 1))), the
    zero-order-hold equivalents of 1/(J s^2) and 1/(J s) (the delay holds its output)."""
    kp, kd, period = 30.0, 1.2, 1e-3
    diagram, context = _one_link_loop(kp, kd, delay_samples, period)
    model = linearize(diagram, context, period=period)
    margins = margins_of(model.loop_at(0), period)

    def loop(w):
        z = complex(math.cos(w * period), math.sin(w * period))
        return z ** -delay_samples * (kp * period ** 2 * (z + 1) / (2 * J * (z - 1) ** 2)
                                      + kd * period / (J * (z - 1)))

    low, high = 1.0, 500.0  # |L| falls through 1 once between these
    for _ in range(200):
        middle = math.sqrt(low * high)
        low, high = (middle, high) if abs(loop(middle)) > 1 else (low, middle)
    crossover = math.sqrt(low * high)
    phase_margin = 180.0 + math.degrees(np.angle(loop(crossover)))
    assert margins.crossover_rad_s == pytest.approx(crossover, rel=1e-8)
    assert margins.phase_margin_deg == pytest.approx(phase_margin, rel=1e-7)
    # Each sample of pure delay costs w_c T of phase and leaves the crossover.
    no_delay = margins_of(linearize(*_one_link_loop(kp, kd, 0, period)).loop_at(0), 0.0)
    assert abs(margins.phase_margin_deg - (no_delay.phase_margin_deg - math.degrees(
        crossover * period * (delay_samples + 0.5)))) < 0.05


def test_the_fair_gain_bound_is_the_closed_forms():
    scenario = load_scenario("paper-experiment")
    poles = joint_poles(scenario)
    for from_diagram, closed_form in zip(poles, linearized_error_poles(
            scenario.controllers["saturated-rise"].gains)):
        np.testing.assert_allclose(np.sort_complex(from_diagram), np.sort_complex(closed_form),
                                   rtol=1e-9)
    np.testing.assert_allclose(loop_speed_bound(scenario, "rise"), [45.26, 26.84], atol=0.01)


def test_the_paper_loops_margins_without_friction_are_the_hand_formulas():
    """At rest, without friction, broken at the law's output u, each joint's loop is
    C(s)/s^2 of the hand calculation of docs/margins.md:
    L = gamma1 k ((s + alpha1)(s + gamma2) + 1) / (s^3 (s + gamma1 + gamma2))."""
    scenario = apply_overrides(load_scenario("paper-experiment"), {
        "trajectory": {"amplitude_deg": [0.0, 0.0], "offset_deg": [0.0, 0.0]},
        "initial_position_deg": [0.0, 0.0], "duration_s": 0.2, "steady_state_from_s": 0.1})
    result = scenario_margins(scenario, break_at="control", points=1, without_friction=True)
    g = scenario.controllers["saturated-rise"].gains
    for i, margins in enumerate(result.margins[0]):
        a1, a2, a3, g1, g2 = (getattr(g, k)[i] for k in ("alpha1", "alpha2", "alpha3", "gamma1",
                                                          "gamma2"))
        k = a2 + a3 + g2 - a1

        def hand(w, a1=a1, g1=g1, g2=g2, k=k):
            s = 1j * w
            return g1 * k * ((s + a1) * (s + g2) + 1) / (s ** 3 * (s + g1 + g2))

        assert abs(hand(margins.crossover_rad_s)) == pytest.approx(1.0, rel=1e-8)
        assert margins.phase_margin_deg == pytest.approx(
            180 + math.degrees(np.angle(hand(margins.crossover_rad_s))), abs=1e-6)
    assert [round(m.crossover_rad_s, 1) for m in result.margins[0]] == [45.9, 26.9]
    assert [round(m.phase_margin_deg, 1) for m in result.margins[0]] == [24.9, 2.1]


@pytest.mark.slow
def test_margins_of_the_hardware_loop(tmp_path, capsys):
    """The sampled chain lowers joint 2's phase margin by the phase it costs at crossover,
    and the command prints that number."""
    out = tmp_path / "margins"
    assert run_cli(["margins", "--scenario", "paper-experiment-hardware", "--points", "2",
                    "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    document = json.loads((out / "margins.json").read_text())
    joint2 = document["summary"][1]
    lost = joint2["continuous_phase_margin_deg"] - joint2["phase_margin_deg"]["median"]
    assert 1.0 < joint2["delay_phase_deg"] < 5.0
    assert lost == pytest.approx(joint2["delay_phase_deg"], abs=0.5)
    assert f"costs {joint2['delay_phase_deg']:.3g} deg" in printed
    assert 0.5e-3 < joint2["delay_ms"] * 1e-3 < 3e-3  # more than the hold's T/2, < 3 T
    for name in ("margins.md", "bode.png", "nyquist.png"):
        assert (out / name).stat().st_size > 1000
    assert all(point["stable"] for point in document["points"])


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["pid-antiwindup", "adaptive-bounded"])
def test_margins_runs_for_the_baselines(tmp_path, controller):
    out = tmp_path / controller
    assert run_cli(["margins", "--controller", controller, "--points", "2", "--out", str(out),
                    "--quiet"]) == 0
    summary = json.loads((out / "margins.json").read_text())["summary"]
    assert [row["channel"] for row in summary] == ["joint1", "joint2"]  # the model's names
    assert all(math.isfinite(row["crossover_rad_s"]["median"]) for row in summary)


@pytest.mark.slow
def test_margins_of_a_users_three_link_arm(tmp_path):
    # Effort limits 40, 20, 13.3 N m: the scenario's torque limits are within them.
    (tmp_path / "chain3.urdf").write_text(chain_urdf(3, effort=40.0))
    scenario = tmp_path / "chain3.yaml"
    scenario.write_text(
        f"model: {tmp_path / 'chain3.urdf'}\nduration_s: 4\nsteady_state_from_s: 2\n"
        "initial_position_deg: [0, 0, 0]\ninitial_velocity_deg_s: [0, 0, 0]\n"
        "trajectory: {offset_deg: [10, 10, 10], amplitude_deg: [20, 20, 20], "
        "frequency_rad_s: [2, 2, 2], ramp_per_s3: [1, 1, 1]}\n"
        "torque_limits_nm: [40, 20, 10]\n"
        "friction: {stribeck_nm: [0, 0, 0], stribeck_fast_s_per_rad: [20, 20, 20], "
        "stribeck_slow_s_per_rad: [5, 5, 5], coulomb_nm: [0, 0, 0], "
        "coulomb_sharpness_s_per_rad: [5, 5, 5], viscous_nm_s_per_rad: [0.1, 0.1, 0.1]}\n"
        "controllers:\n"
        "  saturated-rise:\n    gains: {alpha1: [6, 6, 6], alpha2: [8, 8, 8], "
        "alpha3: [45, 45, 45], gamma1: [30, 15, 8], gamma2: [20, 20, 20], beta: [1, 1, 1]}\n"
        "  pid-antiwindup: {kp: [300, 100, 30], ki: [300, 100, 30], kd: [30, 10, 3]}\n")
    out = tmp_path / "out"
    assert run_cli(["margins", "--scenario", str(scenario), "--points", "2", "--out", str(out),
                    "--quiet"]) == 0
    summary = json.loads((out / "margins.json").read_text())["summary"]
    assert [row["channel"] for row in summary] == ["j0", "j1", "j2"]  # the model's names
    # With M_hat = M the joints decouple to first order: each joint's crossover is near the
    # frictionless hand formula's for its gains (within the coupling and the friction).
    for row in summary:
        assert 20 < row["crossover_rad_s"]["median"] < 60


def test_bad_margins_options_are_refused(tmp_path, capsys):
    out = tmp_path / "out"
    assert run_cli(["margins", "--points", "0", "--out", str(out)]) == 2
    assert run_cli(["margins", "--break-at", "elbow", "--out", str(out)]) == 2
    assert run_cli(["margins", "--points", "5000", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "points must be a whole number from 1 to 1000; got 5000" in err
    assert not out.exists()


def _abcd(numerator, denominator, period=0.0):
    control = require("control")
    system = control.ss(control.tf(numerator, denominator, period))
    return system.A, system.B, system.C, system.D


def test_margins_of_loops_whose_margins_are_known_in_closed_form():
    """``K / (s (s + 1) (s + 2))``: the phase is -180 deg at w = sqrt(2), where |L| = K / 6,
    so the gain may rise 6 / K (up: 9.54 dB at K = 2), and not fall to instability (none
    down). ``K (s + 1)^2 / s^3``: the phase is -180 deg at w = 1, where |L| = 2 K, so with K =
    2 the loop is stable and goes unstable if the gain falls by 4 (down: -12.04 dB)."""
    up = margins_of(_abcd([2.0], [1.0, 3.0, 2.0, 0.0]), 0.0)
    assert up.gain_margin_up_db == pytest.approx(20 * math.log10(3.0), abs=1e-3)
    assert up.gain_margin_down_db == -math.inf
    w = np.roots([1.0, 0.0, 5.0, 0.0, 4.0, 0.0, -4.0])  # |2 / (jw (jw + 1)(jw + 2))| = 1
    w = float(w[(np.abs(w.imag) < 1e-9) & (w.real > 0)].real[0])
    assert up.crossover_rad_s == pytest.approx(w, rel=1e-4)
    phase = -90.0 - math.degrees(math.atan(w) + math.atan(w / 2.0))
    assert up.phase_margin_deg == pytest.approx(180.0 + phase, abs=1e-2)
    down = margins_of(_abcd([2.0, 4.0, 2.0], [1.0, 0.0, 0.0, 0.0]), 0.0)
    assert down.gain_margin_down_db == pytest.approx(-20 * math.log10(4.0), abs=1e-3)
    assert down.gain_margin_up_db == math.inf


def test_the_stability_verdict_of_a_linear_loop():
    """Closed by ``w = y`` (here ``C = 0``: the poles are A's): Re s <= 0 (continuous) and
    |z| <= 1 (sampled), to a rounding tolerance; integrators on the boundary are stable."""
    def model(a, period=0.0):
        a = np.asarray(a, dtype=float)
        return LinearModel(A=a, B=np.zeros((len(a), 1)), C=np.zeros((1, len(a))),
                           D=np.zeros((1, 1)), period=period, time=0.0, w0=np.zeros(1),
                           y0=np.zeros(1))

    assert closed_loop_stable(model([[0.0, 1.0], [-4.0, -1.0]]))      # damped oscillator
    assert closed_loop_stable(model([[0.0, 1.0], [0.0, 0.0]]))        # double integrator
    assert not closed_loop_stable(model([[0.0, 1.0], [1.0, 0.0]]))    # poles +-1
    assert not closed_loop_stable(model([[0.01, 1.0], [-4.0, 0.01]]))  # a growing oscillation
    assert closed_loop_stable(model([[0.5, 0.0], [0.0, 1.0]], 1e-3))  # |z| <= 1
    assert not closed_loop_stable(model([[1.001]], 1e-3))
    assert not closed_loop_stable(model([[-1.5]], 1e-3))
