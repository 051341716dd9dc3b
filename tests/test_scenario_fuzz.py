"""Random scenario documents, valid and corrupted, through ``satrise-drake simulate``: each
either runs a short simulation whose signals are finite and inside the limits, or is refused
with exit 2 and one line, leaving no output folder (issue 14).

The documents start from the paper's scenario and change some of its fields to values a user
could mean (physical ranges), or corrupt them (wrong type, sign, size, non-finite, unknown or
repeated keys, broken YAML). ``FUZZ_EXAMPLES`` sets the number of examples (60 by default),
``FUZZ_RANDOM=1`` draws new documents, ``FUZZ_SHOW=FILE`` appends each refusal to FILE;
the search is derandomized so that CI runs the same documents every time."""

import copy
import json
import math
import os

import numpy as np
import pytest
import yaml
from helpers import require, run_cli

from satrise_drake.assembly.registry import controller_names
from satrise_drake.assembly.scenario import load_scenario, scenario_path

hypothesis = require("hypothesis")
st = hypothesis.strategies

pytestmark = pytest.mark.slow

EXAMPLES = int(os.environ.get("FUZZ_EXAMPLES", "60"))
STATS = {"examples": 0, "ran": 0, "refused": 0}


WINDOW = ("duration_s", "steady_state_from_s")


def base_document() -> dict:
    with open(scenario_path("paper-experiment"), encoding="utf-8") as f:
        document = yaml.safe_load(f)
    # The run's window first, so that a document cut short still runs briefly.
    return {"duration_s": 0.05, "steady_state_from_s": 0.02,
            **{k: v for k, v in document.items() if k not in WINDOW}}


def pair(low, high):
    return st.lists(st.floats(low, high), min_size=2, max_size=2)


# Fields a user sets, and values they could mean (two joints).
MEANT = {
    ("duration_s",): st.floats(0.03, 0.12),
    ("initial_position_deg",): pair(-400.0, 400.0),
    ("initial_velocity_deg_s",): pair(-200.0, 200.0),
    ("torque_limits_nm",): pair(1.0, 100.0),
    ("trajectory", "offset_deg"): pair(-90.0, 90.0),
    ("trajectory", "amplitude_deg"): pair(0.0, 90.0),
    ("trajectory", "frequency_rad_s"): pair(0.0, 5.0),
    ("trajectory", "ramp_per_s3"): pair(0.0, 2.0),
    ("friction", "coulomb_nm"): pair(0.0, 10.0),
    ("friction", "viscous_nm_s_per_rad"): pair(0.0, 10.0),
    ("friction", "stribeck_nm"): pair(0.0, 2.0),
    ("controllers", "saturated-rise", "gains", "alpha1"): pair(0.5, 20.0),
    ("controllers", "saturated-rise", "gains", "alpha2"): pair(0.5, 20.0),
    ("controllers", "saturated-rise", "gains", "gamma1"): pair(1.0, 60.0),
    ("controllers", "saturated-rise", "gains", "beta"): pair(0.1, 10.0),
    ("controllers", "saturated-rise", "sign_mode"): st.sampled_from(["witness", "plain"]),
    ("controllers", "pid-antiwindup", "kp"): pair(0.0, 6000.0),
    ("controllers", "pid-antiwindup", "kd"): pair(0.0, 150.0),
    ("control_period_s",): st.sampled_from([0.0, 5e-4, 1e-3, 2e-3]),
    ("sensors", "encoder", "counts_per_rev"): st.sampled_from([4096, 614400]),
    ("sensors", "position_noise", "std_rad"): st.floats(0.0, 1e-4),
    ("sensors", "position_noise", "seed"): st.integers(0, 2 ** 31),
    ("sensors", "velocity_estimate", "filter_cutoff_hz"): st.sampled_from([0.0, 50.0, 170.0]),
    ("disturbance", "sine_amplitude_nm"): pair(0.0, 10.0),
    ("disturbance", "sine_frequency_rad_s"): pair(0.0, 20.0),
    ("payload", "mass_kg"): st.floats(0.0, 2.0),
    ("payload", "distance_m"): st.floats(0.0, 0.35),
    ("actuator_limit_scale",): st.floats(0.2, 1.0),
    ("controller_inertia_scale",): st.floats(0.5, 2.0),
    ("sensors", "position_freeze", "start_s"): st.floats(0.0, 0.05),
    ("sensors", "position_freeze", "duration_s"): st.floats(0.0, 0.05),
    ("simulation", "simulator", "integration_scheme"):
        st.sampled_from(["runge_kutta2", "runge_kutta3", "radau3", "implicit_euler"]),
    ("simulation", "simulator", "accuracy"): st.sampled_from([1e-5, 1e-4, 1e-3]),
    ("simulation", "switch_resolution_s"): st.sampled_from([1e-5, 1e-4, 1e-3]),
    ("simulation", "log_period_s"): st.sampled_from([1e-4, 1e-3, 5e-3]),
}

# What a careless hand or a broken file puts in a field instead.
CORRUPT = st.one_of(
    st.sampled_from([-1.0, 0.0, -1e-9, math.nan, math.inf, -math.inf, None, True, "abc", "",
                     [], [1.0], [1.0, 2.0, 3.0], ["6.2", "6.0"], [math.nan, 1.0],
                     {"a": 1}, 1e300, 1e6, 1e12, 1.5]),
    st.text(max_size=8),
)


@st.composite
def documents(draw):
    """(YAML text, the document or None where the text itself was broken, corrupted?)"""
    document = base_document()
    corrupted = False
    for path in draw(st.lists(st.sampled_from(sorted(MEANT)), max_size=5, unique=True)):
        set_path(document, path, draw(MEANT[path]))
    if draw(st.booleans()):
        corrupted = True
        kind = draw(st.sampled_from(["value", "value", "value", "unknown key", "hidden key"]))
        if kind == "value":
            set_path(document, draw(st.sampled_from(sorted(MEANT))), draw(CORRUPT))
        elif kind == "unknown key":
            path = draw(st.sampled_from(sorted(MEANT)))
            set_path(document, path[:-1] + ("colour",), 1.0)
        else:
            document["_comment"] = "x"
    controller = draw(st.sampled_from(controller_names()))
    text = yaml.safe_dump(document, sort_keys=False)
    window_chars = text.index("\n", text.index("steady_state_from_s")) + 1
    if draw(st.integers(0, 9)) == 0:
        corrupted = True
        text = draw(st.sampled_from([
            text + "duration_s: 0.04\n",            # a key twice
            text[: draw(st.integers(window_chars, len(text)))] + "\n  - [",  # cut off
            "\t" + text,
            text.replace(":", "", 1),
        ]))
    return text, controller, corrupted


def set_path(document: dict, path: tuple, value):
    node = document
    for key in path[:-1]:
        node = node.setdefault(key, {})
        if not isinstance(node, dict):
            return
    node[path[-1]] = copy.deepcopy(value)


def check_run(out, path):
    scenario = load_scenario(str(path))  # what ran: the document over the defaults
    with open(out / "summary.json", encoding="utf-8") as f:
        summary = json.load(f)
    assert summary["all_finite"] is True
    log = np.load(out / "log.npz")
    for name in log.files:
        assert np.all(np.isfinite(log[name])), name
    limits = scenario.actuator_limits_nm
    # The Saturation block's bound, to rounding.
    assert np.all(np.abs(log["tau"]) <= limits * (1 + 1e-12) + 1e-12)
    assert log["t"][-1] <= scenario.duration_s + 1e-9
    assert summary["duration_s"] == pytest.approx(scenario.duration_s)
    assert scenario.duration_s <= 1.5  # the longest a drawn document asks for


@hypothesis.settings(max_examples=EXAMPLES, deadline=None, derandomize=not os.environ.get("FUZZ_RANDOM"), database=None,
                     suppress_health_check=list(hypothesis.HealthCheck))
@hypothesis.given(documents())
def test_a_document_runs_within_limits_or_is_refused(tmp_path_factory, capsys, case):
    text, controller, corrupted = case
    check_document(tmp_path_factory.mktemp("fuzz"), capsys, text, controller, corrupted)


def check_document(folder, capsys, text, controller, corrupted) -> int:
    """Runs one document through ``simulate``; checks it ran within limits or was refused in
    one line leaving nothing; returns the exit code."""
    path = folder / "scenario.yaml"
    path.write_text(text)
    out = folder / "out"
    capsys.readouterr()
    code = run_cli(["simulate", "--scenario", str(path), "--controller", controller,
                    "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    STATS["examples"] += 1
    assert code in (0, 2), f"exit {code}: {err[-600:]}\n{text}"
    if code == 2:
        STATS["refused"] += 1
        if os.environ.get("FUZZ_SHOW"):
            with open(os.environ["FUZZ_SHOW"], "a", encoding="utf-8") as f:
                f.write(f"{corrupted} {err.strip()[:150]}\n")
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert len(err) < 600, err  # a line (with the known fields), not a file
        assert not out.exists()
        assert os.listdir(folder) == ["scenario.yaml"], os.listdir(folder)  # nothing staged
    else:
        STATS["ran"] += 1
        assert not (corrupted and "_comment" in text), "a hidden key was accepted"
        check_run(out, path)
    return code


def test_the_check_tells_a_run_from_a_refusal(tmp_path_factory, capsys):
    """The harness on two fixed documents: the paper's (briefly) runs, the same with a
    negative gain is refused; and, after the drawn documents (run first), both outcomes were
    seen among them."""
    drawn = dict(STATS)
    text = yaml.safe_dump(base_document(), sort_keys=False)
    assert check_document(tmp_path_factory.mktemp("fuzz"), capsys, text, "saturated-rise",
                          False) == 0
    bad = base_document()
    bad["controllers"]["saturated-rise"]["gains"]["beta"] = [3.8, -1.0]
    assert check_document(tmp_path_factory.mktemp("fuzz"), capsys,
                          yaml.safe_dump(bad, sort_keys=False), "saturated-rise", True) == 2
    if drawn["examples"]:
        print(f"\nscenario documents: {drawn['examples']} ({drawn['ran']} ran, "
              f"{drawn['refused']} refused)")
        assert drawn["ran"] > 0 and drawn["refused"] > 0
