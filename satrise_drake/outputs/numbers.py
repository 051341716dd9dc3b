"""Numbers as a reader of a real arm's results needs them: the digits that carry the value.

A steady-state error of 2.85e-4 deg printed as ``0.000`` (fixed decimals) hides the result,
and a ranking that rests on digits not shown cannot be checked. ``significant`` keeps three
significant figures at any magnitude; ``none_or`` gives a table's word for a value that is
not a number (no crossover: ``none``).
"""

from __future__ import annotations

import math

# Significant figures of a table cell or a figure's title.
DIGITS = 3


def significant(value, digits: int = DIGITS) -> str:
    """``value`` to ``digits`` significant figures (``format(value, '.3g')``): 0.000285,
    2.85e-05, 12.3, 1.23e+04; ``-`` for None or NaN, ``inf`` for an infinity."""
    if value is None:
        return "-"
    value = float(value)
    if math.isnan(value):
        return "-"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return format(value, f".{digits}g")


def none_or(value, word: str = "none", digits: int = DIGITS) -> str:
    """``significant(value)``, or ``word`` where ``value`` is infinite, NaN or None (a margin
    of a loop that never crosses over: there is none to report)."""
    if value is None or not math.isfinite(float(value)):
        return word
    return significant(value, digits)


def tick_formatter():
    """A matplotlib formatter of ticks to ``DIGITS`` significant figures, without the offset
    that turns 1.832e-4 into "1.83299x10^-4" above the axis."""
    from matplotlib.ticker import FuncFormatter

    return FuncFormatter(lambda value, _: significant(value, DIGITS + 1))


def joint_labels(names, n: int) -> list[str]:
    """The joints' names for tables and figures (a run's ``summary.joint_names``), or
    ``joint 1`` ... where a record has none."""
    names = list(names or [])
    return names if len(names) == n and all(names) else [f"joint {i + 1}" for i in range(n)]
