"""The closed loop's derivatives equal those of the package before its loop was made fast
(commit 4fbc3e2, five Python systems around the plant), at random states, to 1e-12.

``data/loop_derivatives.npz`` holds them; ``data/make_loop_derivatives.py`` wrote it, at that
commit, for the cases it lists (every controller, raw coordinates and the plain sign,
model mismatch and a disturbance, a three-link chain).
"""

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "data"))
from make_loop_derivatives import CASES, scenario_for

from satrise_drake.assembly.experiment import build_experiment

DATA = np.load(os.path.join(os.path.dirname(__file__), "data", "loop_derivatives.npz"))


@pytest.mark.parametrize("name", list(CASES))
def test_derivatives_equal_the_earlier_loop(name, tmp_path):
    controller = CASES[name][0]
    scenario = scenario_for(name, str(tmp_path))
    experiment = build_experiment(scenario, controller)
    loop = experiment.loop
    plant, law = loop.plant, loop.controller
    context = experiment.diagram.CreateDefaultContext()
    n, m = plant.num_velocities(), law.num_continuous_states()
    rows = DATA[name]
    assert rows.shape == (12, 1 + 2 * n + m + n + 2 * n + m)
    for row in rows:
        t, plant_x, law_x, sign, plant_dot, law_dot = np.split(
            row, np.cumsum([1, 2 * n, m, n, 2 * n]))
        context.SetTime(t[0])
        plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), plant_x)
        law_context = law.GetMyMutableContextFromRoot(context)
        law.set_law_state(law_context, law_x)
        if hasattr(law, "set_sign_mode_values"):
            law.set_sign_mode_values(law_context, sign)
        np.testing.assert_allclose(
            plant.EvalTimeDerivatives(plant.GetMyContextFromRoot(context)).CopyToVector(),
            plant_dot, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(law.EvalTimeDerivatives(law_context).CopyToVector(),
                                   law_dot, rtol=1e-12, atol=1e-12)
