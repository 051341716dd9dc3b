"""Validation of per-joint parameter lists, shared by every parameter dataclass."""

import numbers

import numpy as np


def describe(value, limit: int = 60) -> str:
    """A short text of ``value`` for a message: its ``repr`` when short, else its type and
    size (a message never echoes a long list or a file)."""
    text = repr(value)
    if len(text) <= limit:
        return text
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} entries"
    if isinstance(value, dict):
        return f"a mapping of {len(value)} entries"
    if isinstance(value, str):
        return f"a string of {len(value)} characters"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    return f"a {type(value).__name__}"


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
    lengths = {name: np.size(getattr(params, name)) for name in names}
    if len(set(lengths.values())) > 1:
        # Name the field that disagrees with the others, not the first one checked.
        common = max(set(lengths.values()), key=list(lengths.values()).count)
        odd = [name for name in names if lengths[name] != common]
        if len(odd) < len(names) - len(odd) and n == common:
            pass  # the odd ones fail below, each named
        elif len(odd) < len(names) - len(odd):
            raise ValueError(f"{kind} '{odd[0]}' has {lengths[odd[0]]} entries, the other "
                             f"{kind}s {common}; give one per joint")
    out = {}
    for name in names:
        value = getattr(params, name)
        if not _numbers(value):
            raise ValueError(f"{kind} '{name}' must be a list of numbers; got {describe(value)}")
        array = np.asarray(value, dtype=float)
        if array.ndim != 1 or array.size != n:
            raise ValueError(f"{kind} '{name}' must have {n} entries (one per joint); got {describe(value)}")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{kind} '{name}' must be finite; got {describe(value)}")
        if sign == "positive" and not np.all(array > 0):
            raise ValueError(f"{kind} '{name}' must be positive; got {describe(value)}")
        if sign == "nonnegative" and not np.all(array >= 0):
            raise ValueError(f"{kind} '{name}' must be >= 0; got {describe(value)}")
        out[name] = array
    return out


def _numbers(value) -> bool:
    """A list of real numbers (no booleans, no strings)."""
    try:
        items = list(np.asarray(value, dtype=object).reshape(-1))
    except (TypeError, ValueError):
        return False
    return np.ndim(value) == 1 and all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                                       for v in items)


def check_num_joints(num_joints, what: str = "num_joints") -> int:
    """``num_joints`` if it is a whole number >= 1."""
    if isinstance(num_joints, bool) or not isinstance(num_joints, numbers.Integral) \
            or num_joints < 1:
        raise ValueError(f"{what} must be a whole number >= 1; got {num_joints!r}")
    return int(num_joints)


def positive_limits(name: str, value, n: int) -> np.ndarray:
    """``value`` as ``n`` finite positive numbers (torque limits and the like).

    Raises:
        ValueError: ``"{name} must hold {n} positive numbers; got ..."``.
    """
    array = np.asarray(value, dtype=float) if _numbers(value) else None
    if array is None or array.shape != (n,) or not np.all(np.isfinite(array)) \
            or np.any(array <= 0):
        raise ValueError(f"{name} must hold {n} positive numbers; got {describe(value)}")
    return array
