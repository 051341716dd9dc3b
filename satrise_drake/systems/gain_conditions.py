"""The sufficient gain conditions (24) of Theorem 1."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from satrise_drake.systems.gains import SaturatedRiseGains
from satrise_drake.systems.per_joint import describe


@dataclass(frozen=True)
class GainCondition:
    """One inequality of (24), evaluated per joint (``lhs > rhs``)."""

    name: str
    inequality: str
    lhs: tuple[float, ...]
    rhs: tuple[float, ...]

    @property
    def holds(self) -> tuple[bool, ...]:
        return tuple(bool(a > b) for a, b in zip(self.lhs, self.rhs))

    @property
    def all_hold(self) -> bool:
        return all(self.holds)


@dataclass(frozen=True)
class GainConditionReport:
    """The conditions of (24), and lambda of Theorem 1 when it could be formed."""

    conditions: tuple[GainCondition, ...]
    # lambda per joint (Theorem 1); None unless gamma_b was given.
    lam: tuple[float, ...] | None

    @property
    def all_hold(self) -> bool:
        return all(c.all_hold for c in self.conditions)

    def failed(self) -> list[str]:
        return [c.name for c in self.conditions if not c.all_hold]

    def to_text(self) -> str:
        lines = []
        for c in self.conditions:
            marks = ", ".join(
                f"joint {i + 1}: {a:.4g} > {b:.4g} {'holds' if h else 'FAILS'}"
                for i, (a, b, h) in enumerate(zip(c.lhs, c.rhs, c.holds)))
            lines.append(f"{c.name:8s} {c.inequality:34s} {marks}")
        return "\n".join(lines)


def check_gain_conditions(
    gains: SaturatedRiseGains,
    zeta,
    zeta_nd1,
    zeta_nd2,
    *,
    gamma_b=None,
    rho_w0=None,
) -> GainConditionReport:
    """Evaluates the sufficient gain conditions (24), condition by condition, per joint.

    The paper's gains are diagonal, so each joint is checked with its own entries.

    Args:
        gains: the controller gains.
        zeta: the free constant zeta of Young's inequality (28), scalar or per joint.
        zeta_nd1, zeta_nd2: bounds (18) on ``||N_d||`` and ``||N_d'||``.
        gamma_b: the split ``gamma1 = gamma_a + gamma_b`` of the proof (0 < gamma_b <
            gamma1); with ``rho_w0`` it enables the last condition of (24).
        rho_w0: ``rho(||w(0)||)`` of (16), (24); the bounding function is not known in
            closed form, so the caller supplies its value.

    Returns:
        A ``GainConditionReport``: ``alpha1 > 1/2``, ``alpha2 > 0``,
        ``alpha3 > 1/2 + gamma1^2 zeta^2 / 4``, ``gamma2 > 1/zeta^2``,
        ``beta gamma1 > zeta_Nd1 + zeta_Nd2 / alpha3`` and, when given,
        ``4 lambda gamma_b > rho^2(||w(0)||)``.
    """
    g = gains.arrays()
    n = gains.num_joints
    zeta = _per_joint("zeta", zeta, n)
    zeta_nd1 = _per_joint("zeta_nd1", zeta_nd1, n, allow_zero=True)
    zeta_nd2 = _per_joint("zeta_nd2", zeta_nd2, n, allow_zero=True)
    a1, a2, a3 = g["alpha1"], g["alpha2"], g["alpha3"]
    g1, g2, beta = g["gamma1"], g["gamma2"], g["beta"]

    def cond(name, text, lhs, rhs):
        return GainCondition(name, text, tuple(map(float, np.broadcast_to(lhs, (n,)))),
                             tuple(map(float, np.broadcast_to(rhs, (n,)))))

    conditions = [
        cond("alpha1", "alpha1 > 1/2", a1, 0.5),
        cond("alpha2", "alpha2 > 0", a2, 0.0),
        cond("alpha3", "alpha3 > 1/2 + gamma1^2 zeta^2/4", a3, 0.5 + g1 ** 2 * zeta ** 2 / 4),
        cond("gamma2", "gamma2 > 1/zeta^2", g2, 1.0 / zeta ** 2),
        cond("beta", "beta gamma1 > zeta_Nd1 + zeta_Nd2/alpha3", beta * g1,
             zeta_nd1 + zeta_nd2 / a3),
    ]
    lam = None
    if gamma_b is not None:
        gamma_b = _per_joint("gamma_b", gamma_b, n)
        if np.any(gamma_b >= g1):
            raise ValueError("gamma_b must be smaller than gamma1 (gamma1 = gamma_a + gamma_b)")
        gamma_a = g1 - gamma_b
        lam_arr = np.min(np.vstack([
            a1 - 0.5, 2 * a2 + a3, a3 - 0.5 - g1 ** 2 * zeta ** 2 / 4, g2 - 1 / zeta ** 2,
            gamma_a]), axis=0)
        lam = tuple(map(float, lam_arr))
        if rho_w0 is not None:
            rho = _per_joint("rho_w0", rho_w0, n)
            conditions.append(cond("rho", "4 lambda gamma_b > rho^2(||w(0)||)",
                                   4 * lam_arr * gamma_b, rho ** 2))
    elif rho_w0 is not None:
        raise ValueError("rho_w0 needs gamma_b: the last condition of (24) is 4 lambda gamma_b > rho^2")
    return GainConditionReport(tuple(conditions), lam)


def _per_joint(name, value, n, allow_zero=False) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy() \
        if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if array.shape != (n,):
        raise ValueError(f"{name} must be a number or {n} numbers; got {describe(value)}")
    if not np.all(np.isfinite(array)) or np.any(array < 0) or (not allow_zero and np.any(array == 0)):
        raise ValueError(f"{name} must be finite and {'>= 0' if allow_zero else 'positive'}; "
                         f"got {describe(value)}")
    return array


def linearized_error_poles(gains: SaturatedRiseGains) -> list[np.ndarray]:
    """Closed-loop poles of each joint's error dynamics, the law linearised at e = 0.

    With ``tau = M u`` the joint sees ``e1'' = -u + (disturbance)``. Near ``e1 = e2 = 0``,
    ``v = 0`` and without the sign term, (6), (8), (11), (12) become, per joint, with
    ``k = alpha2 + alpha3 + gamma2 - alpha1``::

        e2 = e1' + alpha1 e1 + s_f,   s_f' = -gamma1 e2 + e1 - gamma2 s_f,
        s_v' = k e2,                   u = gamma1 s_v

    a linear system in ``(e1, e1', s_f, s_v)``; its eigenvalues measure how fast the loop is
    (how much bandwidth the hardware had to tolerate). Returns one array per joint.
    """
    g = gains.arrays()
    poles = []
    for a1, a2, a3, g1, g2 in zip(g["alpha1"], g["alpha2"], g["alpha3"], g["gamma1"], g["gamma2"]):
        k = a2 + a3 + g2 - a1
        a = np.array([
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, -g1],
            [1.0 - g1 * a1, -g1, -g1 - g2, 0.0],
            [k * a1, k, k, 0.0],
        ])
        poles.append(np.linalg.eigvals(a))
    return poles
