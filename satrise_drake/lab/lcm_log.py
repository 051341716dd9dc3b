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


@dataclass(frozen=True)
class LogEvent:
    number: int
    # When the logging process wrote it [us] (its wall clock).
    timestamp_us: int
    channel: str
    data: bytes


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
                raise ValueError(f"{path}: the LCM log ends inside an event at byte {offset}")
            sync, number, stamp, channel_length, data_length = _HEADER.unpack(header)
            if sync != SYNC:
                raise ValueError(f"{path}: not an LCM log (no sync word at byte {offset})")
            body = f.read(channel_length + data_length)
            if len(body) < channel_length + data_length:
                raise ValueError(f"{path}: the LCM log ends inside an event at byte {offset}")
            offset += _HEADER.size + len(body)
            yield LogEvent(number, stamp, body[:channel_length].decode(errors="replace"),
                           body[channel_length:])
