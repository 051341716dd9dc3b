"""Writes ``loop_derivatives.npz``: the closed loop's state derivatives at random states, as
computed by the package at commit 4fbc3e2 (five Python systems around the plant), so that
``tests/test_loop_derivatives.py`` can hold every later form of the loop to them (1e-12).

Run it with the package of that commit installed::

    git worktree add /tmp/old 4fbc3e2
    python3 -m venv /tmp/old/.venv && /tmp/old/.venv/bin/pip install /tmp/old
    /tmp/old/.venv/bin/python tests/data/make_loop_derivatives.py

It needs nothing of the current code but ``CASES`` (below), which the test imports too.
"""

import os
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SAMPLES = 12

# name: (controller, overrides of the paper-experiment scenario, in today's scenario format);
# "chain3" is a planar three-link chain (tests/helpers.chain_urdf) written to a file at run
# time.
CASES = {
    "rise": ("saturated-rise", {}),
    "rise-plain-raw": ("saturated-rise", {"controllers": {"saturated-rise": {
        "sign_mode": "plain", "projection": {"coordinates": "raw", "e_f_bound": 2.0,
                                             "v_bound": 3.0}}}}),
    "rise-mismatch-disturbance": ("saturated-rise", {
        "controller_inertia_scale": 1.2,
        "disturbance": {"sine_amplitude_nm": [2.0, 0.5], "sine_frequency_rad_s": [3.0, 5.0],
                        "step_amplitude_nm": [1.0, -0.3], "step_start_s": 4.0,
                        "step_duration_s": 6.0}}),
    "pid": ("pid-antiwindup", {}),
    "adaptive": ("adaptive-bounded", {}),
    "adaptive-mismatch": ("adaptive-bounded", {"controller_inertia_scale": 0.8}),
    "chain3": ("saturated-rise", {
        "initial_position_deg": [10.0, -20.0, 30.0], "initial_velocity_deg_s": [0.0] * 3,
        "torque_limits_nm": [20.0, 8.0, 3.0],
        "trajectory": {"offset_deg": [20.0] * 3, "amplitude_deg": [30.0] * 3,
                       "frequency_rad_s": [1.5, 2.0, 2.5], "ramp_per_s3": [0.5] * 3},
        "friction": {"stribeck_nm": [0.1, 0.05, 0.02], "stribeck_fast_s_per_rad": [5.0] * 3,
                     "stribeck_slow_s_per_rad": [1.25] * 3, "coulomb_nm": [0.4, 0.2, 0.1],
                     "coulomb_sharpness_s_per_rad": [5.0] * 3,
                     "viscous_nm_s_per_rad": [0.2, 0.1, 0.05]},
        "controllers": {
            "saturated-rise": {"gains": {"alpha1": [6.0] * 3, "alpha2": [8.0] * 3,
                                         "alpha3": [45.0] * 3, "gamma1": [40.0, 30.0, 20.0],
                                         "gamma2": [20.0] * 3, "beta": [3.0] * 3}},
            "pid-antiwindup": {"kp": [100.0] * 3, "ki": [10.0] * 3, "kd": [10.0] * 3},
            "adaptive-bounded": None}}),
}


def chain_model(folder: str) -> str:
    sys.path.insert(0, os.path.dirname(HERE))
    from helpers import chain_urdf  # tests/helpers.py

    path = os.path.join(folder, "chain3.urdf")
    with open(path, "w") as f:
        f.write(chain_urdf(3))
    return path


def scenario_for(name: str, folder: str):
    from satrise_drake.assembly.scenario import apply_overrides, load_scenario

    overrides = dict(CASES[name][1])
    if name == "chain3":
        overrides["model"] = chain_model(folder)
    return apply_overrides(load_scenario("paper-experiment"), overrides)


def random_states(rng, n: int, m: int, sign_mode: bool):
    t = rng.uniform(0.0, 20.0)
    q, v = rng.uniform(-4.0, 4.0, n), rng.uniform(-3.0, 3.0, n)
    x = rng.uniform(-0.95, 0.95, m)
    sign = rng.choice([-1.0, 1.0], n) if sign_mode else np.ones(n)
    return t, np.concatenate([q, v]), x, sign


def main() -> None:
    from satrise_drake.runs.simulate import build_experiment

    rng = np.random.default_rng(20261215)
    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for name, (controller, _) in CASES.items():
            scenario = scenario_for(name, folder)
            experiment = build_experiment(scenario, controller)
            loop = experiment.loop
            context = experiment.diagram.CreateDefaultContext()
            plant, law = loop.plant, loop.controller
            loop.friction.set_friction(loop.friction.GetMyMutableContextFromRoot(context),
                                       scenario.friction)
            n, m = plant.num_velocities(), law.num_continuous_states()
            rows = []
            for _ in range(SAMPLES):
                t, plant_x, law_x, sign = random_states(rng, n, m, hasattr(law, "sign_mode"))
                context.SetTime(t)
                plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), plant_x)
                law_context = law.GetMyMutableContextFromRoot(context)
                law.set_law_state(law_context, law_x)
                if hasattr(law, "set_sign_mode_values"):
                    law.set_sign_mode_values(law_context, sign)
                plant_dot = plant.EvalTimeDerivatives(
                    plant.GetMyContextFromRoot(context)).CopyToVector()
                law_dot = law.EvalTimeDerivatives(law_context).CopyToVector()
                rows.append(np.concatenate([[t], plant_x, law_x, sign, plant_dot, law_dot]))
            out[name] = np.array(rows)
            print(f"{name}: {len(rows)} states, n = {n}, law states {m}")
    np.savez_compressed(os.path.join(HERE, "loop_derivatives.npz"), **out)


if __name__ == "__main__":
    main()
