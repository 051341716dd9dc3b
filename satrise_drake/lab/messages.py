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

import ipaddress
import struct
import time
from dataclasses import dataclass
from urllib.parse import parse_qs, urlsplit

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


# LCM's longest channel name (lcm.h: LCM_MAX_CHANNEL_NAME_LENGTH).
MAX_CHANNEL_LENGTH = 63
# The query options of an udpm:// URL LCM reads (lcm_udpm.c).
_UDPM_OPTIONS = {"ttl", "recv_buf_size"}


def check_lcm_url(url: str) -> str:
    """``url`` if it is one the lab can use: ``memq://``, or ``udpm://GROUP:PORT`` with a
    multicast IPv4 group (224.0.0.0 to 239.255.255.255), a port from 1 to 65535 and only
    LCM's options (``ttl`` 0 to 255, ``recv_buf_size`` a positive whole number).

    Raises:
        ValueError: one line naming what is wrong (Drake's LCM would accept some of these and
            listen where no robot talks).
    """
    if url == "memq://":
        return url
    try:
        parts = urlsplit(url)
        host, port = parts.hostname, parts.port
    except ValueError as error:
        raise ValueError(f"the LCM URL {url!r} is not a URL: {error}") from None
    if parts.scheme != "udpm":
        raise ValueError(f"the LCM URL {url!r} must be udpm://GROUP:PORT?ttl=0 or memq://")
    try:
        group = ipaddress.IPv4Address(host or "")
    except ValueError:
        raise ValueError(f"the LCM URL {url!r} must name a multicast IPv4 group (such as "
                         f"239.241.129.92); got {host!r}") from None
    if not group.is_multicast:
        raise ValueError(f"the LCM URL {url!r} names {group}, not a multicast group "
                         f"(224.0.0.0 to 239.255.255.255)")
    if port is None or not 1 <= port <= 65535:
        raise ValueError(f"the LCM URL {url!r} needs a port from 1 to 65535")
    options = parse_qs(parts.query, keep_blank_values=True)
    for name, values in options.items():
        if name not in _UDPM_OPTIONS:
            raise ValueError(f"the LCM URL {url!r} has the option {name!r}; LCM reads only "
                             f"{', '.join(sorted(_UDPM_OPTIONS))}")
        value = values[-1]
        limit = 255 if name == "ttl" else 1 << 30
        if not (value.isdigit() and (0 if name == "ttl" else 1) <= int(value) <= limit):
            raise ValueError(f"the LCM URL {url!r}: {name} must be a whole number from "
                             f"{0 if name == 'ttl' else 1} to {limit}; got {value!r}")
    return url


def check_channel(name: str, what: str) -> str:
    """``name`` if LCM can use it as a channel (1 to 63 printable characters).

    Raises:
        ValueError: one line naming ``what`` (the status or command channel).
    """
    if not name or len(name) > MAX_CHANNEL_LENGTH or not name.isprintable():
        raise ValueError(f"the {what} channel must be 1 to {MAX_CHANNEL_LENGTH} printable "
                         f"characters; got {name[:80]!r}" + ("..." if len(name) > 80 else ""))
    return name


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
    """Drake's Python message of ``kind`` in ``data``, all of it (Drake's C++ serializer
    refuses bytes after the message, so they are refused here).

    Raises:
        Refused: the bytes are not one such message.
    """
    try:
        message = kind.decode(data)
        size = len(message.encode())
    except (ValueError, struct.error, OverflowError, MemoryError):
        raise Refused(f"not an {kind.__name__} ({len(data)} bytes)") from None
    if size != len(data):
        raise Refused(f"an {kind.__name__} with {len(data) - size} bytes after it")
    return message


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


class CheckedInbox:
    """The newest datagram of one channel that passes the gate (``check(data)`` returns the
    message or raises ``Refused``), as it arrives: a datagram that does not pass is counted
    and never hides the good one before it. Also when it arrived (``time.perf_counter``),
    how many passed, how many were refused, and the first refusal (with the message that
    passed before it, None if none had)."""

    def __init__(self, lcm, channel: str, check):
        self.data: bytes | None = None
        self.message = None
        self.arrived = 0.0
        self.count = self.taken = self.refused = 0
        self.first_refusal: tuple | None = None
        self.last_refusal: Refused | None = None
        self._check = check
        lcm.Subscribe(channel, self._on_message)

    def _on_message(self, data) -> None:
        data = bytes(data)
        try:
            message = self._check(data)
        except Refused as refusal:
            self.refused += 1
            self.last_refusal = refusal
            if self.first_refusal is None:
                self.first_refusal = (self.message, refusal)
            return
        self.data, self.message, self.arrived = data, message, time.perf_counter()
        self.count += 1

    def take(self):
        """The newest message that passed and was not taken yet, or None."""
        if self.count == self.taken:
            return None
        self.taken = self.count
        return self.message


def drain(lcm, timeout_ms: int = 0) -> int:
    """Handles every datagram waiting on ``lcm``, waiting up to ``timeout_ms`` for the first;
    returns how many. Drake's ``DrakeLcm.HandleSubscriptions`` pumps LCM until it is empty
    (``drake_lcm.cc``); an LCM interface that handles one datagram per call (LCM's own
    Python ``handle_timeout``, a test's stub) is pumped here the same way, so a backlog is
    never worked off one datagram per period, each late."""
    handled = lcm.HandleSubscriptions(timeout_ms)
    total = handled
    while handled > 0:
        handled = lcm.HandleSubscriptions(0)
        total += handled
    return total
