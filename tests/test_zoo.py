"""The zoo of published arms (``studies.zoo``): shipped scenarios of descriptions as
published, designed from their own models and run in both loops (short runs here; the
stored table, docs/results/zoo, is of the scenarios' full runs)."""

import json

import numpy as np
import pytest
from helpers import published_robots, run_cli

from satrise_drake.assembly.scenario import load_scenario
from satrise_drake.studies.zoo import CONTINUOUS_RMS_DEG, SAMPLED_RMS_DEG, ZOO, zoo_row


@pytest.mark.parametrize("arm, stiff", [
    ("z1", False),      # damped joints, a revolute gripper joint locked
    ("kinova", False),  # continuous joints, transmissions Drake reduces to 1
    ("xarm7", True),    # a wrist whose damping time constant is 70 us: implicit schemes
])
def test_a_zoo_arm_is_designed_and_tracks_in_both_loops(arm, stiff):
    published_robots()
    row = zoo_row(arm, margin_points=0, duration_s=0.5)
    assert row.status == ["meets"], row.status
    for figures, target in ((row.continuous, CONTINUOUS_RMS_DEG),
                            (row.sampled, SAMPLED_RMS_DEG)):
        assert figures.all_finite and not figures.limits_crossed
        assert figures.torque_over_limit <= 1.0
        assert max(figures.rms_error_deg) < target
        assert (figures.integration["choice"] == "stiff") == stiff
    assert row.joints == len(row.gamma1) == len(row.joint_names)
    assert np.all(np.isfinite(row.gamma1)) and min(row.gamma1) > 0


def test_an_arm_no_scheme_integrates_stays_in_the_table_with_its_reason():
    published_robots()
    row = zoo_row("tiago-arm", margin_points=0, duration_s=0.5)
    assert not row.meets and row.continuous is None
    assert len(row.status) == 1 and "joint 'arm_7_joint': damping 1 N m s/rad" in row.status[0]


def test_every_zoo_arm_is_a_shipped_scenario_without_gains():
    published_robots()
    for arm in ZOO:
        scenario = load_scenario(arm)
        assert scenario.name == arm
        assert scenario.model.startswith("package://example-robot-data/robots/")
        block = scenario.controllers.get("saturated-rise")
        if arm not in ("panda", "ur5"):  # the two the docs run carry the design's gains
            assert block is not None and not block.gains.given


def test_the_zoo_command_writes_its_table(tmp_path, capsys):
    published_robots()
    out = tmp_path / "zoo"
    assert run_cli(["zoo", "--arms", "so100", "--duration", "0.4", "--margin-points", "0",
                    "--out", str(out), "--quiet"]) == 0
    assert "so100: meets" in capsys.readouterr().out
    document = json.loads((out / "zoo.json").read_text())
    assert [row["arm"] for row in document["rows"]] == ["so100"]
    assert document["targets"] == {"continuous_rms_deg": CONTINUOUS_RMS_DEG,
                                   "sampled_rms_deg": SAMPLED_RMS_DEG}
    table = (out / "zoo.md").read_text()
    assert "| so100 | 5 |" in table and "| meets |" in table
