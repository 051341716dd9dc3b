"""Inertia shaping ``tau = M_hat(q) u`` of section VI (footnote 9)."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.framework import BasicVector, Context, Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import Multiplexer
from pydrake.systems.scalar_conversion import TemplateSystem

from satrise_drake.systems.expressions import expression_system
from satrise_drake.systems.scalars import SCALARS

# Up to this many joints, M_hat(q) u is a closed-form expression that Drake evaluates in C++;
# above, Drake's CalcMassMatrix is called from Python. The symbolic mass matrix has no shared
# terms and grows fast with the chain: for planar chains, per evaluation, about 1.2 us at two
# joints, 11 us at three, 85 us at four, 470 us at five, against about 7 us through Python.
SYMBOLIC_MAX_JOINTS = 2


class InertiaShaping(Diagram):
    """Maps an acceleration-level control u to joint torques ``tau = M_hat(q) u``.

    .. pydrake_system::

        name: InertiaShaping
        input_ports:
        - estimated_state
        - control
        output_ports:
        - generalized_force

    Footnote 9 of the paper: for the Euler-Lagrange arm the implemented control is
    ``tau = M(q) u``, where ``u`` is the bounded law (11); so ``|tau| <= ||M|| |u|``.
    ``M_hat`` is the mass matrix of ``controller_plant``, the model the controller
    believes, which may differ from the plant simulated.

    For arms of up to ``SYMBOLIC_MAX_JOINTS`` joints the product is an expression of
    ``controller_plant.ToSymbolic()``'s mass matrix that Drake evaluates in C++; a joint whose
    parent is the world does not change the mass matrix (the kinetic energy does not change
    when the whole chain turns or slides about a fixed axis), so its coordinate is set to
    zero there (``inertia_free_positions``), which keeps the expression short. Larger arms use ``CalcMassMatrix``.

    Args:
        controller_plant: a finalized ``MultibodyPlant`` with nq == nv (this system keeps a
            Context of it).
        inertia_scale: ``M_hat = inertia_scale * M_controller_plant`` (every mass and inertia
            scaled alike), for model mismatch.
    """

    def __init__(self, controller_plant: MultibodyPlant, inertia_scale: float = 1.0):
        Diagram.__init__(self)
        if not (np.isfinite(inertia_scale) and inertia_scale > 0):
            raise ValueError(f"inertia_scale must be positive; got {inertia_scale}")
        if not controller_plant.is_finalized():
            raise ValueError("InertiaShaping needs a finalized controller_plant")
        n = controller_plant.num_velocities()
        if controller_plant.num_positions() != n:
            raise ValueError("InertiaShaping needs a plant with as many positions as velocities")
        self._plant = controller_plant
        self._plant_context = controller_plant.CreateDefaultContext()
        self._scale = float(inertia_scale)
        self._n = n
        builder = DiagramBuilder()
        if n <= SYMBOLIC_MAX_JOINTS:
            combine = builder.AddSystem(Multiplexer([2 * n, n]))
            z = MakeVectorVariable(3 * n, "z")
            mass, u = _symbolic_mass_matrix(controller_plant, z[:n]), z[2 * n:]
            torque = [self._scale * sum(mass[i, j] * u[j] for j in range(n)) for i in range(n)]
            product = builder.AddSystem(expression_system(
                outputs=torque, inputs=z, name="mass_matrix_product"))
            builder.Connect(combine.get_output_port(), product.get_input_port())
            builder.ExportInput(combine.get_input_port(0), "estimated_state")
            builder.ExportInput(combine.get_input_port(1), "control")
        else:
            product = builder.AddSystem(_MassMatrixProduct(controller_plant, self._scale))
            builder.ExportInput(product.get_input_port(0), "estimated_state")
            builder.ExportInput(product.get_input_port(1), "control")
        builder.ExportOutput(product.get_output_port(), "generalized_force")
        builder.BuildInto(self)

    def get_estimated_state_input_port(self):
        return self.get_input_port(0)

    def get_control_input_port(self):
        return self.get_input_port(1)

    def get_generalized_force_output_port(self):
        return self.get_output_port(0)

    def mass_matrix(self, q) -> np.ndarray:
        """M_hat(q) of the controller's model."""
        self._plant.SetPositions(self._plant_context, np.asarray(q, dtype=float))
        return self._scale * self._plant.CalcMassMatrix(self._plant_context)


def inertia_free_positions(plant: MultibodyPlant) -> list[int]:
    """The positions ``plant``'s mass matrix depends on: all but those of a one-degree-of-
    freedom revolute or prismatic joint whose parent is the world or welded to it (turning or
    sliding the whole chain about a fixed axis changes no inertia the joints feel)."""
    grounded = {body.index() for body in plant.GetBodiesWeldedTo(plant.world_body())}
    fixed = set()
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_positions() == 1 and joint.parent_body().index() in grounded \
                and joint.type_name() in ("revolute", "prismatic"):
            fixed.add(joint.position_start())
    return [k for k in range(plant.num_positions()) if k not in fixed]


def _symbolic_mass_matrix(plant: MultibodyPlant, q) -> np.ndarray:
    """``plant``'s mass matrix as expressions of the variables ``q``, with the coordinates it
    does not depend on (``inertia_free_positions``) set to zero."""
    positions = np.zeros(plant.num_positions(), dtype=object)
    for k in inertia_free_positions(plant):
        positions[k] = q[k]
    symbolic_plant = plant.ToSymbolic()
    context = symbolic_plant.CreateDefaultContext()
    symbolic_plant.SetPositions(context, positions)
    return symbolic_plant.CalcMassMatrix(context)


@TemplateSystem.define("_MassMatrixProduct_", T_list=SCALARS)
def _MassMatrixProduct_(T):
    class _MassMatrixProduct(LeafSystem_[T]):
        """``scale M(q) u`` with Drake's ``CalcMassMatrix`` (arms too large for the
        expression); its ``AutoDiffXd`` form uses the plant converted alike."""

        def _construct(self, plant: MultibodyPlant, scale: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            n = plant.num_velocities()
            self._plant, self._plant_context = plant, plant.CreateDefaultContext()
            self._scale, self._n = scale, n
            self._estimated_state = self.DeclareVectorInputPort("estimated_state", 2 * n)
            self._control = self.DeclareVectorInputPort("control", n)
            self.DeclareVectorOutputPort("generalized_force", n, self._CalcForce)

        def _construct_copy(self, other, converter=None):
            plant = other._plant if T is float else other._plant.ToScalarType[T]()
            _MassMatrixProduct._construct(self, plant, other._scale, converter=converter)

        def _CalcForce(self, context: Context, output: BasicVector) -> None:
            self._plant.SetPositions(self._plant_context,
                                     self._estimated_state.Eval(context)[: self._n])
            output.SetFromVector(self._scale * (self._plant.CalcMassMatrix(self._plant_context)
                                                @ self._control.Eval(context)))

    return _MassMatrixProduct


_MassMatrixProduct = _MassMatrixProduct_[None]
