"""A waypoint trajectory: Drake's C2 spline through a user's file, its derivatives against
finite differences, at rest at its ends, the files it reads and what it refuses."""

import numpy as np
import pytest
from helpers import paper_gains

from satrise_drake.assembly.scenario import apply_overrides, load_scenario
from satrise_drake.assembly.waypoints import read_waypoints
from satrise_drake.systems.trajectory import DesiredTrajectory, TrajectoryParams

TIMES = [0.0, 0.7, 1.5, 2.0, 3.1]
POSITIONS = [[0.0, 10.0], [20.0, -15.0], [35.0, 5.0], [30.0, 25.0], [10.0, 0.0]]


def waypoint_trajectory(home=()):
    return DesiredTrajectory(TrajectoryParams(waypoint_times_s=TIMES,
                                              waypoint_positions_deg=POSITIONS,
                                              home_deg=list(home)))


@pytest.mark.parametrize("t", [0.2, 0.69, 1.1, 1.9, 2.6, 3.05])
def test_the_splines_derivatives_against_finite_differences(t):
    trajectory = waypoint_trajectory()
    h = 1e-5
    d = trajectory.derivatives(t)
    for k in range(1, 4):
        below = trajectory.derivatives(t - h, k - 1)[k - 1]
        above = trajectory.derivatives(t + h, k - 1)[k - 1]
        np.testing.assert_allclose(d[k], (above - below) / (2 * h), rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(d[4], 0.0)  # a cubic between waypoints
    context = trajectory.CreateDefaultContext()
    context.SetTime(t)
    np.testing.assert_allclose(trajectory.get_desired_state_output_port().Eval(context),
                               np.concatenate([d[0], d[1]]), rtol=1e-14)
    np.testing.assert_allclose(trajectory.get_desired_acceleration_output_port().Eval(context),
                               d[2], rtol=1e-14)


def test_it_passes_its_waypoints_is_c2_and_rests_at_both_ends():
    trajectory = waypoint_trajectory(home=[5.0, -5.0])
    for t, q in zip(TIMES, POSITIONS):
        np.testing.assert_allclose(trajectory.derivatives(t, 0)[0],
                                   np.radians(np.add(q, [5.0, -5.0])), atol=1e-13)
    for t in TIMES[1:-1]:  # the second derivative is continuous across each waypoint
        left, right = trajectory.derivatives(t - 1e-9, 2), trajectory.derivatives(t + 1e-9, 2)
        np.testing.assert_allclose(left[:3], right[:3], atol=1e-6)
    np.testing.assert_allclose(trajectory.derivatives(0.0, 1)[1], 0.0, atol=1e-14)
    np.testing.assert_allclose(trajectory.derivatives(TIMES[-1], 1)[1], 0.0, atol=1e-12)
    after = trajectory.derivatives_at([3.5, 40.0], 2)
    np.testing.assert_allclose(after[:, 0], np.radians([[15.0, -5.0]] * 2), atol=1e-13)
    np.testing.assert_array_equal(after[:, 1:], 0.0)  # held at rest after the last
    assert trajectory.smooth_order == 2 and trajectory.end_time_s == TIMES[-1]


def test_csv_and_yaml_files_read_alike(tmp_path):
    csv = tmp_path / "path.csv"
    csv.write_text("# times and joint angles\nt, shoulder, elbow\n"
                   + "".join(f"{t}, {a}, {b}\n" for t, (a, b) in zip(TIMES, POSITIONS)))
    yaml = tmp_path / "path.yaml"
    yaml.write_text(f"times_s: {TIMES}\npositions_deg: {POSITIONS}\n")
    assert read_waypoints(str(csv)) == read_waypoints(str(yaml)) == (TIMES, POSITIONS)


@pytest.mark.parametrize("text, match", [
    ("0, 1, 2\n0.5, 3\n", "every waypoint needs a time and the same number"),
    ("0, 1\nx, 2\n", r"row 2 is not all numbers"),
    ("0, 1\n", "at least 2 waypoints"),
])
def test_bad_waypoint_files_are_refused_naming_what(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_waypoints(str(path))


@pytest.mark.parametrize("times, positions, match", [
    ([0.0, 1.0, 1.0], [[0, 0]] * 3, "must start at 0 and increase"),
    ([0.5, 1.0], [[0, 0]] * 2, "must start at 0 and increase"),
    ([0.0, 1.0], [[0, 0, 0]] * 2, r"one row of 2 positions"),
])
def test_bad_waypoints_are_refused(times, positions, match):
    with pytest.raises(ValueError, match=match):
        TrajectoryParams(waypoint_times_s=times, waypoint_positions_deg=positions).arrays(2)


def test_a_scenario_runs_a_waypoint_file_from_the_arms_pose(tmp_path):
    """The paper's arm on a waypoint file beside the scenario: the trajectory starts at the
    initial position (``trajectory_from_initial_position``) and the run follows it."""
    (tmp_path / "path.csv").write_text(
        "".join(f"{t}, {a}, {b}\n" for t, (a, b) in zip(TIMES, POSITIONS)))
    scenario_file = tmp_path / "s.yaml"
    scenario_file.write_text("name: waypoints\nwaypoints_file: path.csv\n"
                             "initial_position_deg: [30.0, -20.0]\n"
                             "trajectory_from_initial_position: true\n"
                             "duration_s: 4.0\nsteady_state_from_s: 3.5\n" + paper_gains())
    scenario = load_scenario(str(scenario_file))
    assert scenario.trajectory.home_deg == [30.0, -20.0]
    assert scenario.trajectory.waypoint_times_s == TIMES
    from satrise_drake.runs.simulate import simulate

    run = simulate(apply_overrides(scenario, {"control_period_s": 0.001}))
    assert run.summary.all_finite
    np.testing.assert_allclose(run["q_desired"][-1], np.radians([40.0, -20.0]), atol=1e-12)
    assert max(run.summary.rms_error_deg) < 0.05  # at rest on the last waypoint
