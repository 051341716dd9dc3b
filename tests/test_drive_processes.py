"""The robot and the controller as two processes over LCM (UDP multicast on the loopback
interface, a private group and port per test): a driven run, its faults, the guarantees.

Each waits for a readiness signal (the robot's ``ready`` line, the lines it prints when it
is commanded or holds off, the commands seen on the bus), never a fixed time, and no timing
is asserted: on a loaded machine, a watchdog or hold-off in a test is longer than the
defaults (those are covered in ``test_drive_memq.py`` and ``test_command_guard.py``)."""

import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from helpers import iiwa_command_bytes, iiwa_command_of, iiwa_status_of
from pydrake.lcm import DrakeLcm

from satrise_drake.cli.drive import private_url

pytestmark = pytest.mark.slow

COMMAND = [sys.executable, "-m", "satrise_drake.cli"]
SCENARIO = ["--scenario", "paper-experiment-hardware"]
TIMEOUT = 180.0
LIMITS = np.array([60.0, 15.0])  # the scenario's torque limits [N m]


class Lines:
    """The lines a pipe delivers, read by a thread, waited for by pattern."""

    def __init__(self, pipe):
        self.lines, self._changed = [], threading.Condition()
        threading.Thread(target=self._read, args=(pipe,), daemon=True).start()

    def _read(self, pipe):
        for line in iter(pipe.readline, ""):
            with self._changed:
                self.lines.append(line.rstrip("\n"))
                self._changed.notify_all()
        with self._changed:
            self.lines.append(None)  # the pipe closed
            self._changed.notify_all()

    def wait_for(self, pattern: str, start: int = 0) -> int:
        """The index of the first line from ``start`` on matching ``pattern``."""
        deadline = time.monotonic() + TIMEOUT
        with self._changed:
            while True:
                for i in range(start, len(self.lines)):
                    if self.lines[i] is None:
                        raise AssertionError(f"the process ended before {pattern!r}: "
                                             f"{self.lines}")
                    if re.search(pattern, self.lines[i]):
                        return i
                remaining = deadline - time.monotonic()
                assert remaining > 0, f"never saw {pattern!r}: {self.lines}"
                self._changed.wait(remaining)


class Bus:
    """This test's own view of the LCM bus: a thread handling messages, keeping each
    status and command (decoded) and calling ``on_status(status)`` if given."""

    def __init__(self, url, on_status=None):
        self.statuses, self.commands = [], []
        self._lcm, self._on_status = DrakeLcm(url), on_status
        self._lcm.Subscribe("IIWA_STATUS", self._status)
        self._lcm.Subscribe("IIWA_COMMAND", lambda data: self.commands.append(
            iiwa_command_of(data)))
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _status(self, data):
        status = iiwa_status_of(data)
        self.statuses.append(status)
        if self._on_status is not None:
            self._on_status(self._lcm, status)

    def _spin(self):
        while not self._stop.is_set():
            # Every waiting datagram (one per call): a thread that took one per wait fell
            # behind two streams at 1 kHz and lost datagrams when the socket's buffer filled.
            while self._lcm.HandleSubscriptions(20) > 0 and not self._stop.is_set():
                pass

    def wait_until(self, condition):
        deadline = time.monotonic() + TIMEOUT
        while not condition():
            assert time.monotonic() < deadline, "the bus never showed it"
            time.sleep(0.005)

    def close(self):
        self._stop.set()
        self._thread.join(timeout=10)


def robot(url, *options):
    process = subprocess.Popen([*COMMAND, "robot", *SCENARIO, "--lcm-url", url, *options],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err = Lines(process.stdout), Lines(process.stderr)
    try:
        out.wait_for(r"^robot: ready: 2 joints")
    except BaseException:
        process.kill()
        raise
    return process, err


def drive(url, tmp_path, *options):
    return subprocess.Popen(
        [*COMMAND, "drive", *SCENARIO, "--lcm-url", url, "--duration", "60", "--steady-from",
         "1", "--out", str(tmp_path / "driven"), "--quiet", *options],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def stop(process) -> int:
    """Interrupts ``process`` (a robot writes its report and exits 0) and waits; killed if it
    does not end, so no test leaves a process behind."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    try:
        return process.wait(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
        raise


def test_drive_with_robot_writes_the_reports_and_its_log_replays(tmp_path):
    out, log = tmp_path / "run", tmp_path / "run.lcmlog"
    done = subprocess.run(
        [*COMMAND, "drive", "--with-robot", *SCENARIO, "--duration", "1", "--steady-from",
         "0.5", "--watchdog", "2", "--lcm-log", str(log), "--out", str(out), "--quiet"],
        check=False, capture_output=True, text=True, timeout=TIMEOUT)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    timing = json.loads((out / "timing.json").read_text())
    controller, robot_side = timing["controller"], timing["robot"]
    # Every status of the robot up to the last one taken (at 1 s, or past it if the newest
    # came after a gap) was a sample or counted missed, whatever the load.
    last = np.load(out / "log.npz")["t"][-1]
    assert last >= 1.0 - 0.5e-3
    assert controller["samples"] + controller["missed_statuses"] == round(last / 1e-3) + 1
    assert timing["stop"]["reason"] == "duration" and not timing["stop"]["fault"]
    assert robot_side["stopped"] == "interrupted" and robot_side["rejected"] == 0
    assert robot_side["fresh"] > 0
    assert robot_side["fresh"] + robot_side["stale"] + robot_side["held_off"] >= 1000
    assert all(math.isfinite(v) for v in summary["rms_error_deg"])
    assert np.all(np.abs(summary["max_abs_control"]) <= np.array([52.0, 13.0]) + 1e-9)
    for name in ("log.npz", "timing.png", "tracking_error.png", "torque.png"):
        assert (out / name).is_file(), name
    replayed = subprocess.run(
        [*COMMAND, "drive", "--replay", str(log), *SCENARIO, "--duration", "1",
         "--steady-from", "0.5", "--out", str(tmp_path / "replayed"), "--quiet"],
        check=False, capture_output=True, text=True, timeout=TIMEOUT)
    assert replayed.returncode == 0, replayed.stderr
    connection = json.loads((tmp_path / "replayed" / "timing.json").read_text())["connection"]
    assert connection["commands_compared"] == controller["samples"]
    assert connection["max_command_difference_nm"] == 0.0
    again = json.loads((tmp_path / "replayed" / "summary.json").read_text())
    assert again["rms_error_deg"] == summary["rms_error_deg"]


def test_the_robot_killed_the_watchdog_stops_the_controller_with_one_line(tmp_path):
    url = private_url()
    robot_process, robot_err = robot(url, "--hold-off", "1")
    driver = drive(url, tmp_path, "--watchdog", "0.2")
    driver_err = Lines(driver.stderr)
    bus = Bus(url)
    try:
        robot_err.wait_for(r"^robot: commanded from t = ")
        assert driver.poll() is None
        robot_process.kill()
        robot_process.wait(timeout=TIMEOUT)
        assert driver.wait(timeout=TIMEOUT) == 1
        driver_err.wait_for(r"^satrise-drake: error: no status from the robot for ")
        lines = [line for line in driver_err.lines if line is not None]
        assert len(lines) == 1, lines
        assert "(the watchdog is 200 ms, 200 status periods); sent zero torque and stopped" in \
            lines[0]
        bus.wait_until(lambda: bus.commands)
        assert np.all(bus.commands[-1][1] == 0.0)
    finally:
        bus.close()
        stop(driver)
        stop(robot_process)
    # The run's record is kept: what ran, and why it stopped.
    timing = json.loads((tmp_path / "driven" / "timing.json").read_text())
    assert timing["stop"]["reason"] == "watchdog" and timing["stop"]["fault"]
    assert timing["controller"]["samples"] > 0


def test_the_controller_killed_the_robot_applies_zero_torque_and_says_so(tmp_path):
    url = private_url()
    report = tmp_path / "robot.json"
    robot_process, robot_err = robot(url, "--report", str(report))
    driver = drive(url, tmp_path, "--watchdog", "2")
    bus = Bus(url)
    try:
        robot_err.wait_for(r"^robot: commanded from t = ")
        bus.wait_until(lambda: len(bus.commands) >= 100)
        driver.kill()
        driver.wait(timeout=TIMEOUT)
        killed_at = len(robot_err.lines)
        # A hold-off seen before the kill (a loaded machine) is followed by "commanded";
        # the one after it is final.
        held = robot_err.wait_for(r"^robot: no command: applying zero torque from t = ",
                                  start=killed_at - 1)
        seen = len(bus.statuses)
        bus.wait_until(lambda: len(bus.statuses) >= seen + 20)
        # From the tick after the one the robot names on (a status of that tick may still
        # carry the last command, published as the line is written): zero torque.
        since = float(re.search(r"from t = ([-\d.e+]+)", robot_err.lines[held]).group(1))
        after = [s for s in bus.statuses[seen:] if s.utime * 1e-6 > since + 1e-3]
        assert len(after) >= 15
        assert all(np.all(np.array(s.joint_torque_measured) == 0.0) for s in after)
        assert stop(robot_process) == 0
        assert not any("commanded" in (line or "") for line in robot_err.lines[held + 1:])
        done = json.loads(report.read_text())
        assert done["holds"][-1][1] == "zero torque" and done["held_off"] >= 20
        assert done["stopped"] == "interrupted" and done["fresh"] > 0
    finally:
        bus.close()
        stop(driver)
        stop(robot_process)


def test_commands_with_nan_or_above_the_limits_are_never_applied(tmp_path):
    url = private_url()
    report = tmp_path / "robot.json"
    robot_process, _ = robot(url, "--report", str(report), "--hold-off", "1", "--quiet")
    bad = [np.array([1.0, -0.5]), np.array([math.nan, 1.0]), np.array([600.0, -150.0]),
           np.array([1.0, 2.0, 3.0]), np.array([math.inf, 0.0]), np.array([-61.0, 14.0])]

    answered = []

    def answer(lcm, status):
        torque = bad[len(answered) % len(bad)]
        answered.append(status.utime)
        lcm.Publish("IIWA_COMMAND", iiwa_command_bytes(status.utime, torque,
                                                       status.joint_position_measured))

    bus = Bus(url, on_status=answer)
    try:
        bus.wait_until(lambda: len(bus.statuses) >= 600)
    finally:
        bus.close()
        status = stop(robot_process)
    assert status == 0
    applied = np.array([s.joint_torque_measured for s in bus.statuses])
    assert np.all(np.isfinite(applied))
    assert np.all(np.abs(applied) <= LIMITS)
    seen = {tuple(row) for row in applied}
    assert (60.0, -15.0) in seen and (-60.0, 14.0) in seen  # clamped, applied
    done = json.loads(report.read_text())
    # NaN and infinity refused by the guard, three torques by the gate, big ones clamped.
    assert done["rejected"] > 0 and done["refused_datagrams"] > 0 and done["clamped"] > 0


def test_sigint_of_drive_sends_zero_torque_and_exits_130(tmp_path):
    url = private_url()
    robot_process, _ = robot(url, "--hold-off", "1", "--quiet")
    bus = Bus(url)
    driver = drive(url, tmp_path, "--watchdog", "2")
    try:
        bus.wait_until(lambda: len(bus.commands) >= 100)
        driver.send_signal(signal.SIGINT)
        code = driver.wait(timeout=TIMEOUT)
        assert code == 130, driver.stderr.read()
        # What the robot applies from then on, as its statuses say (an observer of the
        # commands themselves can miss datagrams; the robot keeps the last it got): zero.
        # The observer may still be working off statuses from before the end: a second of
        # the robot's statuses later, the last ones are after it.
        seen = len(bus.statuses)
        bus.wait_until(lambda: len(bus.statuses) >= seen + 1000)
        assert all(np.all(np.array(s.joint_torque_commanded) == 0.0)
                   for s in bus.statuses[-20:])
    finally:
        bus.close()
        stop(driver)
        stop(robot_process)
    timing = json.loads((tmp_path / "driven" / "timing.json").read_text())
    assert timing["stop"]["reason"] == "interrupted" and not timing["stop"]["fault"]


def test_the_robot_child_dies_with_drive_killed_by_sigkill(tmp_path):
    """kill -9 of ``drive --with-robot`` leaves no robot running: the kernel stops the child
    (PR_SET_PDEATHSIG) and it ends as on SIGTERM."""
    driver = subprocess.Popen(
        [*COMMAND, "drive", "--with-robot", *SCENARIO, "--duration", "60", "--out",
         str(tmp_path / "driven"), "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    child = None
    try:
        deadline = time.monotonic() + TIMEOUT
        while child is None:  # the robot child, once it runs the package's robot command
            assert time.monotonic() < deadline and driver.poll() is None
            children = subprocess.run(["pgrep", "-P", str(driver.pid)], check=False,
                                      capture_output=True, text=True).stdout.split()
            for pid in children:
                try:
                    with open(f"/proc/{pid}/cmdline", "rb") as f:
                        if b"robot" in f.read().split(b"\0"):
                            child = int(pid)
                except FileNotFoundError:
                    pass
            time.sleep(0.05)
        driver.kill()
        driver.wait(timeout=TIMEOUT)
        deadline = time.monotonic() + TIMEOUT
        while os.path.exists(f"/proc/{child}") and not _zombie(child):
            assert time.monotonic() < deadline, "the robot child outlived its parent"
            time.sleep(0.05)
    finally:
        if driver.poll() is None:
            driver.kill()
        if child is not None and os.path.exists(f"/proc/{child}"):
            os.kill(child, signal.SIGKILL)


def _zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] == "Z"
    except FileNotFoundError:
        return False
