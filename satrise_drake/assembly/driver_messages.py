"""The driver messages between a robot and its controller: Drake's iiwa status and command,
in torque mode, for any joint count.

Why these: they are the messages of Drake's own arm drivers (``drake-iiwa-driver``, and
``pydrake.manipulation``'s ``IiwaStatusSender``, ``IiwaCommandReceiver`` and their mirrors,
each for a joint count given at construction), so a controller here talks to a Drake
simulation, Drake's ``hardware_sim`` or a real driver alike. The status carries what the law
needs and what a lab checks: the measured positions, the estimated velocities, the torque
commanded and the torque measured (applied), and the robot's time (``utime``). The command in
torque-only mode carries the torques (and, as the message requires, positions, which the robot
ignores in that mode). The Panda's messages have a torque mode too, but they carry the Franka
controller's desired states, robot and control modes and a command success rate that a
simulated robot would have to invent, and the iiwa's are the ones Drake's examples exchange.

Each command's ``utime`` is that of the status it answers, so the robot can tell a fresh
command from a stale one.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status
from pydrake.lcm import DrakeLcm

# LCM over UDP multicast that stays on this machine (ttl=0: the loopback interface).
DEFAULT_LCM_URL = "udpm://239.241.129.92:20185?ttl=0"


def open_lcm(url: str) -> DrakeLcm:
    """Drake's LCM at ``url`` (``udpm://``, ``memq://``, ``file://PATH?mode=w`` for a log).

    Raises:
        ValueError: one line: the URL cannot be opened (Drake's reason, first line).
    """
    try:
        return DrakeLcm(url)
    except RuntimeError as error:
        raise ValueError(f"cannot open LCM at {url!r}: "
                         f"{str(error).strip().splitlines()[0]}") from None


@dataclass(frozen=True)
class DriverChannels:
    """The LCM channels of one robot."""

    status: str = "IIWA_STATUS"
    command: str = "IIWA_COMMAND"


@dataclass(frozen=True)
class Status:
    """One status message, decoded (SI units: rad, rad/s, N m; the robot's time ``utime`` in
    microseconds, as the message has it)."""

    utime: int
    position: np.ndarray
    velocity: np.ndarray
    torque_commanded: np.ndarray
    torque_measured: np.ndarray


def decode_status(data: bytes) -> Status:
    """A status from its bytes.

    Raises:
        ValueError: the bytes are not an ``lcmt_iiwa_status``.
    """
    try:
        message = lcmt_iiwa_status.decode(data)
    except ValueError:
        raise ValueError("a message on the status channel is not an lcmt_iiwa_status") from None
    return Status(utime=int(message.utime),
                  position=np.array(message.joint_position_measured, dtype=float),
                  velocity=np.array(message.joint_velocity_estimated, dtype=float),
                  torque_commanded=np.array(message.joint_torque_commanded, dtype=float),
                  torque_measured=np.array(message.joint_torque_measured, dtype=float))


def encode_status(utime: int, position, velocity, torque_commanded, torque_measured) -> bytes:
    """A status as Drake's ``IiwaStatusSender`` fills it: positions measured (also given as
    commanded and interpolated: a torque-mode robot has no position command), velocities
    estimated, torques commanded and measured (applied), no external torque."""
    message = lcmt_iiwa_status()
    message.utime = int(utime)
    position = [float(v) for v in position]
    n = message.num_joints = len(position)
    message.joint_position_measured = position
    message.joint_position_commanded = position
    message.joint_position_ipo = position
    message.joint_velocity_estimated = [float(v) for v in velocity]
    message.joint_torque_commanded = [float(v) for v in torque_commanded]
    message.joint_torque_measured = [float(v) for v in torque_measured]
    message.joint_torque_external = [0.0] * n
    return message.encode()


def encode_command(utime: int, position, torque) -> bytes:
    """A torque-mode command (its positions are the measured ones, ignored in that mode)."""
    message = lcmt_iiwa_command()
    message.utime = int(utime)
    message.num_joints = len(position)
    message.joint_position = [float(v) for v in position]
    message.num_torques = len(torque)
    message.joint_torque = [float(v) for v in torque]
    return message.encode()


def decode_command(data: bytes) -> tuple[int, np.ndarray] | None:
    """``(utime, torques)`` of a command, or None for bytes that are not one."""
    try:
        message = lcmt_iiwa_command.decode(data)
    except ValueError:
        return None
    return int(message.utime), np.array(message.joint_torque, dtype=float)


class Inbox:
    """The newest message of one channel, kept as it arrives (``DrakeLcm.Subscribe``), with
    when it arrived (``time.perf_counter``) and how many came in all."""

    def __init__(self, lcm, channel: str):
        self.data: bytes | None = None
        self.arrived = 0.0
        self.count = 0
        self.taken = 0
        lcm.Subscribe(channel, self._on_message)

    def _on_message(self, data) -> None:
        self.data = bytes(data)
        self.arrived = time.perf_counter()
        self.count += 1

    def take(self) -> bytes | None:
        """The newest message not taken yet, or None."""
        if self.count == self.taken:
            return None
        self.taken = self.count
        return self.data


def drain(lcm, timeout_ms: int = 0) -> int:
    """Handles every message waiting on ``lcm`` (Drake's ``HandleSubscriptions`` handles one
    per call: a backlog would otherwise be worked off one message per period, each late),
    waiting up to ``timeout_ms`` for the first; returns how many."""
    handled = lcm.HandleSubscriptions(timeout_ms)
    total = handled
    while handled > 0:
        handled = lcm.HandleSubscriptions(0)
        total += handled
    return total
