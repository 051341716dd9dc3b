import base64
import os
import re
import runpy
import sys

import numpy as np
import pytest

EXAMPLES = os.path.join(os.path.dirname(__file__), os.pardir, "examples")


@pytest.mark.slow
def test_custom_diagram_example_tracks(capsys):
    module = runpy.run_path(os.path.join(EXAMPLES, "custom_diagram.py"))
    e1 = module["main"](["--duration", "4.0"])
    assert np.all(np.abs(e1) < 1.0)  # from 90 and 45 deg off, within 4 s
    assert "sign switches" in capsys.readouterr().out


def test_calibration_first_guess_is_close_to_the_shipped_friction():
    sys.path.insert(0, EXAMPLES)
    try:
        import calibrate_friction as calibration
    finally:
        sys.path.remove(EXAMPLES)
    from satrise_drake.assembly import load_scenario
    scenario = load_scenario()
    scale = calibration.inverse_dynamics_scale(scenario, calibration.testbed_shape())
    shipped = np.array(scenario.friction.coulomb_nm) / calibration.TESTBED_STATIC
    # The closed-loop refinement moves the inverse-dynamics guess by a few percent only.
    np.testing.assert_allclose(scale, shipped, rtol=0.1)


def test_the_shipped_friction_gives_the_papers_rms_torque_along_the_trajectory():
    """Independent of the calibration script: the torque that tracks q_d exactly, written
    out here with the closed-form two-link model, M(q_d) q_d'' + V_m q_d' + F(q_d'), has
    over t >= 10 s about the RMS the paper measured, 14.34 and 1.19 N m."""
    from satrise_drake.assembly import load_arm, load_scenario
    from satrise_drake.assembly.arm import two_link_parameters

    scenario = load_scenario()
    p = two_link_parameters(load_arm(scenario.model))
    f = scenario.friction
    t = np.arange(10.0, 30.0, 1e-3)
    h = np.exp(-0.01 * t ** 3)
    f0 = np.radians(45 + 60 * np.sin(2 * t))
    f1, f2 = np.radians(120 * np.cos(2 * t)), np.radians(-240 * np.sin(2 * t))
    g1, g2 = 0.03 * t ** 2 * h, (0.06 * t - 0.0009 * t ** 4) * h
    q = f0 * (1 - h)
    v = f1 * (1 - h) + f0 * g1
    a = f2 * (1 - h) + 2 * f1 * g1 + f0 * g2
    c2, s2 = np.cos(q), np.sin(q)  # both joints track q_d: the elbow angle q2 is q_d
    tau = []
    for i in range(2):
        g = [np.asarray(getattr(f, name))[i] for name in (
            "stribeck_nm", "stribeck_fast_s_per_rad", "stribeck_slow_s_per_rad", "coulomb_nm",
            "coulomb_sharpness_s_per_rad", "viscous_nm_s_per_rad")]
        tau.append(g[0] * (np.tanh(g[1] * v) - np.tanh(g[2] * v)) + g[3] * np.tanh(g[4] * v)
                   + g[5] * v)
    inertial_1 = (p.p1 + 2 * p.p3 * c2) * a + (p.p2 + p.p3 * c2) * a \
        - p.p3 * s2 * (2 * v * v + v * v)
    inertial_2 = (p.p2 + p.p3 * c2) * a + p.p2 * a + p.p3 * s2 * v * v
    rms = np.sqrt(np.mean(np.vstack([tau[0] + inertial_1, tau[1] + inertial_2]) ** 2, axis=1))
    np.testing.assert_allclose(rms, [14.3363, 1.1883], rtol=0.1)


def test_record_own_diagram_example(tmp_path, capsys):
    module = runpy.run_path(os.path.join(EXAMPLES, "record_own_diagram.py"))
    path = module["main"](["--duration", "0.5", "--html", str(tmp_path / "own.html")])
    with open(path) as f:
        chunks = re.findall(r'base64,([A-Za-z0-9+/=]+)"\)', f.read())
    commands = b"".join(base64.b64decode(chunk) for chunk in chunks)
    assert b"set_animation" in commands  # the recording was published into the page
    assert b"two_link_arm/link2" in commands
    assert "wrote" in capsys.readouterr().out
