"""Joint friction of section VI (the model of Makkar et al., IEEE TAC 2007)."""


from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from satrise_drake.systems.per_joint import per_joint_arrays

FRICTION_FIELDS = (
    "stribeck_nm", "stribeck_fast_s_per_rad", "stribeck_slow_s_per_rad",
    "coulomb_nm", "coulomb_sharpness_s_per_rad", "viscous_nm_s_per_rad",
)


@dataclass
class FrictionParams:
    """Per-joint coefficients of ``F(q') = g1 (tanh(g2 q') - tanh(g3 q')) + g4 tanh(g5 q') + g6 q'``.

    Section VI of the paper names the model and never publishes its values; every field
    holds one value per joint, all finite and non-negative, with ``g2 >= g3``.
    """

    # g1: height of the Stribeck bump [N m].
    stribeck_nm: list[float] = field(default_factory=lambda: [0.0, 0.0])
    # g2: the fast rate of the Stribeck term [s/rad].
    stribeck_fast_s_per_rad: list[float] = field(default_factory=lambda: [20.0, 20.0])
    # g3: the slow rate of the Stribeck term [s/rad], g3 <= g2.
    stribeck_slow_s_per_rad: list[float] = field(default_factory=lambda: [5.0, 5.0])
    # g4: Coulomb friction level [N m].
    coulomb_nm: list[float] = field(default_factory=lambda: [0.0, 0.0])
    # g5: sharpness of the Coulomb tanh [s/rad].
    coulomb_sharpness_s_per_rad: list[float] = field(default_factory=lambda: [20.0, 20.0])
    # g6: viscous friction [N m s/rad].
    viscous_nm_s_per_rad: list[float] = field(default_factory=lambda: [0.0, 0.0])

    @property
    def num_joints(self) -> int:
        return int(np.size(self.coulomb_nm))

    def arrays(self, num_joints: int | None = None) -> dict[str, np.ndarray]:
        """The validated coefficients as arrays.

        Raises:
            ValueError: naming the first field that is wrongly sized, negative or
                non-finite, or when g2 < g3.
        """
        n = self.num_joints if num_joints is None else num_joints
        out = per_joint_arrays("friction", self, FRICTION_FIELDS, n, sign="nonnegative")
        if np.any(out["stribeck_fast_s_per_rad"] < out["stribeck_slow_s_per_rad"]):
            raise ValueError("friction 'stribeck_fast_s_per_rad' must be >= "
                             "'stribeck_slow_s_per_rad' (g2 >= g3)")
        return out

    def scaled(self, scale) -> "FrictionParams":
        """The same shape with the force levels g1, g4, g6 of joint i multiplied by scale[i]."""
        scale = np.broadcast_to(np.asarray(scale, dtype=float), (self.num_joints,))
        a = self.arrays()
        return FrictionParams(
            stribeck_nm=list(a["stribeck_nm"] * scale),
            stribeck_fast_s_per_rad=list(a["stribeck_fast_s_per_rad"]),
            stribeck_slow_s_per_rad=list(a["stribeck_slow_s_per_rad"]),
            coulomb_nm=list(a["coulomb_nm"] * scale),
            coulomb_sharpness_s_per_rad=list(a["coulomb_sharpness_s_per_rad"]),
            viscous_nm_s_per_rad=list(a["viscous_nm_s_per_rad"] * scale),
        )


def friction_torque(params: dict[str, np.ndarray], velocity: np.ndarray) -> np.ndarray:
    """F(q') of section VI, per joint (a torque opposing the motion for g2 >= g3)."""
    return _friction(*(params[name] for name in FRICTION_FIELDS), velocity)


def _friction(g1, g2, g3, g4, g5, g6, v):
    """``g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v``, coefficients in
    ``FRICTION_FIELDS`` order."""
    return g1 * (np.tanh(g2 * v) - np.tanh(g3 * v)) + g4 * np.tanh(g5 * v) + g6 * v


class JointFriction(LeafSystem):
    """Friction of section VI as a generalized force, ``-F(q')``, for the plant.

    .. pydrake_system::

        name: JointFriction
        input_ports:
        - state
        output_ports:
        - generalized_force

    ``state`` is the plant state ``[q, q']`` (size 2n); ``generalized_force`` (size n) is
    ``-F(q')``, meant for the plant's ``applied_generalized_force`` input (a Python
    ``ForceElement`` is not possible in Drake). The controller never sees it.

    The coefficients are a numeric parameter of the Context (``set_friction``), so one built
    diagram simulates many frictions (the sweeps reuse diagrams this way).

    Args:
        params: the default coefficients (``FrictionParams``); their length sets n.
    """

    def __init__(self, params: FrictionParams):
        LeafSystem.__init__(self)
        self._params = params
        n = params.num_joints
        self._n = n
        self._coefficients = self.DeclareNumericParameter(BasicVector(self._flat(params)))
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._force = self.DeclareVectorOutputPort(
            "generalized_force", n, self._CalcForce,
            prerequisites_of_calc={self.all_input_ports_ticket(),
                                   self.all_parameters_ticket()})

    @property
    def params(self) -> FrictionParams:
        """The default coefficients (those of a new Context)."""
        return self._params

    def _flat(self, params: FrictionParams) -> np.ndarray:
        arrays = params.arrays(self._n)
        return np.concatenate([arrays[name] for name in FRICTION_FIELDS])

    def set_friction(self, context: Context, params: FrictionParams) -> None:
        """Sets the coefficients in ``context`` (validated; same number of joints)."""
        context.get_mutable_numeric_parameter(self._coefficients).SetFromVector(self._flat(params))

    def friction(self, context: Context) -> FrictionParams:
        """The coefficients in ``context``."""
        rows = context.get_numeric_parameter(self._coefficients).get_value().reshape(6, self._n)
        return FrictionParams(**{name: list(row) for name, row in zip(FRICTION_FIELDS, rows)})

    def get_state_input_port(self):
        return self._state

    def get_generalized_force_output_port(self):
        return self._force

    def _CalcForce(self, context: Context, output: BasicVector) -> None:
        v = self._state.Eval(context)[self._n:]
        rows = context.get_numeric_parameter(self._coefficients).get_value().reshape(6, self._n)
        output.SetFromVector(-_friction(*rows, v))
