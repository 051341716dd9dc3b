"""The lab's guarantees, each held by a test that fails when it is broken: the watchdog's
time, the latency's start, the replay's exactness, the overrun count, the status's stamp,
the drain, the status count after an interrupt, an unexpected error's zero torque, the safe
start, the joint limits. In one process (``memq://``); no wall-clock time is asserted."""

import math
import re
import struct

import numpy as np
import pytest
from helpers import iiwa_command_bytes, iiwa_status_of
from pydrake.lcm import DrakeLcm
from test_drive_memq import ScriptedRobot, drive_scripted, scenario, started_from, states

import satrise_drake.lab.drive as drive_module
import satrise_drake.lab.robot as robot_module
from satrise_drake.assembly.scenario import load_scenario
from satrise_drake.lab.drive import DriveSettings, drive
from satrise_drake.lab.lcm_log import SYNC, read_events
from satrise_drake.lab.messages import CheckedInbox, drain
from satrise_drake.lab.replay import replay
from satrise_drake.lab.robot import RobotRun, run_robot
from satrise_drake.lab.robot_side import build_robot
from satrise_drake.lab.sampler import Sampler

PERIOD = 1e-3


class FakeClock:
    """``time.perf_counter`` advancing ``step`` per call: a loop's time counted in its
    iterations, not the machine's."""

    def __init__(self, step=1e-4):
        self.now, self.step = 1000.0, step

    def __call__(self):
        self.now += self.step
        return self.now


def test_the_watchdog_fires_at_its_time_not_later(monkeypatch):
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(300), silent_after=40)
    monkeypatch.setattr(drive_module.time, "perf_counter", FakeClock())
    result = drive_scripted(robot, lcm)
    assert result.stop.reason == "watchdog"
    age = float(result.stop.detail.split("for ")[1].split(" ms")[0])
    assert 20.0 < age < 21.0  # the watchdog is 20 ms: fired within one clock step past it


def test_the_latency_runs_from_the_status_arrival_not_from_the_compute():
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(300))
    timing = drive_scripted(robot, lcm, duration=0.05).timing
    assert np.all(timing.status_to_command_s[1:] > timing.compute_s[1:])


def _rewrite_command(path, utime, change):
    """The LCM log at ``path`` with the command answering ``utime`` changed by ``change``."""
    header = struct.Struct(">IqqII")
    out = bytearray()
    for event in read_events(path):
        data = event.data
        if event.channel == "IIWA_COMMAND":
            from drake import lcmt_iiwa_command

            message = lcmt_iiwa_command.decode(data)
            if message.utime == utime and any(message.joint_torque):
                message.joint_torque = [message.joint_torque[0] + change,
                                        *message.joint_torque[1:]]
                data = message.encode()
        channel = event.channel.encode()
        out += header.pack(SYNC, event.number, event.timestamp_us, len(channel), len(data))
        out += channel + data
    path.write_bytes(bytes(out))


def test_replay_reports_any_difference_from_the_commands_sent(tmp_path):
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(101))
    log_file = tmp_path / "run.lcmlog"
    drive_scripted(robot, lcm, duration=0.1, lcm_log=str(log_file))
    _rewrite_command(log_file, 50_000, 1e-9)
    again = replay(started_from(scenario(0.1), robot.q[0]), "saturated-rise", str(log_file))
    assert again.commands_compared == 101
    assert again.max_command_difference_nm == pytest.approx(1e-9, rel=1e-3)


class OneAtATime:
    """An LCM whose ``HandleSubscriptions`` handles one datagram per call (as LCM's own
    Python ``handle_timeout`` does; Drake's pumps until empty)."""

    def __init__(self, waiting):
        self.waiting, self.handlers = list(waiting), []

    def Subscribe(self, channel, handler):
        self.handlers.append(handler)

    def HandleSubscriptions(self, timeout_ms):
        if not self.waiting:
            return 0
        data = self.waiting.pop(0)
        for handler in self.handlers:
            handler(data)
        return 1


def test_drain_handles_every_waiting_datagram_in_one_call():
    lcm = OneAtATime([bytes([k]) for k in range(5)])
    inbox = CheckedInbox(lcm, "X", lambda data: data)
    assert drain(lcm) == 5
    assert inbox.take() == bytes([4]) and inbox.count == 5 and inbox.take() is None
    assert drain(DrakeLcm("memq://")) == 0


def robot_scenario(duration=0.02):
    s = load_scenario("paper-experiment-hardware").replace(initial_velocity_deg_s=[30.0, -20.0])
    return s.with_run_window(duration, 0.0)


class Listener:
    """Every status the robot publishes on its ``memq://`` LCM, handled after it ran."""

    def __init__(self):
        self.lcm, self.statuses = DrakeLcm("memq://"), []
        self.lcm.Subscribe("IIWA_STATUS", lambda data: self.statuses.append(iiwa_status_of(data)))

    def collect(self):
        while self.lcm.HandleSubscriptions(0) > 0:
            pass
        return self.statuses


def test_each_status_carries_the_state_of_its_own_time():
    """Status k is the arm at t_k (published before the period to t_{k+1} is computed)."""
    s, listener = robot_scenario(), Listener()
    report = run_robot(s, lcm=listener.lcm, duration_s=0.02)
    statuses = listener.collect()
    assert len(statuses) == report.statuses == 21
    reference = RobotRun(build_robot(s), s)
    reference.simulator.Initialize()
    for k, status in enumerate(statuses):
        reference.advance(k * PERIOD)
        assert status.utime == int(k * PERIOD * 1e6) or status.utime == round(k * PERIOD * 1e6)
        np.testing.assert_array_equal(status.joint_position_measured,
                                      reference.port("measured_state")[:2])


def test_the_overruns_are_the_ticks_reached_late(monkeypatch):
    s = robot_scenario()
    monkeypatch.setattr(robot_module, "wait_until", lambda deadline: 0.0)  # never late
    assert run_robot(s, lcm_url="memq://", duration_s=0.02).overruns == 0
    late = iter([0.0, 0.002] * 20)
    monkeypatch.setattr(robot_module, "wait_until", lambda deadline: next(late))
    assert run_robot(s, lcm_url="memq://", duration_s=0.02).overruns == 10


def test_the_status_count_is_exact_after_an_interrupt(monkeypatch):
    s, listener = robot_scenario(1.0), Listener()
    calls = [0]

    def wait_until(deadline):
        calls[0] += 1
        if calls[0] == 10:
            raise KeyboardInterrupt
        return 0.0

    monkeypatch.setattr(robot_module, "wait_until", wait_until)
    report = run_robot(s, lcm=listener.lcm)
    assert report.stopped == "interrupted"
    assert report.statuses == len(listener.collect()) == 10


def test_an_unexpected_error_sends_zero_torque_and_keeps_the_record(monkeypatch):
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(300))
    record = Sampler.record

    def failing(self, status, torque):
        if self.k == 5:
            raise RuntimeError("planted")
        record(self, status, torque)

    monkeypatch.setattr(Sampler, "record", failing)
    result = drive_scripted(robot, lcm)
    robot.collect()
    assert result.stop.reason == "unexpected error" and result.stop.fault
    assert "RuntimeError: planted" in result.stop.detail
    assert result.run.stats["samples"] == 5
    assert all(np.all(torque == 0.0) for _, torque in robot.commands[-3:])


def test_a_robot_away_from_the_start_is_refused_or_started_from_where_it_is():
    q, qdot = states(300)
    q += np.radians([10.0, -5.0])  # 10 deg off the run's start (the first is 0.3 rad sin)
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, q, qdot)
    with pytest.raises(ValueError, match=r"the robot is not where the run starts: joint joint1 "
                                         r"at 10\.00 deg, the run's start"):
        drive(scenario(), "saturated-rise", DriveSettings(lcm_url="memq://"), lcm=lcm,
              on_listening=robot.publish_next)
    robot.collect()
    assert robot.commands == []  # not one command
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, q, qdot)
    result = drive_scripted(robot, lcm, duration=0.05)
    assert result.started_from_measured
    # The trajectory starts at the pose measured when the run began.
    first = result.run.arrays["q_desired"][0]
    assert np.all(np.abs(first - robot.q[1]) < 0.05)


def test_the_robots_joints_stop_at_their_limits():
    """Full torque on a joint for half a second: the arm stops at the joint's limit (within a
    degree of penetration) where the continuous plant alone goes through it."""
    s = load_scenario("panda").replace(control_period_s=PERIOD)
    s.driver.gravity_compensation = True
    robot = build_robot(s)
    run = RobotRun(robot, s)
    run.simulator.Initialize()
    n = robot.num_joints
    upper = robot.plant.GetPositionUpperLimits()
    torque = np.zeros(n)
    torque[0] = s.actuator_limits_nm[0]
    for k in range(500):
        run.offer(iiwa_command_bytes(int(k * PERIOD * 1e6), torque))
        run.advance((k + 1) * PERIOD)
        q = run.port("measured_state")[:n]
        assert q[0] < upper[0] + math.radians(1.0)
    assert q[0] > upper[0] - math.radians(1.0)  # it got there and stayed


def test_a_signal_in_a_loop_is_noted_and_acted_on_between_ticks():
    """SIGTERM and SIGINT inside a lab loop only set a flag (an exception raised inside a
    call into Drake came out as pybind11's TypeError, a robot exiting 1 with no report);
    the loop stops at its next check, and the handlers are restored after."""
    import os
    import signal

    from satrise_drake.lab.realtime import StopSignals

    before = signal.getsignal(signal.SIGTERM)
    with StopSignals() as signals:
        os.kill(os.getpid(), signal.SIGTERM)
        assert signals.requested
        with pytest.raises(KeyboardInterrupt):
            signals.check()
    assert signal.getsignal(signal.SIGTERM) is before


def test_the_robot_stopped_by_sigint_reports_where_it_stopped(monkeypatch):
    import os
    import signal

    s, listener = robot_scenario(1.0), Listener()
    ticks = [0]

    def wait_until(deadline):
        ticks[0] += 1
        if ticks[0] == 25:
            os.kill(os.getpid(), signal.SIGINT)  # noted; the loop stops at the next tick
        return 0.0

    monkeypatch.setattr(robot_module, "wait_until", wait_until)
    report = run_robot(s, lcm=listener.lcm)
    assert report.stopped == "interrupted"
    # Statuses of ticks 0-24 went out; the signal came during the 25th wait; the next tick
    # stopped before its status.
    assert report.statuses == len(listener.collect()) == 25


@pytest.mark.parametrize("status_period, missed", [(0.005, 0), (0.0, 4 * 39)])
def test_statuses_at_the_drivers_period_are_expected_not_missed(status_period, missed):
    """A robot reporting every 5 ms (Drake's kIiwaLcmStatusPeriod) to a 1 ms law: with the
    driver's lcm_status_period said, no status is missed (the law samples five times per
    status); left at the control period, four per status are."""
    q, qdot = states(300)
    utimes = [k * 5000 for k in range(300)]
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, q, qdot, utimes=utimes)
    s = scenario(0.195)
    s.driver.lcm_status_period = status_period
    result = drive(s, "saturated-rise", DriveSettings(lcm_url="memq://", start="from-measured"),
                   lcm=lcm, on_listening=robot.publish_next)
    assert result.stop.reason == "duration"
    assert result.run.stats["samples"] == 40
    assert result.timing.missed == missed


def test_the_robot_says_when_it_refuses_commands(monkeypatch):
    s, listener = robot_scenario(0.03), Listener()
    changes = []
    ticks = [0]

    def wait_until(deadline):
        ticks[0] += 1
        torque = [math.nan, 0.0] if 10 <= ticks[0] < 20 else [1.0, 0.0]
        listener.lcm.Publish("IIWA_COMMAND", iiwa_command_bytes(ticks[0] * 1000, torque))
        return 0.0

    monkeypatch.setattr(robot_module, "wait_until", wait_until)
    report = run_robot(s, lcm=listener.lcm, duration_s=0.03,
                       on_change=lambda t, what: changes.append(what))
    assert changes == ["commanded", "refusing commands: a torque that is not finite",
                       "commanded"]
    assert report.rejected == 10 and report.holds[1][1].startswith("refusing commands")


@pytest.mark.parametrize("field, value, match", [
    ("messages", "ur", r"driver\.messages must be one of iiwa, panda; got 'ur'"),
    ("control_mode", "position_only", r"driver\.control_mode must be 'torque_only'"),
    ("lcm_status_period", 0.0015, r"must be a whole multiple of control_period_s \(0\.001 s\)"),
    ("lcm_status_period", -0.005, r"driver\.lcm_status_period must be 0 or a positive"),
    ("hold_off_periods", 0, r"driver\.hold_off_periods must be a whole number of periods"),
    ("watchdog_periods", 2.5, r"driver\.watchdog_periods must be a whole number of periods"),
])
def test_a_driver_section_that_does_not_fit_is_one_line(field, value, match):
    from satrise_drake.assembly.scenario import validate_scenario

    s = scenario()
    setattr(s.driver, field, value)
    with pytest.raises(ValueError, match=match):
        validate_scenario(s)


def test_a_driver_section_loads_from_a_scenario_file(tmp_path):
    import pathlib

    from satrise_drake.assembly.scenario import load_scenario

    urdf = pathlib.Path(__file__).parents[1] / "models" / "two_link_arm.urdf"
    path = tmp_path / "driven.yaml"
    path.write_text(f"name: driven\nmodel: {urdf}\n"
                    "control_period_s: 0.001\ndriver:\n  messages: panda\n"
                    "  gravity_compensation: false\n  lcm_status_period: 0.005\n"
                    "  watchdog_periods: 40\n")
    driver = load_scenario(str(path)).driver
    assert (driver.messages, driver.gravity_compensation, driver.lcm_status_period,
            driver.watchdog_periods, driver.hold_off_periods) == ("panda", False, 0.005, 40, 5)
    assert driver.channels() == ("PANDA_STATUS", "PANDA_COMMAND")
    path.write_text(path.read_text().replace("messages: panda", "messages: ur"))
    with pytest.raises(ValueError, match=r"^driver\.messages must be one of iiwa, panda; "
                                         r"got 'ur'$"):
        load_scenario(str(path))


def test_a_bad_datagram_after_a_good_command_never_hides_it(monkeypatch):
    """Within one period a good command, then datagrams that are no command of the robot's
    size (truncated, another size, another type, negative counts): the good one is applied,
    each bad one counted, and the robot says it refuses them."""
    s, listener = robot_scenario(0.03), Listener()
    good = iiwa_command_bytes(0, [1.0, 2.0])
    # The count of torques (after the fingerprint, utime and an empty position list) -3.
    negative = good[:20] + struct.pack(">i", -3) + good[24:]
    bad = [good[:-3], iiwa_command_bytes(0, [1.0, 2.0, 3.0]), b"\x00" * 2000, negative,
           good + b"\x00" * 8]
    ticks, changes = [0], []

    def wait_until(deadline):
        ticks[0] += 1
        listener.lcm.Publish("IIWA_COMMAND", iiwa_command_bytes(ticks[0] * 1000, [3.0, -1.0]))
        if ticks[0] == 10:
            for data in bad:
                listener.lcm.Publish("IIWA_COMMAND", data)
        return 0.0

    monkeypatch.setattr(robot_module, "wait_until", wait_until)
    report = run_robot(s, lcm=listener.lcm, duration_s=0.03,
                       on_change=lambda t, what: changes.append(what))
    assert report.refused_datagrams == len(bad)
    assert report.held_off == 1 and report.rejected == 0  # only before the first command
    assert any(c.startswith("refusing commands: ") for c in changes)
    applied = [s.joint_torque_measured for s in listener.collect()[2:]]
    assert all(np.allclose(a, [3.0, -1.0]) for a in applied)


def test_a_clock_that_jumps_far_ahead_stops_the_run_at_once():
    """A status whose utime jumps by 1e12 us: not a billion samples of catching up, a stop
    (zero torque) naming the jump."""
    lcm = DrakeLcm("memq://")
    utimes = [k * 1000 for k in range(300)]
    utimes[20] = utimes[19] + 10**12
    robot = ScriptedRobot(lcm, *states(300), utimes=utimes)
    result = drive_scripted(robot, lcm)
    robot.collect()
    assert result.stop.reason == "clock went back" and result.stop.fault
    assert "jumped 1e+06 s ahead" in result.stop.detail
    assert result.run.stats["samples"] == 20
    assert np.all(robot.commands[-1][1] == 0.0)


@pytest.mark.parametrize("options, match", [
    (["--lcm-url", "bogus://x"], "must be udpm://GROUP:PORT"),
    (["--lcm-url", ""], "must be udpm://GROUP:PORT"),
    (["--lcm-url", "udpm://nonsense"], "must name a multicast IPv4 group"),
    (["--lcm-url", "udpm://239.1.2.3:99999?ttl=0"], "Port out of range"),
    (["--lcm-url", "udpm://10.1.2.3:2000?ttl=0"], "not a multicast group"),
    (["--lcm-url", "udpm://239.1.2.3:2000?ttl=abc"], "ttl must be a whole number"),
    (["--status-channel", ""], "the status channel must be 1 to 63 printable"),
    (["--command-channel", "C" * 300], "the command channel must be 1 to 63 printable"),
    (["--period", "1e300"], "status period is at most|Nyquist"),
])
@pytest.mark.parametrize("command", ["robot", "drive"])
def test_lab_options_that_cannot_work_are_refused_up_front(command, options, match, capsys,
                                                          tmp_path):
    from satrise_drake.cli import main

    # A robot that took the options would stop after 50 ms of its clock.
    extra = ["--out", str(tmp_path / "out")] if command == "drive" else ["--duration", "0.05"]
    code = main([command, "--scenario", "paper-experiment-hardware", *options, *extra])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and re.search(match, err[0]), err
    assert not (tmp_path / "out").exists()


def test_a_log_cut_inside_an_event_replays_every_whole_event_and_says_where(tmp_path):
    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(101))
    log_file = tmp_path / "run.lcmlog"
    drive_scripted(robot, lcm, duration=0.1, lcm_log=str(log_file))
    whole = replay(started_from(scenario(0.1), robot.q[0]), "saturated-rise", str(log_file))
    data = log_file.read_bytes()
    events = list(read_events(str(log_file)))
    log_file.write_bytes(data[:-7])  # the writer killed inside the last event
    cut = replay(started_from(scenario(0.1), robot.q[0]), "saturated-rise", str(log_file))
    last = events[-1]
    assert cut.cut_at_byte == len(data) - (28 + len(last.channel) + len(last.data))
    assert whole.cut_at_byte is None
    # The cut event is the last stop command: every status replayed.
    assert cut.run.stats["samples"] == whole.run.stats["samples"] == 101


def cli(*arguments):
    from satrise_drake.cli import main

    return main(list(arguments))


def test_the_lab_never_replaces_a_file_it_did_not_write(tmp_path, capsys):
    import os

    mine = tmp_path / "notes.txt"
    mine.write_text("a user's notes\n")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for target, why in ((mine, "exists and satrise-drake did not write it"),
                        (fifo, "exists and is not a regular file")):
        assert cli("drive", "--scenario", "paper-experiment-hardware", "--lcm-log", str(target),
                   "--out", str(tmp_path / "out")) == 2
        assert why in capsys.readouterr().err
        assert cli("robot", "--scenario", "paper-experiment-hardware", "--report", str(target),
                   "--duration", "0.01") == 2
        assert why in capsys.readouterr().err
    assert mine.read_text() == "a user's notes\n" and not (tmp_path / "out").exists()


def test_the_robots_own_report_is_replaced_and_a_name_with_a_query_is_a_name(tmp_path, capsys):
    report = tmp_path / "robot?mode=w.json"
    for _ in range(2):  # the second run replaces the first's report
        assert cli("robot", "--scenario", "paper-experiment-hardware", "--lcm-url", "memq://",
                   "--report", str(report), "--duration", "0.01", "--quiet") == 0
        capsys.readouterr()
        assert '"written_by": "satrise-drake robot"' in report.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot?mode=w.json"]


def test_drives_own_log_is_known_and_a_log_path_with_a_query_is_written_as_named(tmp_path):
    from satrise_drake.cli.drive import place_file
    from satrise_drake.lab.lcm_log import written_by_drive

    lcm = DrakeLcm("memq://")
    robot = ScriptedRobot(lcm, *states(21))
    staged = tmp_path / "staged.lcmlog"
    drive_scripted(robot, lcm, duration=0.02, lcm_log=str(staged))
    assert written_by_drive(str(staged))
    target = tmp_path / "run?mode=w.lcmlog"
    place_file(str(staged), str(target))
    assert target.read_bytes() == staged.read_bytes()
    other = tmp_path / "other.lcmlog"
    other.write_bytes(b"\xed\xa1\xda\x01" + b"\x00" * 40)
    assert not written_by_drive(str(other))


class Intruder(ScriptedRobot):
    """A robot on whose bus another controller sends a command after status ``at``."""

    def __init__(self, *args, at, **kwargs):
        super().__init__(*args, **kwargs)
        self.at = at

    def publish_next(self):
        super().publish_next()
        if self.sent == self.at:
            self.lcm.Publish(COMMAND_CHANNEL, iiwa_command_bytes(0, [5.0, 5.0]))


COMMAND_CHANNEL = "IIWA_COMMAND"


def test_a_second_controller_on_the_bus_stops_the_run_with_zero_torque():
    lcm = DrakeLcm("memq://")
    robot = Intruder(lcm, *states(300), at=30)
    result = drive_scripted(robot, lcm)
    robot.collect()
    assert result.stop.reason == "another controller" and result.stop.fault
    assert "1 command(s) this controller did not send came on 'IIWA_COMMAND'" in \
        result.stop.detail
    assert np.all(robot.commands[-1][1] == 0.0)
    # Without one, the same run ends at its duration (its own commands are not foreign).
    lcm = DrakeLcm("memq://")
    assert drive_scripted(ScriptedRobot(lcm, *states(300)), lcm).stop.reason == "duration"


def test_the_robot_says_when_commands_crowd_in_and_applies_none_of_a_flood(monkeypatch):
    s, listener = robot_scenario(0.03), Listener()
    ticks, changes = [0], []

    def wait_until(deadline):
        ticks[0] += 1
        copies = {5: 2, 12: 300}.get(ticks[0], 1)
        torque = [9.0, 0.0] if ticks[0] == 12 else [1.0, 0.0]
        for _ in range(copies):
            listener.lcm.Publish("IIWA_COMMAND", iiwa_command_bytes(ticks[0] * 1000, torque))
        return 0.0

    monkeypatch.setattr(robot_module, "wait_until", wait_until)
    report = run_robot(s, lcm=listener.lcm, duration_s=0.03,
                       on_change=lambda t, what: changes.append(what))
    assert report.crowded == 2 and report.flooded == 1
    assert "2 commands in one period: more than one controller on the bus?" in changes
    assert "refusing commands: a flood of 300 datagrams in one period" in changes
    applied = [s.joint_torque_measured[0] for s in listener.collect()]
    assert 9.0 not in applied  # nothing of the flood reached the joints


def test_statuses_skipped_while_the_controller_fell_behind_are_missed_not_a_fault():
    """The controller takes the newest status: 35 statuses the robot published while it was
    busy are counted missed, and the run goes on (a clock that jumps by a second and more
    than the wall time is a fault; this is not)."""
    lcm = DrakeLcm("memq://")
    utimes = [k * 1000 + (35_000 if k >= 20 else 0) for k in range(300)]
    robot = ScriptedRobot(lcm, *states(300), utimes=utimes)
    result = drive_scripted(robot, lcm)
    assert result.stop.reason == "duration"
    assert result.timing.missed == 35
