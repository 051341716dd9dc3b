"""The benchmark's peer and machinery (the benchmark itself is not a test: it measures)."""

import json

import numpy as np
import pytest
from helpers import require

from satrise_drake.assembly import load_scenario
from satrise_drake.assembly.experiment import build_experiment
from satrise_drake.bench.__main__ import main as bench_main
from satrise_drake.bench.peer import PaperLoopRhs, run_peer
from satrise_drake.bench.variants import max_deviation_deg, reference_e1
from satrise_drake.runs import simulate

require("scipy")


def _state_indices(experiment, context):
    """Where the plant's and the controller's states sit in the diagram's x_c."""
    plant, controller = experiment.loop.plant, experiment.loop.controller
    context.SetContinuousState(np.arange(context.num_continuous_states(), dtype=float))
    plant_index = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context))
    controller_index = controller.law_state(controller.GetMyContextFromRoot(context))
    return np.concatenate([plant_index, controller_index]).astype(int)


def test_peer_right_hand_side_is_the_drake_diagram():
    """The numpy loop and the Drake diagram give the same x' at random states and times
    (plant, friction, inertia shaping, saturation and the law: the peer is the same model).
    Lower torque limits than the paper's, which |M u| <= ||M|| gamma1 never reaches."""
    scenario = load_scenario()
    scenario.torque_limits_nm = [20.0, 3.0]
    experiment = build_experiment(scenario)
    diagram, plant, controller = experiment.diagram, experiment.loop.plant, experiment.loop.controller
    context = diagram.CreateDefaultContext()
    index = _state_indices(experiment, context)
    rhs = PaperLoopRhs(scenario)
    derivatives = diagram.AllocateTimeDerivatives()
    rng = np.random.default_rng(7)
    saturated = 0
    for _ in range(20):
        t = rng.uniform(0.0, 20.0)
        y = np.concatenate([rng.uniform(-4, 4, 2), rng.uniform(-3, 3, 2), rng.uniform(-1, 1, 4)])
        context.SetTime(t)
        plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), y[:4])
        controller_context = controller.GetMyMutableContextFromRoot(context)
        controller.set_law_state(controller_context, y[4:])
        controller.set_sign_mode_values(controller_context, np.sign(rhs.errors(t, y)[1]))
        diagram.CalcTimeDerivatives(context, derivatives)
        drake = derivatives.CopyToVector()[index]
        np.testing.assert_allclose(drake, rhs(t, y), rtol=1e-12, atol=1e-10)
        saturation = experiment.loop.saturation
        tau = saturation.get_output_port().Eval(saturation.GetMyContextFromRoot(context))
        saturated += int(np.any(np.abs(tau) >= [20.0, 3.0]))
    assert saturated > 0  # the torque limits were exercised too


@pytest.mark.slow
def test_peer_run_tracks_the_drake_run():
    scenario = load_scenario()
    drake = simulate(scenario, duration_s=1.0)
    peer = run_peer(scenario, rtol=1e-6, atol=1e-8, duration_s=1.0)
    assert peer.steps > 100 and peer.derivative_evaluations > 6 * peer.steps
    assert sum(peer.sign_switches) > 0
    assert max_deviation_deg(peer.e1, drake["e1"]) < 0.05
    assert np.degrees(abs(peer.e1[0, 0])) == pytest.approx(360.0)


def test_reference_is_stored_and_renewed_with_the_scenario(tmp_path):
    scenario = load_scenario()
    scenario.duration_s = 0.2
    messages = []
    first = reference_e1(scenario, "sampled", tmp_path, log=messages.append)
    assert (tmp_path / "reference-sampled.npz").exists() and len(messages) == 1
    again = reference_e1(scenario, "sampled", tmp_path, log=messages.append)
    np.testing.assert_array_equal(first, again)
    assert len(messages) == 1  # read back, not recomputed
    scenario.controllers["saturated-rise"].gains.beta = [4.0, 4.0]
    reference_e1(scenario, "sampled", tmp_path, log=messages.append)
    assert "recomputing" in messages[1]
    with pytest.raises(ValueError, match="unknown reference family"):
        reference_e1(scenario, "exact", tmp_path)


@pytest.mark.slow
def test_bench_writes_its_table(tmp_path, capsys):
    assert bench_main(["--duration", "0.3", "--no-sweep", "--out", str(tmp_path)]) == 0
    results = json.loads((tmp_path / "results.json").read_text())
    names = [row["variant"] for row in results["variants"]]
    assert names == ["witness", "plain", "sampled", "hardware", "peer"]
    for row in results["variants"]:
        assert row["wall_time_s"] > 0 and row["integrator_steps"] > 0
        assert row["max_e1_deviation_deg"] >= 0
    assert results["variants"][0]["switch_events"] is not None
    cost = results["controller_cost"]
    assert 0 < cost["sampled_us_per_sample"] < cost["budget_us"]
    loop = results["loop_derivative"]
    # The loop's evaluation holds the plant's and the law's (a Python callback): several
    # times the plant alone, far from a hundred.
    assert 1.5 < loop["loop_us"] / loop["plant_us"] < 100
    deviation = {row["variant"]: row["max_e1_deviation_deg"] for row in results["variants"]}
    # Each variant against its own tight reference: the continuous forms to hundredths of a
    # degree in 0.3 s, the sampled one (the same sample instants) to far less.
    assert deviation["witness"] < 0.05 and deviation["plain"] < 0.05
    assert deviation["sampled"] < 1e-3
    assert {t["name"] for t in results["targets"]} >= {"witness speed-up over the matched peer",
                                                       "hardware real-time factor"}
    text = (tmp_path / "results.md").read_text()
    assert "time / peer" in text and "us per 1 kHz sample" in text
    assert "| witness |" in text and "| hardware |" in text and "| peer (matched) |" in text
    assert "times one of the MultibodyPlant alone" in text
    assert "## Before" not in text  # no earlier results in tmp_path
    # The published arm's lines, as long as the others (0.3 s).
    arm = results["arm"]
    assert arm["joints"] == 7 and arm["duration_s"] == 0.3
    assert [line["variant"] for line in arm["lines"]] == [
        "continuous", "continuous, fine", "sampled", "plant floor"]
    assert all(line["all_finite"] and line["real_time_factor"] > 0 for line in arm["lines"])
    assert 0 < arm["controller_cost"]["sampled_us_per_sample"] < 1000
    assert "## 7 joints: the `panda` scenario (0.3 s, saturated RISE)" in text
    # An earlier run is set beside this one.
    (tmp_path / "earlier.json").write_text(json.dumps({**results, "label": "earlier"}))
    assert bench_main(["--duration", "0.3", "--no-sweep", "--arm", "", "--out", str(tmp_path),
                       "--previous", str(tmp_path / "earlier.json")]) == 0
    assert "## Before: earlier" in (tmp_path / "results.md").read_text()
    assert bench_main(["--duration", "-1", "--out", str(tmp_path)]) == 2
    assert "--duration must be positive" in capsys.readouterr().err


@pytest.mark.slow
def test_sweep_throughput_runs_on_one_and_two_workers():
    require("dask.distributed")
    from satrise_drake.bench.__main__ import sweep_throughput

    result = sweep_throughput("paper-experiment", cases=1, duration_s=0.2)
    assert result["runs"] == 3 and result["ok_1"] == 3 and result["ok_2"] == 3
    assert result["runs_per_minute_1"] > 0 and result["runs_per_minute_2"] > 0
    assert result["ratio"] == pytest.approx(result["runs_per_minute_2"] / result["runs_per_minute_1"])
