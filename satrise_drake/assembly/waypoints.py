"""Reading a waypoint trajectory from a file: times and joint positions.

Two forms, by the file's ending:

- CSV (``.csv``): one row per waypoint, the time [s] first, then one position per joint
  [deg]; ``#`` starts a comment, and a first row of names (``t, joint1, ...``) is skipped.
- YAML (``.yaml``, ``.yml``): ``times_s: [...]`` and ``positions_deg: [[...], ...]``, one row
  of positions per time.

The positions are offsets from the trajectory's home (zero unless set), so a file of joint
angles is used as written.
"""

from __future__ import annotations

import csv
import functools
import os

import numpy as np

from satrise_drake.assembly.limits import LIMITS
from satrise_drake.assembly.yaml_files import describe, read_yaml_file


def read_waypoints(path: str) -> tuple[list[float], list[list[float]]]:
    """``(times_s, positions_deg)`` of the waypoint file ``path`` (see the module docstring),
    remembered per file version.

    Raises:
        ValueError: one line naming the file and what is wrong in it (row and column).
    """
    if not isinstance(path, str) or not os.path.isfile(path):
        raise ValueError(f"waypoints file not found: {describe(path)}")
    status = os.stat(path)
    if status.st_size > LIMITS.file_bytes:
        raise ValueError(f"waypoints file {path!r} is {status.st_size:,} bytes, above the limit "
                         f"of {LIMITS.file_bytes:,}")
    times, positions = _read(os.path.abspath(path), status.st_mtime_ns, status.st_size)
    return list(times), [list(row) for row in positions]


@functools.lru_cache(maxsize=16)
def _read(path: str, modified_ns: int, size: int) -> tuple[tuple, tuple]:
    ending = os.path.splitext(path)[1].lower()
    if ending == ".csv":
        rows = _csv_rows(path)
    elif ending in (".yaml", ".yml"):
        rows = _yaml_rows(path)
    else:
        raise ValueError(f"waypoints file {path!r} must be .csv or .yaml; got "
                         f"{ending or 'no ending'}")
    if len(rows) < 2:
        raise ValueError(f"waypoints file {path!r} must hold at least 2 waypoints; got "
                         f"{len(rows)}")
    widths = {len(row) for row in rows}
    if len(widths) != 1 or widths.pop() < 2:
        raise ValueError(f"waypoints file {path!r}: every waypoint needs a time and the same "
                         "number of joint positions")
    array = np.asarray(rows, dtype=float)
    return tuple(array[:, 0].tolist()), tuple(tuple(row) for row in array[:, 1:].tolist())


def _csv_rows(path: str) -> list[list[float]]:
    rows = []
    with open(path, newline="", encoding="utf-8") as handle:
        lines = (line for line in handle if line.strip() and not line.lstrip().startswith("#"))
        for number, row in enumerate(csv.reader(lines), start=1):
            try:
                values = [float(cell) for cell in row]
            except ValueError:
                if number == 1 and not rows:
                    continue  # a row of column names
                raise ValueError(f"waypoints file {path!r}: row {number} is not all numbers: "
                                 f"{describe(row)}") from None
            rows.append(values)
    return rows


def _yaml_rows(path: str) -> list[list[float]]:
    raw = read_yaml_file(path, "waypoints")
    if not isinstance(raw, dict) or set(raw) != {"times_s", "positions_deg"}:
        raise ValueError(f"waypoints file {path!r} must map exactly 'times_s' and "
                         "'positions_deg'")
    times, positions = raw["times_s"], raw["positions_deg"]
    if not (isinstance(times, list) and isinstance(positions, list)
            and len(times) == len(positions)):
        raise ValueError(f"waypoints file {path!r}: 'times_s' and 'positions_deg' must be lists "
                         "of the same length (one row of positions per time)")
    rows = []
    for k, (time, row) in enumerate(zip(times, positions)):
        if not isinstance(row, list) or not all(_number(v) for v in [time, *row]):
            raise ValueError(f"waypoints file {path!r}: waypoint {k} must be a time and a list "
                             "of numbers")
        rows.append([float(time), *map(float, row)])
    return rows


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
