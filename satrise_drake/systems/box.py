"""Projection of a derivative onto a box: the rule every bounded integrator here uses."""


def project_derivative(state: list, derivative: list, lower: list, upper: list) -> list:
    """Zeroes each derivative component that points out of ``lower <= state <= upper``.

    At (or beyond) a face of the box only the inward component survives, so the state can
    leave the face again at once and never winds up past it. Lists of floats (the laws' hot
    paths work on floats, not arrays).
    """
    return [0.0 if (x >= high and d > 0.0) or (x <= low and d < 0.0) else d
            for x, d, low, high in zip(state, derivative, lower, upper)]
