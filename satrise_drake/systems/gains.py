"""Gains of the saturated RISE law (11), (12) and its filters (6)-(8).

The paper writes every gain as a diagonal matrix; here each gain is a list with one
entry per joint, so the law works for any number of joints.
"""


import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from satrise_drake.systems.per_joint import describe, per_joint_arrays

GAIN_NAMES = ("alpha1", "alpha2", "alpha3", "gamma1", "gamma2", "beta")
# gamma1 sets the number of joints, so it is checked first.
_CHECK_ORDER = ("gamma1",) + tuple(name for name in GAIN_NAMES if name != "gamma1")


@dataclass
class SaturatedRiseGains:
    """Per-joint gains of the saturated RISE controller (paper, section VI).

    Each field holds one value per joint; every value must be finite and positive.
    The defaults are the paper's experimental gains for its two-link arm.
    """

    # Gain on Tanh(e1) in the filtered error e2, eq. (6).
    alpha1: list[float] = field(default_factory=lambda: [6.2, 6.0])
    # Gain on Tanh(e2) in r, eq. (7), and in the v dynamics, eq. (12).
    alpha2: list[float] = field(default_factory=lambda: [8.0, 11.0])
    # Gain on e2 in r, eq. (7), and in the v dynamics, eq. (12).
    alpha3: list[float] = field(default_factory=lambda: [45.0, 45.0])
    # The bound of the control: |u_i| <= gamma1_i, eq. (11); also in eq. (8).
    gamma1: list[float] = field(default_factory=lambda: [52.0, 13.0])
    # Gain on Tanh(e_f) in eq. (8) and on e2 in eq. (12).
    gamma2: list[float] = field(default_factory=lambda: [22.0, 19.0])
    # Gain of the sign term in eq. (12).
    beta: list[float] = field(default_factory=lambda: [3.8, 3.8])

    @classmethod
    def none(cls) -> "SaturatedRiseGains":
        """No gains given (every list empty): what a scenario's block holds until
        ``satrise-drake design`` proposes gains for its arm."""
        return cls(**{name: [] for name in GAIN_NAMES})

    @property
    def given(self) -> bool:
        """Whether any gain is given (``none()`` gives none)."""
        return any(np.size(getattr(self, name)) for name in GAIN_NAMES)

    @property
    def num_joints(self) -> int:
        """The number of joints, taken from ``gamma1``."""
        return int(np.size(self.gamma1))

    def validate(self, num_joints: int | None = None) -> "SaturatedRiseGains":
        """Checks every gain; returns self.

        Raises:
            ValueError: naming the first gain that is wrongly sized, non-finite or
                non-positive.
        """
        n = self.num_joints if num_joints is None else num_joints
        if n < 1:
            raise ValueError("gain 'gamma1' must have at least one entry (one per joint)")
        per_joint_arrays("gain", self, _CHECK_ORDER, n, sign="positive")
        return self

    def arrays(self) -> dict[str, np.ndarray]:
        """The validated gains as float arrays, keyed by name."""
        self.validate()
        return per_joint_arrays("gain", self, _CHECK_ORDER, self.num_joints, sign="positive")

    def replace(self, **changes) -> "SaturatedRiseGains":
        return dataclasses.replace(self, **changes)


@dataclass
class StateProjection:
    """How the filter states e_f (8) and v (12) are kept finite.

    Equations (8) and (12) read ``x' = cosh(x)^2 g``: written in ``s = tanh(x)`` they are
    ``s' = g``, so the literal ``x`` reaches infinity as soon as ``|s|`` reaches 1, which
    from the paper's initial condition happens within about 3 ms. Only ``Tanh(e_f)`` and
    ``Tanh(v)`` enter the law, (6) and (11), so the law is defined up to that point and
    beyond it once the states are projected.

    The projection clamps ``|e_f_i| <= e_f_bound`` and ``|v_i| <= v_bound`` and zeroes the
    component of the derivative that points out of the box there (so nothing winds up).
    ``coordinates`` chooses what the integrator carries:

    - ``"tanh"`` (default): the states are ``Tanh(e_f)`` and ``Tanh(v)``, whose derivatives
      are bounded; an infinite bound becomes the box ``[-1, 1]``. Non-stiff.
    - ``"raw"``: the states are ``e_f`` and ``v`` themselves, as written in the paper, with
      the ``Cosh^2`` factor (stiff near a large bound). With both bounds infinite this is
      the literal law, which diverges; use it only to show that it does.

    Both coordinates give the same projected dynamics for the same bounds. The authors'
    Simulink model clamped at ``e_f_bound = 2``, ``v_bound = 3``.
    """

    # "tanh" or "raw".
    coordinates: str = "tanh"
    # Bound on |e_f_i|; .inf means only |Tanh(e_f_i)| <= 1.
    e_f_bound: float = math.inf
    # Bound on |v_i|; .inf means only |u_i| <= gamma1_i.
    v_bound: float = math.inf

    def validate(self) -> "StateProjection":
        if self.coordinates not in ("tanh", "raw"):
            raise ValueError(
                f"projection 'coordinates' must be 'tanh' or 'raw'; got {describe(self.coordinates)}")
        for name in ("e_f_bound", "v_bound"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or math.isnan(value) or value <= 0:
                raise ValueError(f"projection '{name}' must be positive (or .inf); got {describe(value)}")
        return self

    @property
    def is_literal(self) -> bool:
        """True for the unprojected law of the paper (raw coordinates, no bounds)."""
        return self.coordinates == "raw" and math.isinf(self.e_f_bound) and math.isinf(self.v_bound)
