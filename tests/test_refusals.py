"""Bad input is refused before any work: exit 2 (or 1 for a study whose runs failed), one
line on stderr without a traceback, an earlier output folder left byte for byte, no staging
file left, and (where a test says "before") before any run or cluster started (``forbid_work``).
The cases are those a careless user met (issue 14)."""

import hashlib
import os
import shutil
import sys

import pytest
from helpers import chain_urdf, forbid_work, paper_gains, require, run_cli

from satrise_drake import FrictionParams, JointFriction, SaturatedRiseController
from satrise_drake.systems import SaturatedRiseGains
from satrise_drake.systems.sensors import EncoderQuantizer, PositionNoise

QUICK = ["--duration", "0.1", "--steady-from", "0.05", "--quiet"]


@pytest.fixture(scope="module")
def earlier_output(tmp_path_factory):
    """A complete output folder of an earlier run, to be left as it is."""
    folder = tmp_path_factory.mktemp("earlier") / "out"
    assert run_cli(["simulate", "--controller", "pid-antiwindup", "--out", str(folder), *QUICK]) == 0
    return folder


@pytest.fixture
def out(earlier_output, tmp_path):
    folder = tmp_path / "work" / "out"
    shutil.copytree(earlier_output, folder)
    return folder


def digest(folder) -> dict:
    return {name: hashlib.sha256((folder / name).read_bytes()).hexdigest()
            for name in sorted(os.listdir(folder))}


def refused(capsys, args, out, message, code=2):
    """Runs the command; checks the refusal and that nothing changed or was left behind."""
    before = digest(out) if out.exists() else None
    siblings = sorted(os.listdir(out.parent)) if out.parent.exists() else None
    result = run_cli(args)
    err = capsys.readouterr().err
    assert result == code, err
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert len(err) < 400, err  # a line, not a file
    if before is not None:
        assert digest(out) == before
    if siblings is not None:
        assert sorted(os.listdir(out.parent)) == siblings  # no staging folder left
    return err


def scenario_file(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


SCENARIOS = {
    "switch resolution above the largest step":
        ("simulation:\n  switch_resolution_s: 0.01\n", "must not exceed"),
    "unknown integration scheme":
        ("simulation:\n  simulator:\n    integration_scheme: warp_drive\n", "integration_scheme"),
    "payload far outside its link":
        ("payload:\n  mass_kg: 0.3\n  distance_m: 1.0e200\n", "payload.distance_m"),
    "a key written twice": ("duration_s: 1\nduration_s: 2\n", "appears twice"),
    "a hidden root key": ("_notes: 1\n", "unknown field '_notes'"),
    "a seed that is not whole":
        (("control_period_s: 0.001\nsensors:\n  position_noise:\n    std_rad: 1.0e-5\n"
         "    seed: 1.5\n"), "whole number"),
    "encoder counts that are not whole":
        ("control_period_s: 0.001\nsensors:\n  encoder:\n    counts_per_rev: 1000.5\n",
         "whole number"),
    "logs at 100 MHz": ("simulation:\n  log_period_s: 1.0e-8\n", "log_period_s"),
    "a controller at 1 GHz": ("control_period_s: 1.0e-9\n", "control_period_s"),
    "a largest step of a nanosecond":
        ("simulation:\n  simulator:\n    max_step_size: 1.0e-9\n  switch_resolution_s: 1.0e-9\n",
         "at least"),
    "a scenario that is not a mapping": ("just words\n", "must be a mapping"),
    "a mistyped list": ("torque_limits_nm: [60, fifteen]\n", "must be a list of numbers"),
    "a two-hour scenario": ("duration_s: 7200\n", "above the limit"),
}


@pytest.mark.parametrize("case", sorted(SCENARIOS))
def test_bad_scenario_files(tmp_path, capsys, out, case):
    text, message = SCENARIOS[case]
    path = scenario_file(tmp_path, text)
    refused(capsys, ["simulate", "--scenario", path, "--out", str(out), *QUICK], out, message)


def test_a_controller_model_of_another_arm(tmp_path, capsys, out):
    (tmp_path / "chain3.urdf").write_text(chain_urdf(3))
    path = scenario_file(tmp_path, f"controller_model: {tmp_path / 'chain3.urdf'}\n")
    refused(capsys, ["simulate", "--scenario", path, "--out", str(out), *QUICK], out,
            "'controller_model'")


def test_a_body_of_negative_mass(tmp_path, capsys, out):
    urdf = chain_urdf(2).replace("<mass value='1.0'/>", "<mass value='-1.0'/>", 1)
    (tmp_path / "bad.urdf").write_text(urdf)
    path = scenario_file(tmp_path, f"model: {tmp_path / 'bad.urdf'}\n")
    refused(capsys, ["simulate", "--scenario", path, "--out", str(out), *QUICK], out,
            "central inertia")


def test_a_file_that_is_no_scenario_is_not_echoed(capsys, out):
    if not os.path.isfile("/etc/passwd"):
        pytest.skip("no /etc/passwd here")
    err = refused(capsys, ["simulate", "--scenario", "/etc/passwd", "--out", str(out), *QUICK],
                  out, "must be a mapping")
    assert "root:" not in err or len(err) < 200


def test_a_huge_file_is_not_read(tmp_path, capsys, out):
    path = tmp_path / "big.yaml"
    path.write_text("x" * 3_000_000)
    refused(capsys, ["simulate", "--scenario", str(path), "--out", str(out), *QUICK], out,
            "above the limit")


@pytest.mark.parametrize("args, message", [
    (["--duration", "1e9", "--steady-from", "1"], "above the limit"),
    (["--duration", "0.1"], "not within the 0.1 s runs"),
    (["--duration", "0.1", "--steady-from", "0.05", "--fps", "1e7", "--html", "a.html"],
     "frames per second"),
])
def test_bad_options_of_a_run(tmp_path, capsys, out, args, message):
    args = [str(tmp_path / a) if a == "a.html" else a for a in args]
    refused(capsys, ["simulate", "--out", str(out), "--quiet", *args], out, message)


def test_outputs_that_cannot_be_written_are_refused_before_the_run(tmp_path, capsys, out,
                                                                   monkeypatch):
    forbid_work(monkeypatch)
    refused(capsys, ["simulate", "--out", "", *QUICK], out, "must be a path")
    refused(capsys, ["simulate", "--out", str(out), "--html", "", *QUICK], out,
            "must be a path")
    refused(capsys, ["simulate", "--out", str(out), "--html", str(tmp_path), *QUICK], out,
            "is a folder")
    a_file = tmp_path / "a-file"
    a_file.write_text("mine")
    refused(capsys, ["simulate", "--out", str(a_file), *QUICK], out, "not a folder")
    if os.geteuid() != 0:  # root may write anywhere
        refused(capsys, ["simulate", "--out", "/proc/1/x", *QUICK], out, "cannot write")
    home = tmp_path / "home"
    home.mkdir()
    (home / "thesis.tex").write_text("mine")
    refused(capsys, ["simulate", "--out", str(home), *QUICK], out,
            "did not write")
    assert (home / "thesis.tex").read_text() == "mine"


@pytest.mark.parametrize("text, message", [
    ("duration_s: abc\ncases:\n  - name: a\n", "'duration_s' must be a positive number"),
    ("duration_s: null\ncases:\n  - name: a\n", "'duration_s' must be a positive number"),
    ("base: [1]\ncases:\n  - name: a\n", "'base' must be a scenario"),
    ("duration_s: 1\ncases:\n  - name: a\n", "not within the 1 s runs"),
])
def test_bad_case_files(tmp_path, capsys, out, text, message):
    path = scenario_file(tmp_path, text, "cases.yaml")
    refused(capsys, ["robustness", "--cases", path, "--out", str(out), "--quiet"], out, message)


SWEEP = "base: paper-experiment\ncontrollers: [pid-antiwindup]\nduration_s: 0.2\n" \
        "steady_state_from_s: 0.1\n"


@pytest.mark.parametrize("extra, message", [
    ("samples: 1000000000\n", "above the limit"),
    (("samples: 2\nparameters:\n  - {path: 'initial_position_deg[0]', values: [1, 2]}\n"
     "duration_s: .inf\n"), "appears twice"),
])
def test_unbounded_sweeps_are_refused_before_the_cluster(tmp_path, capsys, out, extra, message,
                                                         monkeypatch):
    require("dask.distributed")
    forbid_work(monkeypatch)
    path = scenario_file(tmp_path, SWEEP + extra, "s.sweep.yaml")
    refused(capsys, ["sweep", "--config", path, "--out", str(out)], out, message)


def test_an_infinite_sweep_and_a_file_as_its_output(tmp_path, capsys, out):
    require("dask.distributed")
    path = scenario_file(tmp_path, SWEEP.replace("duration_s: 0.2", "duration_s: .inf"),
                         "s.sweep.yaml")
    refused(capsys, ["sweep", "--config", path, "--out", str(out)], out, "must be positive")
    a_file = tmp_path / "a-file"
    a_file.write_text("mine")
    good = scenario_file(tmp_path, SWEEP, "good.sweep.yaml")
    refused(capsys, ["sweep", "--config", good, "--out", str(a_file)], out, "not a folder")
    assert a_file.read_text() == "mine"


def test_a_region_of_four_million_runs_is_refused(capsys, out, monkeypatch):
    require("dask.distributed")
    forbid_work(monkeypatch)
    refused(capsys, ["region", "--controller", "pid-antiwindup", "--points", "2000",
                     "--out", str(out)], out, "above the limit")


@pytest.mark.slow
def test_studies_whose_runs_all_fail_write_their_table_and_exit_1(tmp_path, capsys):
    require("dask.distributed")
    require("optuna")
    sweep = scenario_file(tmp_path, SWEEP + "parameters:\n  - {path: payload.mass_kg, "
                                            "values: [-1.0, -2.0]}\n", "s.sweep.yaml")
    code = run_cli(["sweep", "--config", sweep, "--out", str(tmp_path / "sw"), "--workers", "1",
                    "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and "2 of 2 runs did not finish ok" in err, err
    assert (tmp_path / "sw" / "sweep.md").exists() and "No error distribution" in \
        (tmp_path / "sw" / "sweep.md").read_text()
    assert any(name.startswith("runs.") for name in os.listdir(tmp_path / "sw"))

    # The literal law (raw coordinates, no bounds) escapes in finite time from any offset.
    literal = scenario_file(tmp_path, paper_gains() + "    projection:\n"
                                      "      coordinates: raw\n", "literal.yaml")
    code = run_cli(["region", "--controller", "saturated-rise", "--scenario", literal,
                    "--points", "2", "--duration", "0.2", "--steady-from", "0.1",
                    "--out", str(tmp_path / "rg"), "--workers", "1", "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and "4 of 4 runs did not finish ok" in err, err
    assert (tmp_path / "rg" / "region.md").exists()

    # A trajectory so fast that the adaptive law's feedforward alone exceeds the torque
    # limits: every trial's controller refuses to be built (on the workers).
    heavy = scenario_file(tmp_path, "trajectory: {offset_deg: [45, 45], amplitude_deg: "
                                    "[60, 60], frequency_rad_s: [50.0, 50.0], "
                                    "ramp_per_s3: [100.0, 100.0]}\n" + paper_gains(), "fast.yaml")
    code = run_cli(["tune", "--controller", "adaptive-bounded", "--scenario", heavy,
                    "--trials", "2", "--duration", "0.2", "--steady-from", "0.1", "--workers",
                    "1", "--out", str(tmp_path / "tn"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and "no trial of 2 was feasible" in err, err
    assert not (tmp_path / "tn" / "gains.yaml").exists()
    assert "No trial was feasible" in (tmp_path / "tn" / "tune.md").read_text()


def test_the_api_refuses_what_the_files_refuse():
    empty = SaturatedRiseGains(*([[]] * 6))
    with pytest.raises(ValueError, match="gamma1' must have at least one entry"):
        SaturatedRiseController(empty)
    for bad in (None, {"alpha1": [1.0, 1.0]}):
        with pytest.raises(TypeError, match="gains must be SaturatedRiseGains"):
            SaturatedRiseController(bad)
    for value in ([True, True], ["6.2", "6.0"]):
        with pytest.raises(ValueError, match="gain 'alpha1' must be a list of numbers"):
            SaturatedRiseController(SaturatedRiseGains(alpha1=value))
    with pytest.raises(ValueError, match="gain 'gamma1' has 1 entries"):
        SaturatedRiseController(SaturatedRiseGains(gamma1=[52.0]))
    with pytest.raises(ValueError, match="friction 'coulomb_nm' has 1 entries"):
        JointFriction(FrictionParams(coulomb_nm=[1.0]))
    with pytest.raises(ValueError, match="num_joints must be a whole number"):
        PositionNoise(-1, 1e-5, 1e-3)
    with pytest.raises(ValueError, match="num_joints must be a whole number"):
        EncoderQuantizer(0, 1000)


def test_a_second_writer_of_a_folder_is_refused(capsys, out):
    from satrise_drake.outputs.files import output_lock

    with output_lock(str(out)):  # as another process would hold it
        import subprocess
        result = subprocess.run([sys.executable, "-m", "satrise_drake.cli", "simulate",
                                 "--out", str(out), *QUICK], capture_output=True, text=True,
                                check=False, timeout=120)
    assert result.returncode == 2 and "being written by another process" in result.stderr
