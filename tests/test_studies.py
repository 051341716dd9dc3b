"""Sweeps, tuning and the region map on a small LocalCluster (two workers)."""

import copy
import math

import numpy as np
import pytest
from helpers import require, run_cli

from satrise_drake.assembly import load_scenario
from satrise_drake.assembly.registry import gain_space
from satrise_drake.assembly.scenario import apply_overrides, load_gains_file
from satrise_drake.runs.simulate import Runner, simulate
from satrise_drake.studies.parameters import Parameter, apply_value, cases
from satrise_drake.studies.sweep import load_sweep_config, run_sweep

require("dask.distributed")
require("optuna")

SWEEP = """
base: paper-experiment
controllers: [pid-antiwindup, saturated-rise]
duration_s: 0.4
steady_state_from_s: 0.2
samples: 2
seed: 3
parameters:
  - {path: "initial_position_deg[0]", uniform: [300, 420]}
  - {path: friction.coulomb_nm, scale: true, uniform: [0.8, 1.2]}
  - {path: payload.mass_kg, values: [-1.0, 0.2]}
"""


@pytest.fixture(scope="module")
def client():
    from satrise_drake.studies.cluster import dask_client

    with dask_client(workers=2) as c:
        yield c


@pytest.fixture
def sweep_file(tmp_path):
    path = tmp_path / "s.sweep.yaml"
    path.write_text(SWEEP)
    return path


def _cli(capsys, args):
    code = run_cli(args)
    return code, capsys.readouterr().err


def _table(rows):
    """The rows without wall times, NaN as None (so that equal tables compare equal)."""
    return [{k: (None if isinstance(v, float) and math.isnan(v) else v)
             for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_apply_value_sets_scales_and_names_bad_paths():
    s = load_scenario()
    apply_value(s, "initial_position_deg[1]", 10.0)
    assert s.initial_position_deg == [360.0, 10.0]
    apply_value(s, "friction.coulomb_nm", 2.0, scale=True)
    assert s.friction.coulomb_nm == pytest.approx([2 * 7.376, 2 * 0.6357])
    apply_value(s, "payload.mass_kg", 0.3)
    assert s.payload.mass_kg == 0.3
    for path, message in (("friction.nope", "no field 'nope'"), ("payload.link", "not a number"),
                          ("initial_position_deg[5]", "index out of range"), ("a..b", "form"),
                          ("disturbance.sine_amplitude_nm", "the list is empty")):
        with pytest.raises(ValueError, match=message):
            apply_value(s, path, 1.0)


def test_cases_are_the_grid_crossed_with_seeded_draws():
    params = [Parameter(path="payload.mass_kg", values=[0.0, 0.1, 0.2]),
              Parameter(path="initial_position_deg[0]", uniform=[0.0, 1.0])]
    first, again = cases(params, 4, seed=9), cases(params, 4, seed=9)
    assert len(first) == 12 and first == again
    assert first != cases(params, 4, seed=10)
    assert sorted({c["payload.mass_kg"] for c in first}) == [0.0, 0.1, 0.2]
    assert all(0.0 <= c["initial_position_deg[0]"] <= 1.0 for c in first)


def test_sweep_file_errors_are_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    for text, message in (
            ("controllers: [nope]\n", "unknown controller 'nope'"),
            ("sample: 3\n", "unknown field 'sample'"),
            ("parameters:\n  - {path: payload.mass_kg}\n", "exactly one of"),
            ("parameters:\n  - {path: payload.mass_kg, uniform: [1, 0]}\n", "low < high"),
            ("parameters:\n  - {path: payload.mas, values: [1]}\n", "no field 'mas'")):
        path.write_text(text)
        with pytest.raises(ValueError, match=message):
            load_sweep_config(str(path))


def test_runner_reuse_gives_the_fresh_result():
    scenario = load_scenario()
    scenario.duration_s = 0.5
    fresh = simulate(scenario)
    runner = Runner(scenario)
    other = copy.deepcopy(scenario)
    other.initial_position_deg = [100.0, 20.0]
    other.friction = other.friction.scaled([1.3, 0.7])
    moved = runner.run(other)
    again = runner.run(scenario)
    np.testing.assert_array_equal(again["q"], fresh["q"])
    assert again.stats["integrator_steps"] == fresh.stats["integrator_steps"]
    assert np.max(np.abs(moved["q"] - fresh["q"])) > 1.0  # the other run really differed
    assert np.degrees(moved["q"][0, 0]) == pytest.approx(100.0)
    changed = copy.deepcopy(scenario)
    changed.torque_limits_nm = [50.0, 15.0]
    assert not runner.accepts(changed)
    with pytest.raises(ValueError, match="does not fit"):
        runner.run(changed)


@pytest.mark.slow
def test_sweep_is_the_same_on_one_and_two_workers(client, sweep_file):
    from satrise_drake.studies.cluster import dask_client

    config, base = load_sweep_config(str(sweep_file))
    counted = []
    two = run_sweep(config, base, client,
                    progress=lambda done, total: counted.append((done, total)))
    with dask_client(workers=1) as single:
        one = run_sweep(config, base, single)
    assert len(two) == 8 and counted[-1] == (8, 8)
    assert _table(one) == _table(two)
    # The invalid case (negative payload) is recorded as failed; the others ran.
    failed = [r for r in two if r["status"] == "failed"]
    assert len(failed) == 4 and all("payload.mass_kg" in r["message"] for r in failed)
    ok = [r for r in two if r["status"] == "ok"]
    assert len(ok) == 4 and all(math.isfinite(r["max_abs_torque_nm[0]"]) for r in ok)
    assert all(r["within_limits"] for r in ok)


@pytest.mark.slow
def test_sweep_command_writes_table_report_and_figures(tmp_path, sweep_file, capsys):
    out = tmp_path / "sweep"
    code, err = _cli(capsys, ["sweep", "--config", str(sweep_file), "--out", str(out),
                            "--workers", "2", "--quiet"])
    # The negative payloads fail (rows that say why): exit 1, with the table written.
    assert code == 1 and "4 of 8 runs did not finish ok" in err, err
    from satrise_drake.outputs.study import read_table

    rows = read_table(out / "runs.parquet")
    assert len(rows) == 8 and {"run", "case", "controller", "status", "message"} <= set(rows[0])
    report = (out / "sweep.md").read_text()
    assert "| saturated RISE | 2 | 0 | 2 |" in report and "runs per minute" in report
    assert (out / "error_distribution.png").stat().st_size > 5000
    assert (out / "worst_torque.png").stat().st_size > 5000
    code, err = _cli(capsys, ["sweep", "--config", str(tmp_path / "missing.yaml"), "--out",
                            str(tmp_path / "x")])
    assert code == 2 and "sweep file not found" in err and not (tmp_path / "x").exists()


def _rise_loop_speed(gains) -> np.ndarray:
    """Per joint, the largest |pole| of the RISE error loop linearised at zero (written out
    here from eqs. (6), (8), (11), (12) with the sign term left out and tau = M u)."""
    speeds = []
    for a1, a2, a3, g1, g2 in zip(gains.alpha1, gains.alpha2, gains.alpha3, gains.gamma1,
                                  gains.gamma2):
        k = a2 + a3 + g2 - a1
        a = np.array([[0, 1, 0, 0], [0, 0, 0, -g1], [1 - g1 * a1, -g1, -g1 - g2, 0],
                      [k * a1, k, k, 0]], dtype=float)
        speeds.append(np.abs(np.linalg.eigvals(a)).max())
    return np.array(speeds)


def test_the_shipped_pid_is_a_triple_pole_at_the_rise_loop_speed():
    """The shipped PID gains in closed form: m (s + w)^3, kd = 3 m w, kp = 3 m w^2,
    ki = m w^3, with w the RISE loop's speed and m each joint's smallest effective inertia
    1 / (M^-1)_ii of the closed-form two-link mass matrix, both computed here."""
    scenario = load_scenario()
    from satrise_drake.assembly.arm import load_arm, two_link_parameters

    p = two_link_parameters(load_arm(scenario.model))
    c2 = np.cos(np.linspace(-np.pi, np.pi, 3601))
    m11, m12, m22 = p.p1 + 2 * p.p3 * c2, p.p2 + p.p3 * c2, p.p2
    det = m11 * m22 - m12 ** 2
    m = np.array([np.min(det / m22), np.min(det / m11)])
    w = _rise_loop_speed(scenario.controllers["saturated-rise"].gains)
    np.testing.assert_allclose(scenario.controllers["pid-antiwindup"].kd, 3 * m * w, rtol=1e-4)
    np.testing.assert_allclose(scenario.controllers["pid-antiwindup"].kp, 3 * m * w ** 2, rtol=1e-4)
    np.testing.assert_allclose(scenario.controllers["pid-antiwindup"].ki, m * w ** 3, rtol=1e-4)
    # and the gain space's centre is that point
    gains = gain_space(scenario, "pid-antiwindup").gains(np.zeros(6))
    np.testing.assert_allclose(gains.kp, 3 * m * w ** 2, rtol=1e-4)
    with pytest.raises(ValueError, match="not searched"):
        gain_space(scenario, "saturated-rise")


def test_compass_tune_is_the_same_one_or_two_trials_at_a_time(client):
    from satrise_drake.studies.tune import tune

    scenario = load_scenario()
    scenario.steady_state_from_s = 0.3
    kwargs = {"trials": 4, "duration_s": 0.6, "sampler": "compass"}
    one = tune("pid-antiwindup", [scenario], client, batch=1, **kwargs)
    two = tune("pid-antiwindup", [scenario], client, batch=2, **kwargs)
    assert [t["trial"] for t in one.trials] == [0, 1, 2, 3]
    assert _table(one.trials) == _table(two.trials)
    values = [t["value"] for t in one.trials]
    assert all(t["feasible"] for t in one.trials) and one.best_value == min(values)
    # The first trial is the box's start point (w1 = w2 = w_max / 2, zeta = 0.7).
    space = gain_space(scenario, "pid-antiwindup")
    np.testing.assert_array_equal([one.trials[0][n] for n in space.names], space.start)
    # The second moves coordinate 0 (log w1/w_max of joint 1) up by the unit step, onto the
    # box's face at 0.
    assert one.trials[1]["log w1/w_max [0]"] == 0.0


@pytest.mark.slow
def test_tune_writes_a_gains_file_that_simulate_and_compare_accept(tmp_path, capsys):
    out = tmp_path / "tune"
    code, err = _cli(capsys, ["tune", "--controller", "pid-antiwindup", "--trials", "3",
                            "--duration", "0.6", "--workers", "2", "--out", str(out), "--quiet",
                            "--steady-from", "0.3"])
    assert code == 0, err
    gains = load_gains_file(str(out / "gains.yaml"))
    blocks = gains["controllers"]
    assert set(blocks) == {"pid-antiwindup"} and len(blocks["pid-antiwindup"]["kp"]) == 2
    tuned = apply_overrides(load_scenario(), gains)
    assert tuned.controllers["pid-antiwindup"].kp == pytest.approx(blocks["pid-antiwindup"]["kp"])
    assert (out / "history.parquet").exists() and "3 trials" in (out / "tune.md").read_text()
    code, err = _cli(capsys, ["simulate", "--controller", "pid-antiwindup", "--gains",
                                  str(out / "gains.yaml"), "--duration", "0.2", "--steady-from", "0.1", "--out",
                                  str(tmp_path / "sim"), "--quiet"])
    assert code == 0, err
    code, err = _cli(capsys, ["compare", "--gains", str(out / "gains.yaml"), "--duration", "0.2", "--steady-from", "0.1",
                            "--out", str(tmp_path / "cmp"), "--quiet", "--beside", ""])
    assert code == 0, err
    bad = tmp_path / "bad.yaml"
    bad.write_text("pid: {kp: [1, 2]}\n")
    code, err = _cli(capsys, ["simulate", "--gains", str(bad), "--out", str(tmp_path / "y")])
    assert code == 2 and "unknown controller 'pid'" in err


def test_tune_refuses_runs_that_end_before_their_steady_state(tmp_path, capsys):
    code, err = _cli(capsys, ["tune", "--controller", "pid-antiwindup", "--trials", "2",
                              "--duration", "0.6", "--workers", "1",
                              "--out", str(tmp_path / "t"), "--quiet"])
    assert code == 2 and "steady state starts at 10 s, not within the 0.6 s runs" in err
    assert not (tmp_path / "t").exists()


@pytest.mark.slow
def test_region_command_maps_a_small_grid(tmp_path, capsys):
    out = tmp_path / "region"
    code, err = _cli(capsys, ["region", "--controller", "pid-antiwindup", "--points", "2",
                            "--span-turns", "0.05", "--duration", "3", "--steady-from", "2",
                            "--workers", "2",
                            "--out", str(out), "--quiet"])
    assert code == 0, err
    from satrise_drake.outputs.study import read_table

    rows = read_table(out / "region.parquet")
    assert len(rows) == 4
    assert {r["offset_deg[0]"] for r in rows} == {-18.0, 18.0}
    assert all(r["converged"] for r in rows)  # 18 deg off: the PID catches every corner
    assert "4 runs on a 2 x 2 grid" in (out / "region.md").read_text()
    assert (out / "region.png").stat().st_size > 5000
    code, err = _cli(capsys, ["region", "--controller", "pid-antiwindup", "--duration", "3",
                              "--out", str(tmp_path / "r2"), "--quiet"])
    assert code == 2 and "steady state starts at 10 s" in err
