"""Validation of per-joint parameter lists, shared by every parameter dataclass."""

import numpy as np


def per_joint_arrays(kind: str, params, names, n: int, *, sign: str = "any") -> dict:
    """``{name: float array}`` for the fields ``names`` of dataclass ``params``.

    Args:
        kind: what the fields are ("gain", "friction", ...), for the message.
        params: the dataclass instance.
        names: its fields to check, each a list with one entry per joint.
        n: the number of joints.
        sign: "positive", "nonnegative" or "any".

    Raises:
        ValueError: one line naming the first field that is not a list of n finite numbers
            of the required sign.
    """
    out = {}
    for name in names:
        value = getattr(params, name)
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{kind} '{name}' must be a list of numbers; got {value!r}") from None
        if array.ndim != 1 or array.size != n:
            raise ValueError(f"{kind} '{name}' must have {n} entries (one per joint); got {value!r}")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{kind} '{name}' must be finite; got {value!r}")
        if sign == "positive" and not np.all(array > 0):
            raise ValueError(f"{kind} '{name}' must be positive; got {value!r}")
        if sign == "nonnegative" and not np.all(array >= 0):
            raise ValueError(f"{kind} '{name}' must be >= 0; got {value!r}")
        out[name] = array
    return out


def positive_limits(name: str, value, n: int) -> np.ndarray:
    """``value`` as ``n`` finite positive numbers (torque limits and the like).

    Raises:
        ValueError: ``"{name} must hold {n} positive numbers; got ..."``.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = None
    if array is None or array.shape != (n,) or not np.all(np.isfinite(array)) \
            or np.any(array <= 0):
        raise ValueError(f"{name} must hold {n} positive numbers; got {value!r}")
    return array
