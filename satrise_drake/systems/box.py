"""Projection of a derivative onto a box: the rule every bounded integrator here uses."""

import numpy as np


def project_derivative(state: np.ndarray, derivative: np.ndarray, lower, upper) -> np.ndarray:
    """Zeroes each derivative component that points out of ``lower <= state <= upper``.

    At (or beyond) a face of the box only the inward component survives, so the state can
    leave the face again at once and never winds up past it.
    """
    if (state < upper).all() and (state > lower).all():
        return derivative  # strictly inside: nothing to project (the common case)
    outward = ((state >= upper) & (derivative > 0)) | ((state <= lower) & (derivative < 0))
    return np.where(outward, 0.0, derivative)
