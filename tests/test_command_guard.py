"""The robot side's CommandGuard: its step alone (``guard_step``, a pure function of its
inputs and state), the system in a Simulator, and the guard in the robot's diagram (the
actuators' limits, B^T, the status's fields)."""

import math

import numpy as np
import pytest
from helpers import iiwa_command_bytes, iiwa_status_of
from pydrake.systems.analysis import Simulator

from satrise_drake.assembly.scenario import load_scenario
from satrise_drake.lab.guard import CommandGuard, GuardState, guard_step
from satrise_drake.lab.robot import RobotRun
from satrise_drake.lab.robot_side import build_robot

PERIOD = 1e-3
LIMITS = np.array([10.0, 2.0])


def run_guard(commands: dict, samples: int, hold_off_s=5e-3, gravity=None):
    """A guard in a Simulator for ``samples`` periods; ``commands[k]`` is ``(utime, torques)``
    received before tick k. Returns the applied torque per tick, the guard's state per tick."""
    guard = CommandGuard(2, PERIOD, LIMITS, hold_off_s)
    simulator = Simulator(guard)
    context = simulator.get_mutable_context()
    count = 0
    guard.GetInputPort("torque").FixValue(context, np.zeros(2))
    guard.GetInputPort("time").FixValue(context, [0.0])
    guard.GetInputPort("commands").FixValue(context, [0.0])
    if gravity is not None:
        guard.GetInputPort("gravity").FixValue(context, gravity)
    applied, states = [], []
    for k in range(samples):
        if k in commands:
            utime, torques = commands[k]
            count += 1
            guard.GetInputPort("torque").FixValue(context, np.asarray(torques, dtype=float))
            guard.GetInputPort("time").FixValue(context, [utime * 1e-6])
            guard.GetInputPort("commands").FixValue(context, [float(count)])
        simulator.AdvanceTo(k * PERIOD + 0.5 * PERIOD)  # the tick at k * PERIOD
        applied.append(guard.get_applied_torque_output_port().Eval(context).copy())
        states.append(guard.guard_state(context))
    return np.array(applied), states


def answer(k, torques):
    """The command answering the status of tick k (its utime as Drake's status sender stamps
    it, int(t 1e6))."""
    return (int(k * PERIOD * 1e6), torques)


def test_fresh_commands_are_applied_one_period_after_their_status():
    commands = {k: answer(k - 1, [k, -0.1 * k]) for k in range(1, 12)}
    applied, states = run_guard(commands, 12)
    np.testing.assert_array_equal(applied[0], [0.0, 0.0])  # no command yet: zero torque
    for k in range(1, 12):
        np.testing.assert_allclose(applied[k], np.clip([k, -0.1 * k], -LIMITS, LIMITS))
    counts = states[-1].counts
    assert counts.fresh == 11 and counts.stale == 0 and counts.clamped == 1  # k = 11 > 10
    assert [s.holding for s in states[:2]] == [True, False]


def test_a_late_answer_applies_the_older_command_and_counts_it_stale():
    commands = {1: answer(0, [1, 0]), 2: answer(1, [2, 0]), 4: answer(2, [4, 0])}
    applied, states = run_guard(commands, 5)
    np.testing.assert_allclose(applied[:, 0], [0, 1, 2, 2, 4])
    # Tick 3 applied the answer to 1; tick 4 the answer to 2 (late: it answers tick 2).
    assert (states[-1].counts.fresh, states[-1].counts.stale) == (2, 2)


def test_nan_commands_are_refused_whole_and_the_guard_says_it_refuses():
    commands = {1: answer(0, [1.0, 1.0]), 2: answer(1, [np.nan, 1.0]),
                3: answer(2, [math.inf, 1.0]), 4: answer(3, [50.0, -9.0])}
    applied, states = run_guard(commands, 5)
    np.testing.assert_allclose(applied[2], [1.0, 1.0])   # the NaN one was never applied
    np.testing.assert_allclose(applied[3], [1.0, 1.0])
    assert states[2].refusing and states[3].refusing and not states[4].refusing
    np.testing.assert_allclose(applied[4], [10.0, -2.0])  # clamped to the limits
    assert states[-1].counts.rejected == 2 and states[-1].counts.clamped == 1
    assert np.all(np.isfinite(applied)) and np.all(np.abs(applied) <= LIMITS)


def test_without_commands_for_the_hold_off_it_applies_zero_command_and_its_gravity():
    commands = {k: answer(k - 1, [3.0, 1.0]) for k in range(1, 4)}
    commands[12] = answer(11, [4.0, 1.0])
    gravity = np.array([0.5, 1.5])
    applied, states = run_guard(commands, 14, hold_off_s=5e-3, gravity=gravity)
    np.testing.assert_allclose(applied[0], gravity)          # zero command, gravity held
    np.testing.assert_allclose(applied[3:8, 0], [3.5] * 5)   # until the hold-off ends
    np.testing.assert_allclose(applied[8:12], [gravity] * 4)  # 5 ms after the last command
    np.testing.assert_allclose(applied[12:], [[4.5, 2.0]] * 2)  # 1 + 1.5 clamped at 2
    assert [s.holding for s in states] == [True] + [False] * 7 + [True] * 4 + [False] * 2
    assert states[-1].counts.held_off == 1 + 4


def test_the_step_is_a_function_of_its_inputs_and_state():
    """The same state and inputs give the same next state, whatever ran before (the guard
    keeps nothing outside its Context)."""
    state = GuardState(applied=(0.0, 0.0), commanded=(1.0, 2.0), command_utime=1000,
                       command_time_s=0.001, commands_seen=1, previous_tick_s=0.001)
    step = [guard_step(state, 0.002, [3.0, 4.0], 1000, 2, None, LIMITS, 5e-3)
            for _ in range(2)]
    assert step[0] == step[1]
    assert step[0].commanded == (3.0, 4.0) and step[0].counts.fresh == 1


def test_the_guard_refuses_what_it_cannot_guard():
    with pytest.raises(ValueError, match="2 positive torque limits"):
        CommandGuard(2, PERIOD, [1.0, 0.0], 5e-3)
    with pytest.raises(ValueError, match="at least one period"):
        CommandGuard(2, PERIOD, LIMITS, 1e-4)


def robot_of(scenario):
    robot = build_robot(scenario)
    run = RobotRun(robot, scenario)
    run.simulator.Initialize()
    return robot, run


def test_the_robot_clamps_at_the_actuators_limits_not_the_designs():
    """``actuator_limit_scale`` 0.5: the actuators deliver half the design's limits; the
    robot applies no more, and reports the command as received and the torque as applied."""
    s = load_scenario("paper-experiment-hardware").replace(actuator_limit_scale=0.5)
    _, run = robot_of(s)
    assert run.offer(iiwa_command_bytes(0, [40.0, -40.0]))
    run.advance(PERIOD)
    np.testing.assert_allclose(run.port("applied_torque"), [30.0, -7.5])  # 60 and 15 halved
    status = iiwa_status_of(run.status())
    np.testing.assert_allclose(status.joint_torque_commanded, [40.0, -40.0])
    np.testing.assert_allclose(status.joint_torque_measured, [30.0, -7.5])


def test_a_command_reaches_its_joint_through_the_actuation_matrix(tmp_path):
    """A description whose actuators are declared in the other order than its joints: a
    torque for the first joint moves the first joint, as in ``simulate``."""
    import pathlib

    text = (pathlib.Path(__file__).parents[1] / "models" / "two_link_arm.urdf").read_text()
    transmissions = text[text.index("<transmission"):text.rindex("</transmission>") + 15]
    parts = transmissions.split("</transmission>")
    swapped = parts[1] + "</transmission>" + parts[0] + "</transmission>" + "".join(parts[2:])
    path = tmp_path / "swapped.urdf"
    path.write_text(text.replace(transmissions, swapped))
    s = load_scenario("paper-experiment-hardware").replace(model=str(path))
    robot, run = robot_of(s)
    assert not np.array_equal(robot.plant.MakeActuationMatrix(), np.eye(2))
    assert run.offer(iiwa_command_bytes(0, [30.0, 0.0]))
    run.advance(0.02)
    # The arm from rest, a torque on the shoulder: the shoulder turns forward (the elbow,
    # dragged along, backward and less); sent to the elbow instead, the elbow would lead.
    v = run.port("measured_state")[2:]
    assert v[0] > 0.01 and abs(v[1]) < abs(v[0])
