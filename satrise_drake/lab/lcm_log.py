"""Reading an LCM log file (the format LCM's ``lcm-logger`` and Drake's ``DrakeLcm``
``file://PATH?mode=w`` write): its events in order, each with its channel, its time stamp
and its bytes.

The format (LCM's documentation, "Log file format"): events back to back, each a big-endian
header (the sync word ``0xEDA1DA01``, the event number as int64, the time stamp in
microseconds as int64, the channel's length and the data's length as int32) followed by the
channel's name and the data. Drake's Python bindings replay a log only as messages without
their time stamps, and the stamps are what a replay's timing is made of.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass

SYNC = 0xEDA1DA01
_HEADER = struct.Struct(">IqqII")
# The first event of every log ``drive --lcm-log`` writes: how a log is known as the
# package's own (an existing file is replaced only then).
MARKER_CHANNEL = "SATRISE_DRAKE_LOG"
MARKER = b"written by satrise-drake drive"


@dataclass(frozen=True)
class LogEvent:
    number: int
    # When the logging process wrote it [us] (its wall clock).
    timestamp_us: int
    channel: str
    data: bytes


def written_by_drive(path: str) -> bool:
    """Whether the file at ``path`` is an LCM log that ``drive`` wrote (its first event is
    the marker)."""
    try:
        with open(path, "rb") as f:
            header = f.read(_HEADER.size)
            if len(header) < _HEADER.size:
                return False
            sync, _, _, channel_length, data_length = _HEADER.unpack(header)
            return (sync == SYNC and channel_length == len(MARKER_CHANNEL)
                    and f.read(channel_length + data_length)
                    == MARKER_CHANNEL.encode() + MARKER)
    except OSError:
        return False


class CutLog(ValueError):
    """A log that ends inside an event (its writer was killed): ``at`` is the byte where
    that event starts; the events before it were read whole."""

    def __init__(self, message: str, at: int):
        super().__init__(message)
        self.at = at


def read_log(path: str) -> tuple[list[LogEvent], int | None]:
    """The whole events of the LCM log at ``path`` and, for a log cut inside an event, the
    byte where the cut event starts (else None).

    Raises:
        ValueError: one line: the file is not an LCM log.
        OSError: it cannot be read.
    """
    events = []
    try:
        events.extend(read_events(path))  # what came before a cut stays in the list
    except CutLog as cut:
        return events, cut.at
    return events, None


def read_events(path: str) -> Iterator[LogEvent]:
    """The events of the LCM log at ``path``, in order.

    Raises:
        ValueError: one line: the file is not an LCM log, or it ends inside an event (a
            log whose writer was killed: the events before are still read).
        OSError: it cannot be read.
    """
    with open(path, "rb") as f:
        offset = 0
        while True:
            header = f.read(_HEADER.size)
            if not header:
                return
            if len(header) < _HEADER.size:
                raise CutLog(f"{path}: the LCM log ends inside an event at byte {offset}",
                             offset)
            sync, number, stamp, channel_length, data_length = _HEADER.unpack(header)
            if sync != SYNC:
                raise ValueError(f"{path}: not an LCM log (no sync word at byte {offset})")
            body = f.read(channel_length + data_length)
            if len(body) < channel_length + data_length:
                raise CutLog(f"{path}: the LCM log ends inside an event at byte {offset}",
                             offset)
            offset += _HEADER.size + len(body)
            yield LogEvent(number, stamp, body[:channel_length].decode(errors="replace"),
                           body[channel_length:])
