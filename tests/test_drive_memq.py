"""The controller side over LCM in one process (``memq://``), against a scripted robot
that answers each command with its next status: the watchdog, non-finite torques, the
robot's clock, the record and its replay, and the sample on demand against the Simulator's.
No wall-clock timing is asserted."""

import math

import numpy as np
import pytest
from helpers import iiwa_command_of, iiwa_status_bytes
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import Simulator

from satrise_drake.assembly.driver import STOP_REPEATS
from satrise_drake.assembly.scenario import load_scenario, validate_scenario
from satrise_drake.lab.controller_side import build_drive_controller
from satrise_drake.lab.drive import DriveSettings, drive
from satrise_drake.lab.lockstep import lockstep
from satrise_drake.lab.messages import IIWA
from satrise_drake.lab.replay import replay
from satrise_drake.lab.robot import RobotRun
from satrise_drake.lab.robot_side import build_robot
from satrise_drake.lab.sampler import Sampler
from satrise_drake.runs.simulate import simulate

PERIOD = 1e-3
STATUS, COMMAND = "IIWA_STATUS", "IIWA_COMMAND"


def scenario(duration=0.2):
    s = load_scenario("paper-experiment-hardware")
    s.duration_s, s.steady_state_from_s = duration, 0.0
    return s


def started_from(s, position):
    """``s`` with its trajectory from ``position`` [rad] (what ``start="from-measured"``
    makes of it)."""
    measured = np.degrees(position).tolist()
    return validate_scenario(s.replace(initial_position_deg=measured,
                                       trajectory_from_initial_position=True))


def states(count, n=2, amplitude=0.3):
    """A smooth measured path: positions and velocities at each period."""
    t = np.arange(count) * PERIOD
    q = np.stack([amplitude * np.sin(20 * t + i) for i in range(n)], axis=1)
    qdot = np.stack([20 * amplitude * np.cos(20 * t + i) for i in range(n)], axis=1)
    return q, qdot


class ScriptedRobot:
    """Publishes status k when the command answering status k-1 arrives (inside the
    controller's own message handling: no thread, no clock), until ``silent_after``
    statuses; records every command."""

    def __init__(self, lcm, q, qdot, *, silent_after=None, utimes=None):
        self.lcm, self.q, self.qdot = lcm, q, qdot
        self.utimes = utimes if utimes is not None else [round(k * PERIOD * 1e6)
                                                         for k in range(len(q))]
        self.limit = len(q) if silent_after is None else silent_after
        self.sent = 0
        self.commands = []
        lcm.Subscribe(COMMAND, self._on_command)

    def publish_next(self):
        k = self.sent
        self.lcm.Publish(STATUS, iiwa_status_bytes(self.utimes[k], self.q[k], self.qdot[k]))
        self.sent += 1

    def collect(self):
        """Handles what the controller sent last (after it stopped handling messages)."""
        while self.lcm.HandleSubscriptions(0) > 0:
            pass

    def _on_command(self, data):
        utime, torque = iiwa_command_of(data)
        self.commands.append((utime, torque))
        if utime == self.utimes[self.sent - 1] and self.sent < self.limit:
            self.publish_next()


def drive_scripted(robot, lcm, duration=0.2, **settings):
    settings.setdefault("start", "from-measured")  # a scripted path, not the scenario's start
    return drive(scenario(duration), "saturated-rise",
                 DriveSettings(lcm_url="memq://", **settings), lcm=lcm,
                 on_listening=robot.publish_next)


def test_the_robot_going_silent_stops_the_controller_with_zero_torque_sent():
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(300), silent_after=40)
    result = drive_scripted(robot, lcm)
    assert result.stop.reason == "watchdog" and result.stop.fault
    assert "(the watchdog is 20 ms, 20 status periods)" in result.stop.detail
    assert result.run.stats["samples"] == 40  # the record of what ran is kept
    robot.collect()
    answered = [c for c in robot.commands if np.any(c[1] != 0.0)]
    assert len(answered) == 40  # every status answered with the law's torque
    last_utime, last_torque = robot.commands[-1]
    assert last_utime == robot.utimes[39] and np.all(last_torque == 0.0)


def test_the_end_of_a_run_sends_zero_torque():
    """A robot keeps applying the last command it got (Drake's IiwaCommandReceiver does):
    the run's normal end answers its last status with zero torque, STOP_REPEATS times."""
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(300))
    result = drive_scripted(robot, lcm, duration=0.05)
    robot.collect()
    samples = result.run.stats["samples"]
    assert len(robot.commands) == samples + STOP_REPEATS
    last_utime = robot.utimes[samples - 1]
    assert all(utime == last_utime and np.all(torque == 0.0)
               for utime, torque in robot.commands[-STOP_REPEATS:])
    assert np.abs(robot.commands[-STOP_REPEATS - 1][1]).sum() > 0.0


class GarbledRobot(ScriptedRobot):
    """Sends bytes that are no status (``garbage``) before status ``garbled``."""

    def __init__(self, *args, garbled, garbage=b"\x00\x01\x02", **kwargs):
        super().__init__(*args, **kwargs)
        self.garbled, self.garbage = garbled, garbage

    def publish_next(self):
        if self.sent == self.garbled:
            self.lcm.Publish(STATUS, self.garbage)
        super().publish_next()


@pytest.mark.parametrize("garbage, why", [
    (b"\x00\x01\x02", "not an lcmt_iiwa_status (3 bytes)"),
    (iiwa_status_bytes(29_500, [0.1] * 3, [0.0] * 3), "a status of 3 joints"),
    (iiwa_status_bytes(29_500, [0.1, 0.2], [0.0, 0.0])[:-5], "not an lcmt_iiwa_status"),
])
def test_a_datagram_that_is_no_status_is_refused_counted_and_the_run_goes_on(garbage, why):
    lcm = DrakeLcm("memq://")
    robot = GarbledRobot(lcm, *states(300), garbled=30, garbage=garbage)
    result = drive_scripted(robot, lcm)
    assert result.stop.reason == "duration" and not result.stop.fault
    assert result.run.stats["samples"] == 201
    summary = result.timing.summary()
    assert summary["refused_statuses"] == 1
    assert summary["first_refused_status"].startswith(f"after t = 0.029 s: {why}")


def test_a_non_finite_torque_is_never_sent():
    lcm = DrakeLcm("memq://")
    q, qdot = states(300)
    q[25, 1] = math.nan  # a corrupt measurement: the law's torque is NaN
    robot = ScriptedRobot(lcm, q, qdot)
    result = drive_scripted(robot, lcm)
    assert result.stop.reason == "non-finite torque"
    assert result.stop.detail == "the controller's torque went non-finite at t = 0.025 s"
    robot.collect()
    torques = np.array([c[1] for c in robot.commands])
    assert np.all(np.isfinite(torques))
    # 25 answered, then the stop's zero torque, sent STOP_REPEATS times.
    assert len(robot.commands) == 25 + STOP_REPEATS
    assert np.all(torques[25:] == 0.0) and np.all(np.abs(torques[:25]).sum(axis=1) > 0.0)


def test_a_clock_that_goes_back_is_a_new_robot():
    lcm = DrakeLcm("memq://")
    utimes = [round(k * PERIOD * 1e6) for k in range(300)]
    utimes[10] = utimes[8]
    robot = ScriptedRobot(lcm, *states(300), utimes=utimes)
    result = drive_scripted(robot, lcm)
    assert result.stop.reason == "clock went back"
    assert "clock went back (from 9000 to 8000 us" in result.stop.detail
    robot.collect()
    assert np.all(robot.commands[-1][1] == 0.0)


def test_a_robot_of_another_joint_count_is_refused_before_any_command():
    lcm = DrakeLcm("memq://")
    q, qdot = states(10, n=3)
    robot = ScriptedRobot(lcm, q, qdot)
    with pytest.raises(ValueError, match=r"the robot's status is a status of 3 joints \(the "
                                         r"scenario has 2\)"):
        drive(scenario(), "saturated-rise", DriveSettings(lcm_url="memq://"), lcm=lcm,
              on_listening=robot.publish_next)
    assert robot.commands == []


def test_a_recorded_run_replays_to_the_same_commands_and_log(tmp_path):
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(301))
    log_file = str(tmp_path / "run.lcmlog")
    result = drive_scripted(robot, lcm, duration=0.3, lcm_log=log_file)
    assert result.run.stats["samples"] == 301
    again = replay(started_from(scenario(0.3), robot.q[0]), "saturated-rise", log_file)
    assert again.commands_compared == 301
    assert again.max_command_difference_nm == 0.0
    for name in ("q", "qdot", "q_desired", "u", "tau"):
        np.testing.assert_array_equal(again.run.arrays[name], result.run.arrays[name])
    # The log's time stamps give the timing: each command after its status.
    assert np.all(again.timing.status_to_command_s >= 0.0)
    assert again.run.summary.rms_error_deg == result.run.summary.rms_error_deg


def test_replay_refuses_a_file_that_is_not_an_lcm_log(tmp_path):
    bad = tmp_path / "notes.txt"
    bad.write_text("not a log\n" * 10)
    with pytest.raises(ValueError, match="not an LCM log"):
        replay(scenario(), "saturated-rise", str(bad))


@pytest.mark.parametrize("controller", ["saturated-rise", "pid-antiwindup", "adaptive-bounded"])
def test_the_sample_on_demand_is_the_simulators_sample(controller):
    """One status per period and one missed (a gap of two periods): the forced-event sample
    gives the torques a Simulator advanced over the same periods gives (to the rounding of
    a sample's time: the robot's clock in microseconds against ``k * period``)."""
    side = build_drive_controller(scenario(), controller)
    q, qdot = states(60, amplitude=0.005)
    keep = [k for k in range(60) if k != 30]  # status 30 never came
    sampler = Sampler(side, len(keep))

    def status(k):
        return IIWA.check_status(iiwa_status_bytes(round(k * PERIOD * 1e6), q[k], qdot[k]), 2)

    forced = [sampler.torque(status(k)) for k in keep]
    assert sampler.missed == 1

    reference = build_drive_controller(scenario(), controller).diagram
    context = reference.CreateDefaultContext()
    simulator = Simulator(reference, context)
    port = reference.GetInputPort("status")
    torques = []
    for k in keep:
        port.FixValue(context, IIWA.status_value(status(k)))
        if k == 0:
            simulator.Initialize()
        simulator.AdvanceTo((k + 0.5) * PERIOD)
        torques.append(reference.GetOutputPort("torque").Eval(context).tolist())
    np.testing.assert_allclose(np.array(forced), np.array(torques), rtol=1e-12, atol=1e-12)
    assert np.all(np.ptp(np.array(forced), axis=0) > 0.0)  # not held at a limit


@pytest.mark.slow
def test_the_two_sides_in_lockstep_are_the_simulations_loop_and_the_delay_costs_error():
    """Robot and controller over their messages, stepped, the paper's 30 s: with each command
    applied from its own sample, the steady state tracks as ``simulate``'s does (within 3 %;
    measured 0.4 and 1.1 %); with the driver's period of delay, worse on both joints."""
    s = load_scenario("paper-experiment-hardware")
    simulated = np.array(simulate(s, "saturated-rise").summary.rms_error_deg)
    direct = np.array(lockstep(s, "saturated-rise", delay_periods=0).summary.rms_error_deg)
    delayed = np.array(lockstep(s, "saturated-rise").summary.rms_error_deg)
    np.testing.assert_allclose(direct, simulated, rtol=0.03)
    assert np.all(delayed > 1.1 * direct)


@pytest.mark.parametrize("attach_time", [0.0, 0.012])
def test_the_robot_carries_the_scenarios_payload_from_its_time(attach_time):
    """The robot side's arm takes the payload as ``simulate``'s does: from the start, or
    attached between steps at its time (the mass matrix at q = 0 grows by the point mass's
    ``m [[(l1 + d)^2, d (l1 + d)], [d (l1 + d), d^2]]``, ``l1 = 0.4``)."""
    s = scenario()
    s.payload.mass_kg, s.payload.distance_m, s.payload.attach_time_s = 0.5, 0.35, attach_time
    robot = build_robot(s)
    run = RobotRun(robot, s)
    simulator = run.simulator

    def mass_matrix():
        plant_context = robot.plant.GetMyMutableContextFromRoot(simulator.get_context().Clone())
        robot.plant.SetPositions(plant_context, [0.0, 0.0])
        return robot.plant.CalcMassMatrix(plant_context)

    bare = build_robot(scenario())
    bare_context = bare.plant.CreateDefaultContext()
    bare.plant.SetPositions(bare_context, [0.0, 0.0])
    without = bare.plant.CalcMassMatrix(bare_context)
    m, d, l1 = 0.5, 0.35, 0.4
    point_mass = m * np.array([[(l1 + d) ** 2, d * (l1 + d)], [d * (l1 + d), d ** 2]])
    simulator.Initialize()
    run.advance(0.010)
    np.testing.assert_allclose(mass_matrix() - without, point_mass if attach_time == 0 else 0.0,
                               atol=1e-12)
    run.advance(0.020)
    np.testing.assert_allclose(mass_matrix() - without, point_mass, atol=1e-12)
    assert simulator.get_context().get_time() == pytest.approx(0.020)
