"""Figures of merit of a run, as section VI reports them."""

from __future__ import annotations

import numpy as np


def steady_state_mask(t: np.ndarray, start_s: float) -> np.ndarray:
    """Samples at or after ``start_s``; raises if there are none."""
    mask = t >= start_s - 1e-12
    if not np.any(mask):
        raise ValueError(f"no samples at or after the steady-state start {start_s} s "
                         f"(the run ends at {t[-1] if t.size else 0.0} s)")
    return mask


def within_limits(max_abs_torque, limits) -> bool:
    """Whether every joint's largest torque is within its limit (to rounding)."""
    return bool(np.all(np.asarray(max_abs_torque, dtype=float)
                       <= np.asarray(limits, dtype=float) + 1e-9))


def rms(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Root mean square along ``axis`` (uniform samples)."""
    return np.sqrt(np.mean(np.square(x), axis=axis))
