"""Saturated RISE gains for one joint from its acceleration bound ``gamma1`` and a phase
margin (or a bandwidth), by the law's loop linearised at ``e = 0``.

Near ``e1 = e2 = 0``, ``v = 0`` and without the sign term, eqs. (6), (8), (11), (12) with
``tau = M u`` make each joint's loop, broken at ``u`` (``e1'' = -u``; the states of
``linearized_error_poles``), the return ratio::

    L(s) = gamma1 k ((s + alpha1)(s + gamma2) + 1) / (s^3 (s + gamma1 + gamma2)),
    k = alpha2 + alpha3 + gamma2 - alpha1.

A joint whose arm keeps a viscous term the law's model lacks (the description's joint
damping, the friction's viscous part: ``d`` on the joint's inertia, ``e1'' = -u - a e1'``,
``a = d (M^-1)_ii``) has ``L(s) s / (s + a)``: below ``a`` one integrator fewer, its gain
``w / a`` of the undamped loop's. ``damping_rad_s`` is that ``a`` (0: none).

A triple integrator with two zeros and a pole: its phase at a crossover ``w`` is ``-270 deg +
atan(w / alpha1) + atan(w / gamma2) - atan(w / (gamma1 + gamma2))`` (nearly, plus ``atan(a /
w)`` with damping), so the phase margin comes from the lead of the pair ``gamma2``,
``gamma1 + gamma2``, largest at ``w = sqrt(gamma2 (gamma1 + gamma2))`` without damping, less
the lag of the zero at ``alpha1``. ``gamma1`` is set by the torque budget
(``assembly.torque_budget``), so the ratio ``r = gamma2 / gamma1`` trades bandwidth (``w =
gamma1 sqrt(r (1 + r))``) for phase margin: ``design_joint`` takes the crossover where the
phase peaks (in closed form without damping, on a grid refined by golden section with it),
``alpha1 = w / ALPHA1_RATIO``, ``k`` for ``|L(j w)| = 1``, and ``r`` for the phase margin
asked (less the phase a delay costs, ``w * delay``), or from the bandwidth asked.

``k`` fixes only ``alpha2 + alpha3``. The split meets the sufficient conditions (24) where
it can: ``alpha3 > 1/2 + gamma1^2 zeta^2 / 4`` and ``gamma2 > 1 / zeta^2`` have a ``zeta`` in
common when ``alpha3 > 1/2 + gamma1^2 / (4 gamma2)``; ``alpha2`` takes ``ALPHA2_SHARE`` of
the sum (the paper's gains have 15 %) unless ``alpha3`` needs more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# The crossover over alpha1: the zero at alpha1 then costs atan(1 / 8) = 7 deg of phase.
ALPHA1_RATIO = 8.0
# alpha1 > 1/2 (24), with room.
ALPHA1_MIN = 0.75
# alpha2's share of alpha2 + alpha3.
ALPHA2_SHARE = 0.15
# The condition on alpha3 (24) is met with this factor over its least value, where it can.
ALPHA3_FACTOR = 1.2
# The ratios r = gamma2 / gamma1 searched.
RATIOS = np.geomspace(0.02, 20.0, 400)
# A damped loop's phase peak is searched over this many crossovers per decade, then refined.
PEAK_GRID_PER_DECADE = 40


@dataclass(frozen=True)
class JointDesign:
    """The linear loop gains of one joint and what they give."""

    alpha1: float
    alpha2: float
    alpha3: float
    gamma1: float
    gamma2: float
    crossover_rad_s: float
    # The phase margin of L at the crossover, less the delay's phase [deg] (at most 0: no
    # loop of this gamma1 has a positive margin).
    phase_margin_deg: float
    # zeta of (28) meeting alpha3's and gamma2's conditions of (24), or None where no zeta
    # does (alpha3 <= 1/2 + gamma1^2 / (4 gamma2)).
    zeta: float | None
    # The viscous pole a of the joint's loop [1/s] (0: none).
    damping_rad_s: float = 0.0


def return_ratio(s, alpha1, alpha2, alpha3, gamma1, gamma2, damping_rad_s: float = 0.0):
    """``L(s)`` of the module docstring (complex ``s``, array or scalar), with the viscous
    pole ``damping_rad_s`` where given."""
    k = alpha2 + alpha3 + gamma2 - alpha1
    return gamma1 * k * _shape(s, alpha1, gamma1, gamma2, damping_rad_s)


def _shape(s, alpha1, gamma1, gamma2, damping):
    shape = ((s + alpha1) * (s + gamma2) + 1.0) / (s ** 3 * (s + gamma1 + gamma2))
    return shape * s / (s + damping) if damping > 0 else shape


def _alpha1(w):
    return np.maximum(w / ALPHA1_RATIO, ALPHA1_MIN)


def _margin(shape, w, delay_s):
    """180 deg + angle of ``shape`` less the delay's phase, in (-180, 180] [deg]."""
    margin = 180.0 + np.degrees(np.angle(shape)) - np.degrees(w * delay_s)
    return np.where(margin > 180.0, margin - 360.0, margin)


def _loop(gamma1: float, r: float, w: float, delay_s: float, damping: float = 0.0) -> tuple:
    """``(gamma2, alpha1, k, phase margin)`` of the loop with ``gamma2 = r gamma1`` crossing
    over at ``w``."""
    gamma2 = r * gamma1
    alpha1 = float(_alpha1(w))
    shape = _shape(1j * w, alpha1, gamma1, gamma2, damping)
    k = 1.0 / (gamma1 * abs(shape))
    return gamma2, alpha1, k, float(_margin(shape, w, delay_s))


def _least_k(gamma1: float, gamma2: float, alpha1: float) -> float:
    """The smallest ``k`` whose split meets (24) with room: ``alpha3 = ALPHA3_FACTOR (1/2 +
    gamma1^2 / (4 gamma2))`` and ``alpha2`` its share."""
    alpha3 = ALPHA3_FACTOR * (0.5 + gamma1 ** 2 / (4.0 * gamma2))
    return alpha3 / (1.0 - ALPHA2_SHARE) + gamma2 - alpha1


def _phase_peak(gamma1: float, r: float, delay_s: float, damping: float) -> float:
    """The crossover where the loop with ``r`` has its largest phase margin: without damping
    the lead peak of ``gamma2, gamma1 + gamma2`` in closed form (a delay's phase is then
    subtracted there), with it on a grid refined by golden section."""
    peak = gamma1 * math.sqrt(r * (1.0 + r))
    if damping <= 0:
        return peak
    gamma2 = r * gamma1
    low, high = math.log10(peak) - 3.0, math.log10(peak) + 2.0
    grid = np.logspace(low, high, int(PEAK_GRID_PER_DECADE * (high - low)) + 1)
    margins = _margin(_shape(1j * grid, _alpha1(grid), gamma1, gamma2, damping), grid, delay_s)
    best = int(np.argmax(margins))
    a, b = math.log(grid[max(best - 1, 0)]), math.log(grid[min(best + 1, grid.size - 1)])

    def margin_at(log_w):
        w = math.exp(log_w)
        return float(_margin(_shape(1j * w, float(_alpha1(w)), gamma1, gamma2, damping), w,
                             delay_s))

    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(40):
        c, d = b - ratio * (b - a), a + ratio * (b - a)
        if margin_at(c) >= margin_at(d):
            b = d
        else:
            a = c
    return math.exp(0.5 * (a + b))


def _crossover(gamma1: float, r: float, delay_s: float, conditions: bool,
               damping: float = 0.0) -> float:
    """The crossover of the loop with ``r``: where its phase margin peaks, or (``conditions``)
    higher, where ``k`` first meets (24) (``k`` grows with the crossover)."""
    w = _phase_peak(gamma1, r, delay_s, damping)
    if not conditions:
        return w
    gamma2, alpha1, k, _ = _loop(gamma1, r, w, delay_s, damping)
    if k >= _least_k(gamma1, gamma2, alpha1):
        return w
    low, high = w, w
    while True:
        high *= 2.0
        gamma2, alpha1, k, _ = _loop(gamma1, r, high, delay_s, damping)
        if k >= _least_k(gamma1, gamma2, alpha1) or high > 1e6:
            break
    for _ in range(60):
        middle = math.sqrt(low * high)
        gamma2, alpha1, k, _ = _loop(gamma1, r, middle, delay_s, damping)
        if k >= _least_k(gamma1, gamma2, alpha1):
            high = middle
        else:
            low = middle
    return high


def _ratio_for(w_over_gamma1: float) -> float:
    """``r`` with ``sqrt(r (1 + r)) = w / gamma1``."""
    return (-1.0 + math.sqrt(1.0 + 4.0 * w_over_gamma1 ** 2)) / 2.0


def _at_crossover(gamma1: float, w: float, delay_s: float, conditions: bool,
                  damping: float = 0.0) -> float:
    """The ratio ``r`` of the loop crossing at ``w``: of the largest phase margin among those
    that meet (24)'s conditions on alpha3 and gamma2 (``conditions``), else of the largest
    phase margin (without damping: where the lead of ``gamma2, gamma1 + gamma2`` peaks at
    ``w``)."""
    candidates = []
    for r in RATIOS:
        gamma2, alpha1, k, margin = _loop(gamma1, r, w, delay_s, damping)
        if not conditions or k >= _least_k(gamma1, gamma2, alpha1):
            candidates.append((margin, r))
    if conditions and candidates:
        return max(candidates)[1]
    if damping <= 0:
        return _ratio_for(w / gamma1)
    return max(candidates or [(_loop(gamma1, r, w, delay_s, damping)[3], r)
                              for r in RATIOS])[1]


def design_joint(gamma1: float, *, phase_margin_deg: float = 25.0,
                 bandwidth_rad_s: float | None = None, delay_s: float = 0.0,
                 conditions: bool = True, max_crossover_rad_s: float = math.inf,
                 damping_rad_s: float = 0.0, min_gamma1: float = 0.0) -> JointDesign:
    """The gains of one joint (see the module docstring): for ``phase_margin_deg``, the
    widest loop that has it and (``conditions``) meets (24)'s conditions on alpha3 and
    gamma2, or, where none does, the loop of the largest phase margin that meets them; its
    crossover at most ``max_crossover_rad_s`` (with ``conditions``, by a smaller ``gamma1``,
    the one returned, but not below ``min_gamma1``: there the loop crosses at the cap with
    the best margin it has); for ``bandwidth_rad_s``, the loop crossing over there (its
    phase margin is then what it is). ``damping_rad_s``: the joint's viscous pole ``a``.

    A ``gamma1`` too small for any loop with ``alpha1 >= ALPHA1_MIN`` to have a positive
    margin gives the loop of the largest margin; its ``phase_margin_deg`` (at most 0) says so.

    Raises:
        ValueError: one line, if an input is not a positive number, or the loop crossing
            over where asked leaves no positive alpha2 and alpha3.
    """
    if not (math.isfinite(gamma1) and gamma1 > 0):
        raise ValueError(f"gamma1 must be positive; got {gamma1}")
    if not (math.isfinite(delay_s) and delay_s >= 0):
        raise ValueError(f"the delay must be >= 0 s; got {delay_s}")
    if not max_crossover_rad_s > 0:
        raise ValueError(f"the largest crossover must be positive; got {max_crossover_rad_s}")
    if not (math.isfinite(damping_rad_s) and damping_rad_s >= 0):
        raise ValueError(f"the damping pole must be >= 0 1/s; got {damping_rad_s}")
    damping = float(damping_rad_s)
    if bandwidth_rad_s is not None:
        if not (math.isfinite(bandwidth_rad_s) and bandwidth_rad_s > 0):
            raise ValueError(f"the bandwidth must be positive; got {bandwidth_rad_s}")
        w = bandwidth_rad_s
        r = _at_crossover(gamma1, w, delay_s, conditions, damping)
    else:
        if not (0 < phase_margin_deg < 80):
            raise ValueError(f"the phase margin must be within (0, 80) deg; got "
                             f"{phase_margin_deg}")
        candidates = []
        for r in RATIOS:
            w = _crossover(gamma1, r, delay_s, conditions, damping)
            candidates.append((r, w, _loop(gamma1, r, w, delay_s, damping)[3]))
        meeting = [c for c in candidates if c[2] >= phase_margin_deg]
        r, w, _ = (max(meeting, key=lambda c: c[1]) if meeting
                   else max(candidates, key=lambda c: c[2]))
        if w > max_crossover_rad_s:
            smaller = gamma1 * max_crossover_rad_s / w * 0.999
            if conditions and smaller >= min_gamma1:
                # A loop this fast meets (24) only with a gamma1 in proportion: the same
                # design for a smaller gamma1 (the crossover scales with it).
                return design_joint(smaller, phase_margin_deg=phase_margin_deg,
                                    delay_s=delay_s, conditions=True,
                                    max_crossover_rad_s=max_crossover_rad_s,
                                    damping_rad_s=damping, min_gamma1=min_gamma1)
            w = max_crossover_rad_s
            r = _at_crossover(gamma1, w, delay_s, conditions, damping)
    gamma2, alpha1, k, margin = _loop(gamma1, r, w, delay_s, damping)
    total = k - gamma2 + alpha1  # alpha2 + alpha3
    least = 0.5 + gamma1 ** 2 / (4.0 * gamma2)  # alpha3 above this: some zeta fits (24)
    alpha2 = ALPHA2_SHARE * total
    alpha3 = total - alpha2
    if alpha3 < ALPHA3_FACTOR * least < total:
        alpha3 = ALPHA3_FACTOR * least
        alpha2 = total - alpha3
    if alpha2 <= 0 or alpha3 <= 0:
        raise ValueError(f"gamma1 = {gamma1:.4g}: a loop crossing over as low as {w:.4g} rad/s "
                         "needs alpha2 + alpha3 below zero (even the least gains cross over "
                         "above it); ask for a larger bandwidth")
    zeta = None
    if alpha3 > least:
        # zeta^2 between 1/gamma2 and 4 (alpha3 - 1/2) / gamma1^2: their geometric mean.
        zeta = math.sqrt(math.sqrt(4.0 * (alpha3 - 0.5) / gamma1 ** 2 / gamma2))
    return JointDesign(alpha1=float(alpha1), alpha2=float(alpha2), alpha3=float(alpha3),
                       gamma1=float(gamma1), gamma2=float(gamma2), crossover_rad_s=float(w),
                       phase_margin_deg=float(margin), zeta=zeta, damping_rad_s=damping)
