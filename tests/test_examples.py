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


def test_record_own_diagram_example(tmp_path, capsys):
    module = runpy.run_path(os.path.join(EXAMPLES, "record_own_diagram.py"))
    path = module["main"](["--duration", "0.5", "--html", str(tmp_path / "own.html")])
    with open(path) as f:
        chunks = re.findall(r'base64,([A-Za-z0-9+/=]+)"\)', f.read())
    commands = b"".join(base64.b64decode(chunk) for chunk in chunks)
    assert b"set_animation" in commands  # the recording was published into the page
    assert b"two_link_arm/link2" in commands
    assert "wrote" in capsys.readouterr().out
