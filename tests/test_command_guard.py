"""The robot side's CommandGuard, alone: what it applies from a stream of commands (fresh,
stale, refused, clamped) and when it holds zero torque."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from satrise_drake.systems.command_guard import CommandGuard

PERIOD = 1e-3
LIMITS = [10.0, 2.0]


def run_guard(commands: dict, samples: int, hold_off_s=5e-3):
    """Runs a guard for ``samples`` periods; ``commands[k]`` is what ``receive()`` returns at
    sample k (None: nothing new). Returns the applied torque per sample, the holds and the
    guard's counts."""
    k = [0]
    holds = []

    def receive():
        value = commands.get(k[0])
        k[0] += 1
        return value

    guard = CommandGuard(2, PERIOD, LIMITS, hold_off_s, receive,
                         on_hold=lambda t, holding: holds.append((round(t, 6), holding)))
    simulator = Simulator(guard)
    context = simulator.get_mutable_context()
    applied = []
    for i in range(samples):
        simulator.AdvanceTo(i * PERIOD + 0.5 * PERIOD)
        applied.append(guard.get_applied_torque_output_port().Eval(context).copy())
    return np.array(applied), holds, guard.counts(context)


def answer(k, torques):
    """The command answering the status of sample k."""
    return (round(k * PERIOD * 1e6), np.array(torques, dtype=float))


def test_fresh_commands_are_applied_one_period_after_their_status():
    commands = {k: answer(k - 1, [k, -0.1 * k]) for k in range(1, 12)}
    applied, holds, counts = run_guard(commands, 12)
    np.testing.assert_array_equal(applied[0], [0.0, 0.0])  # no command yet: zero torque
    for k in range(1, 12):
        np.testing.assert_allclose(applied[k], np.clip([k, -0.1 * k], [-10, -2], [10, 2]))
    assert counts.fresh == 11 and counts.stale == 0 and counts.clamped == 1  # k = 11 > 10
    assert holds == [(0.0, True), (0.001, False)]


def test_a_late_answer_applies_the_older_command_and_counts_it_stale():
    commands = {1: answer(0, [1, 0]), 2: answer(1, [2, 0]), 4: answer(3, [4, 0])}
    applied, _, counts = run_guard(commands, 5)
    np.testing.assert_allclose(applied[:, 0], [0, 1, 2, 2, 4])
    assert (counts.fresh, counts.stale) == (3, 1)  # sample 3 applied the answer to 1


def test_nan_commands_are_refused_whole_and_limits_clamp():
    commands = {1: answer(0, [1.0, 1.0]), 2: answer(1, [np.nan, 1.0]), 3: answer(2, [50.0, -9.0]),
                4: answer(3, [1.0])}
    applied, _, counts = run_guard(commands, 5)
    np.testing.assert_allclose(applied[2], [1.0, 1.0])   # the NaN one was never applied
    np.testing.assert_allclose(applied[3], [10.0, -2.0])  # clamped to the limits
    np.testing.assert_allclose(applied[4], [10.0, -2.0])  # the wrong size refused too
    assert counts.rejected == 2 and counts.clamped == 2
    assert np.all(np.isfinite(applied)) and np.all(np.abs(applied) <= np.array(LIMITS))


def test_without_commands_for_the_hold_off_it_applies_zero_torque_and_says_so():
    commands = {k: answer(k - 1, [3.0, 1.0]) for k in range(1, 4)}
    commands[12] = answer(11, [4.0, 1.0])
    applied, holds, counts = run_guard(commands, 14, hold_off_s=5e-3)
    np.testing.assert_allclose(applied[3:8, 0], [3.0] * 5)  # held until the hold-off ends
    np.testing.assert_allclose(applied[8:12], 0.0)          # 5 ms after the last command
    np.testing.assert_allclose(applied[12:, 0], [4.0, 4.0])  # commanded again
    assert holds == [(0.0, True), (0.001, False), (0.008, True), (0.012, False)]
    assert counts.held_off == 1 + 4


def test_the_guard_refuses_what_it_cannot_guard():
    with pytest.raises(ValueError, match="2 positive torque limits"):
        CommandGuard(2, PERIOD, [1.0], 5e-3, lambda: None)
    with pytest.raises(ValueError, match="hold-off must be at least one period"):
        CommandGuard(2, PERIOD, LIMITS, 1e-4, lambda: None)
