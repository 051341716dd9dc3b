"""Joint friction of section VI (the model of Makkar et al., IEEE TAC 2007)."""


from dataclasses import dataclass, field

import numpy as np
from pydrake import symbolic
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Multiplexer

from satrise_drake.systems.expressions import expression_system
from satrise_drake.systems.per_joint import check_num_joints, per_joint_arrays

FRICTION_FIELDS = (
    "stribeck_nm", "stribeck_fast_s_per_rad", "stribeck_slow_s_per_rad",
    "coulomb_nm", "coulomb_sharpness_s_per_rad", "viscous_nm_s_per_rad",
)


# What a field left empty means on every joint: no friction, and the default rates.
FRICTION_DEFAULTS = {
    "stribeck_nm": 0.0, "stribeck_fast_s_per_rad": 20.0, "stribeck_slow_s_per_rad": 5.0,
    "coulomb_nm": 0.0, "coulomb_sharpness_s_per_rad": 20.0, "viscous_nm_s_per_rad": 0.0,
}


@dataclass
class FrictionParams:
    """Per-joint coefficients of ``F(q') = g1 (tanh(g2 q') - tanh(g3 q')) + g4 tanh(g5 q') + g6 q'``.

    Section VI of the paper names the model and never publishes its values; every field
    holds one value per joint, all finite and non-negative, with ``g2 >= g3``. A field left
    empty takes its default on every joint (``FRICTION_DEFAULTS``: no friction, rates 20, 5
    and 20 s/rad), so ``FrictionParams.none()`` is no friction on an arm of any size.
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

    @classmethod
    def none(cls) -> "FrictionParams":
        """No friction, on any number of joints (every field empty)."""
        return cls(**{name: [] for name in FRICTION_FIELDS})

    @property
    def num_joints(self) -> int:
        """The joints the coefficients are given for: ``coulomb_nm``'s length, or the longest
        field's when it is empty (0 when every field is empty)."""
        return int(np.size(self.coulomb_nm)) or max(
            int(np.size(getattr(self, name))) for name in FRICTION_FIELDS)

    @property
    def is_none(self) -> bool:
        """True when no joint has friction (every level zero or left empty)."""
        return all(not np.any(np.asarray(getattr(self, name), dtype=float))
                   for name in ("stribeck_nm", "coulomb_nm", "viscous_nm_s_per_rad"))

    def arrays(self, num_joints: int | None = None) -> dict[str, np.ndarray]:
        """The validated coefficients as arrays of ``num_joints`` (default: the given
        fields' length), empty fields at their defaults.

        Raises:
            ValueError: naming the first field that is wrongly sized, negative or
                non-finite, or when g2 < g3.
        """
        n = self.num_joints if num_joints is None else num_joints
        if n < 1:
            raise ValueError("friction needs its number of joints: give the coefficients "
                             "per joint")
        given = {name: getattr(self, name) if np.size(getattr(self, name))
                 else [FRICTION_DEFAULTS[name]] * n for name in FRICTION_FIELDS}
        # coulomb_nm sets the number of joints, so it is checked first.
        order = ("coulomb_nm",) + tuple(f for f in FRICTION_FIELDS if f != "coulomb_nm")
        out = per_joint_arrays("friction", _Given(given), order, n, sign="nonnegative")
        if np.any(out["stribeck_fast_s_per_rad"] < out["stribeck_slow_s_per_rad"]):
            raise ValueError("friction 'stribeck_fast_s_per_rad' must be >= "
                             "'stribeck_slow_s_per_rad' (g2 >= g3)")
        return out

    def for_joints(self, num_joints: int) -> "FrictionParams":
        """The same coefficients with every field given for ``num_joints`` joints."""
        return FrictionParams(**{name: [float(v) for v in values]
                                 for name, values in self.arrays(num_joints).items()})

    def scaled(self, scale) -> "FrictionParams":
        """The same shape with the force levels g1, g4, g6 of joint i multiplied by scale[i]."""
        scale = np.broadcast_to(np.asarray(scale, dtype=float), (max(self.num_joints, 1),))
        a = self.arrays(scale.size)
        return FrictionParams(**{name: [float(v) for v in (a[name] * scale if name in _LEVELS
                                                           else a[name])]
                                 for name in FRICTION_FIELDS})


_LEVELS = ("stribeck_nm", "coulomb_nm", "viscous_nm_s_per_rad")


class _Given:
    """The fields of a ``FrictionParams`` with the empty ones filled, for ``per_joint_arrays``."""

    def __init__(self, fields: dict):
        self.__dict__.update(fields)


def friction_torque(params: dict[str, np.ndarray], velocity: np.ndarray) -> np.ndarray:
    """F(q') of section VI, per joint (a torque opposing the motion for g2 >= g3)."""
    return _friction(*(params[name] for name in FRICTION_FIELDS), velocity)


def _friction(g1, g2, g3, g4, g5, g6, v, tanh=np.tanh):
    """``g1 (tanh(g2 v) - tanh(g3 v)) + g4 tanh(g5 v) + g6 v``, coefficients in
    ``FRICTION_FIELDS`` order (arrays, or per joint the symbolic variables with Drake's
    ``tanh``)."""
    return g1 * (tanh(g2 * v) - tanh(g3 * v)) + g4 * tanh(g5 * v) + g6 * v


class JointFriction(Diagram):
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

    Drake evaluates ``F`` in C++ (``expression_system``). The coefficients are a numeric
    parameter of the Context, the value of the source that feeds them to the expression
    (``set_friction``), so one built diagram simulates many frictions (the sweeps reuse
    diagrams this way).

    Args:
        params: the default coefficients (``FrictionParams``); their length sets n unless
            ``num_joints`` is given.
        num_joints: n, for coefficients given with empty fields (``FrictionParams.none()``).
    """

    def __init__(self, params: FrictionParams, num_joints: int | None = None):
        Diagram.__init__(self)
        if not isinstance(params, FrictionParams):
            raise TypeError(f"params must be FrictionParams; got {type(params).__name__}")
        n = params.num_joints if num_joints is None else check_num_joints(num_joints)
        self._params = params.for_joints(n)
        self._n = n
        x = MakeVectorVariable(2 * n, "x")
        g = MakeVectorVariable(6 * n, "g")
        rows = [g[k * n:(k + 1) * n] for k in range(6)]
        force = [-_friction(*(row[i] for row in rows), x[n + i], tanh=symbolic.tanh)
                 for i in range(n)]
        builder = DiagramBuilder()
        self._coefficients = builder.AddSystem(ConstantVectorSource(self._flat(self._params)))
        self._coefficients.set_name("coefficients")
        combine = builder.AddSystem(Multiplexer([2 * n, 6 * n]))
        expression = builder.AddSystem(expression_system(
            outputs=force, inputs=list(x) + list(g), name="friction"))
        builder.ExportInput(combine.get_input_port(0), "state")
        builder.Connect(self._coefficients.get_output_port(), combine.get_input_port(1))
        builder.Connect(combine.get_output_port(), expression.get_input_port())
        builder.ExportOutput(expression.get_output_port(), "generalized_force")
        builder.BuildInto(self)

    @property
    def params(self) -> FrictionParams:
        """The default coefficients (those of a new Context)."""
        return self._params

    def _flat(self, params: FrictionParams) -> np.ndarray:
        arrays = params.arrays(self._n)
        return np.concatenate([arrays[name] for name in FRICTION_FIELDS])

    def _source_value(self, context: Context):
        return self._coefficients.get_mutable_source_value(
            self.GetMutableSubsystemContext(self._coefficients, context))

    def set_friction(self, context: Context, params: FrictionParams) -> None:
        """Sets the coefficients in ``context`` (this system's; validated; same number of
        joints)."""
        self._source_value(context).SetFromVector(self._flat(params))

    def friction(self, context: Context) -> FrictionParams:
        """The coefficients in ``context`` (this system's)."""
        source_context = self.GetSubsystemContext(self._coefficients, context)
        rows = self._coefficients.get_source_value(source_context).get_value().reshape(6, self._n)
        return FrictionParams(**{name: list(row) for name, row in zip(FRICTION_FIELDS, rows)})

    def get_state_input_port(self):
        return self.get_input_port(0)

    def get_generalized_force_output_port(self):
        return self.get_output_port(0)
