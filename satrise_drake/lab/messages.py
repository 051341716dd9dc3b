"""The driver messages on the wire, and the gate every datagram passes before Drake's
driver systems see it.

What the messages mean is Drake's: both sides are built from Drake's own driver systems
(the robot: ``IiwaCommandReceiver`` in torque-only mode and ``IiwaStatusSender``, or the
Panda's ``PandaCommandReceiver`` and ``PandaStatusSender``; the controller:
``IiwaStatusReceiver`` and ``IiwaCommandSender``, or ``PandaStatusReceiver`` and
``PandaCommandSender``). No field is encoded or decoded by hand here.

What this module adds is the gate between the wire and those systems. Drake's
``LcmSubscriberSystem`` with the C++ serializer ends the process when a truncated datagram
reaches its forced update (its ``Deserialize`` fails ``consumed == message_length``,
measured with Drake 1.51.1), and the receivers throw on a count that is not the joint count.
So each datagram is decoded first by Drake's Python message class (lcm-gen: the
fingerprint, the lengths), its counts are checked against the joint count, and only a
message that passes is handed, re-encoded, to Drake's C++ serializer and into the
receiver's message input (``FixValue``). One that fails is refused, with the reason, and
counted by the caller; it never reaches a system.
"""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass

from drake import lcmt_iiwa_command, lcmt_iiwa_status, lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm
from pydrake.manipulation import (
    IiwaCommandReceiver,
    IiwaCommandSender,
    IiwaControlMode,
    IiwaStatusReceiver,
    IiwaStatusSender,
    PandaCommandReceiver,
    PandaCommandSender,
    PandaControlMode,
    PandaStatusReceiver,
    PandaStatusSender,
)
from pydrake.systems.lcm import _Serializer_


class Refused(ValueError):
    """A datagram that is not a message of the expected type and size (one line)."""


class WrongJointCount(Refused):
    """A message of the right type for another joint count."""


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


def _decode(kind, data: bytes):
    try:
        return kind.decode(data)
    except (ValueError, struct.error, OverflowError, MemoryError):
        raise Refused(f"not an {kind.__name__} ({len(data)} bytes)") from None


@dataclass(frozen=True)
class Messages:
    """One driver's messages: Drake's message types, the systems that give them meaning,
    and the checks of the gate."""

    name: str
    status_type: type
    command_type: type
    # The status receiver's velocity output ("velocity_estimated" / "velocity_measured").
    velocity_port: str
    # The status message's measured positions.
    position_field: str

    def __post_init__(self):
        object.__setattr__(self, "_status", _Serializer_[self.status_type]())
        object.__setattr__(self, "_command", _Serializer_[self.command_type]())

    # --- the gate ----------------------------------------------------------------------

    def check_status(self, data: bytes, n: int):
        """The status in ``data`` (Drake's Python message), checked to be one of ``n``
        joints.

        Raises:
            Refused: naming what is wrong.
        """
        message = _decode(self.status_type, data)
        if message.num_joints != n:
            raise WrongJointCount(f"a status of {message.num_joints} joints (the scenario has {n})")
        return message

    def check_command(self, data: bytes, n: int):
        """The torque command in ``data``, checked: ``n`` torques (an iiwa command's
        positions may be left out, as Drake's ``IiwaCommandSender`` in torque-only mode
        does, or be ``n``; a Panda command carries torques only, in torque mode).

        Raises:
            Refused: naming what is wrong.
        """
        message = _decode(self.command_type, data)
        if self.name == "iiwa":
            torques, positions = message.num_torques, message.num_joints
            if positions not in (0, n):
                raise Refused(f"a command of {positions} positions (the robot has {n} joints)")
        else:
            torques = message.num_joint_torque
            if message.num_joint_position or message.num_joint_velocity:
                raise Refused("a Panda command with positions or velocities (torque mode "
                              "takes torques only)")
            if message.control_mode_expected != int(PandaControlMode.kTorque):
                raise Refused(f"a Panda command for control mode "
                              f"{message.control_mode_expected} (torque mode is "
                              f"{int(PandaControlMode.kTorque)})")
        if torques != n:
            raise Refused(f"a command of {torques} torques (the robot has {n} joints)")
        return message

    def measured_position(self, status) -> list:
        """A checked status's measured positions [rad]."""
        return list(getattr(status, self.position_field))

    # --- into and out of Drake's systems -------------------------------------------------

    def status_value(self, message):
        """``message`` (checked) as the C++ value a status receiver's input takes."""
        value = self._status.CreateDefaultValue()
        self._status.Deserialize(message.encode(), value)
        return value

    def command_value(self, message):
        """``message`` (checked) as the C++ value a command receiver's input takes."""
        value = self._command.CreateDefaultValue()
        self._command.Deserialize(message.encode(), value)
        return value

    def empty_command_value(self):
        """The C++ value of no command yet (Drake's receivers then give zero torque)."""
        return self._command.CreateDefaultValue()

    def status_bytes(self, value) -> bytes:
        """The bytes of a status sender's output ``value``."""
        return self._status.Serialize(value)

    def command_bytes(self, value) -> bytes:
        """The bytes of a command sender's output ``value``."""
        return self._command.Serialize(value)

    def zero_command(self, n: int, utime: int) -> bytes:
        """A torque command of ``n`` zeros answering the status of ``utime`` (a stop)."""
        message = self.command_type()
        message.utime = int(utime)
        if self.name == "iiwa":
            message.num_torques, message.joint_torque = n, [0.0] * n
        else:
            message.num_joint_torque, message.joint_torque = n, [0.0] * n
            message.control_mode_expected = int(PandaControlMode.kTorque)
        return message.encode()

    # --- Drake's systems -----------------------------------------------------------------

    def status_receiver(self, n: int):
        return IiwaStatusReceiver(n) if self.name == "iiwa" else PandaStatusReceiver(n)

    def command_sender(self, n: int):
        return (IiwaCommandSender(n, IiwaControlMode.kTorqueOnly) if self.name == "iiwa"
                else PandaCommandSender(n, PandaControlMode.kTorque))

    def command_receiver(self, n: int):
        return (IiwaCommandReceiver(n, IiwaControlMode.kTorqueOnly) if self.name == "iiwa"
                else PandaCommandReceiver(n, PandaControlMode.kTorque))

    def status_sender(self, n: int):
        return IiwaStatusSender(n) if self.name == "iiwa" else PandaStatusSender(n)

    @property
    def commands_carry_time(self) -> bool:
        """Whether a command says which status it answers: the iiwa's ``utime`` (Drake's
        ``IiwaCommandSender`` takes it from its ``time`` input); the Panda's sender stamps
        its own clock."""
        return self.name == "iiwa"


IIWA = Messages("iiwa", lcmt_iiwa_status, lcmt_iiwa_command, "velocity_estimated",
                "joint_position_measured")
PANDA = Messages("panda", lcmt_panda_status, lcmt_panda_command, "velocity_measured",
                 "joint_position")


def messages_of(name: str) -> Messages:
    return {"iiwa": IIWA, "panda": PANDA}[name]


class Inbox:
    """The newest datagram of one channel as it arrives (``DrakeLcm.Subscribe``), when it
    arrived (``time.perf_counter``) and how many came in all."""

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
        """The newest datagram not taken yet, or None."""
        if self.count == self.taken:
            return None
        self.taken = self.count
        return self.data


def drain(lcm, timeout_ms: int = 0) -> int:
    """Handles every datagram waiting on ``lcm`` (Drake's ``HandleSubscriptions`` handles
    one per call: a backlog would otherwise be worked off one per period, each late),
    waiting up to ``timeout_ms`` for the first; returns how many."""
    handled = lcm.HandleSubscriptions(timeout_ms)
    total = handled
    while handled > 0:
        handled = lcm.HandleSubscriptions(0)
        total += handled
    return total
