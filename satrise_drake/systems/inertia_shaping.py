"""Inertia shaping ``tau = M_hat(q) u`` of section VI (footnote 9), with an optional gravity
feedforward ``+ g_hat(q)``."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Gain, MatrixGain, Multiplexer

from satrise_drake.systems.expressions import expression_system

# Up to this many joints, M_hat(q) u is a closed-form expression that Drake evaluates in C++;
# above, Drake's InverseDynamics evaluates it (in C++ too). The symbolic mass matrix has no
# shared terms and grows fast with the chain: for planar chains, per evaluation, about 1.2 us
# at two joints, 11 us at three, 85 us at four, 470 us at five; inverse dynamics grows
# linearly with the joints (a few microseconds for seven).
SYMBOLIC_MAX_JOINTS = 2


class InertiaShaping(Diagram):
    """Maps an acceleration-level control u to joint torques ``tau = M_hat(q) u`` (and, with
    ``gravity_feedforward``, ``tau = M_hat(q) u + g_hat(q)``).

    .. pydrake_system::

        name: InertiaShaping
        input_ports:
        - estimated_state
        - control
        output_ports:
        - generalized_force

    Footnote 9 of the paper: for the Euler-Lagrange arm the implemented control is
    ``tau = M(q) u``, where ``u`` is the bounded law (11); so ``|tau_i| <= sum_j
    |M_ij(q)| |u_j|``. ``M_hat`` is the mass matrix of ``controller_plant``, the model the
    controller believes, which may differ from the plant simulated; ``g_hat(q)`` is the
    torque that holds that model still against its gravity (``-tau_g(q)``, Drake's
    ``CalcGravityGeneralizedForces`` negated).

    Both forms are evaluated by Drake in C++. For arms of up to ``SYMBOLIC_MAX_JOINTS``
    joints the product is an expression of ``controller_plant.ToSymbolic()``'s mass matrix
    (and gravity); a joint whose parent is the world does not change the mass matrix (the
    kinetic energy does not change when the whole chain turns or slides about a fixed axis),
    so its coordinate is set to zero there (``inertia_free_positions``), which keeps the
    expression short. Larger arms use Drake's ``InverseDynamics`` at zero velocity, whose
    output is then exactly ``M(q) u - tau_g(q)`` (no Coriolis term at ``q' = 0``), on a copy
    of the model whose gravity is zero unless the feedforward is wanted.

    Args:
        controller_plant: a finalized ``MultibodyPlant`` with nq == nv (not modified).
        inertia_scale: ``M_hat = inertia_scale * M_controller_plant`` (every mass and inertia
            scaled alike, so ``g_hat`` scales too), for model mismatch.
        gravity_feedforward: add ``g_hat(q)``.
    """

    def __init__(self, controller_plant: MultibodyPlant, inertia_scale: float = 1.0,
                 gravity_feedforward: bool = False):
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
        self._gravity = bool(gravity_feedforward)
        self._n = n
        builder = DiagramBuilder()
        if n <= SYMBOLIC_MAX_JOINTS:
            combine = builder.AddSystem(Multiplexer([2 * n, n]))
            z = MakeVectorVariable(3 * n, "z")
            mass, u = _symbolic_mass_matrix(controller_plant, z[:n]), z[2 * n:]
            gravity = (_symbolic_gravity(controller_plant, z[:n]) if self._gravity
                       else np.zeros(n))
            torque = [self._scale * (sum(mass[i, j] * u[j] for j in range(n)) + gravity[i])
                      for i in range(n)]
            product = builder.AddSystem(expression_system(
                outputs=torque, inputs=z, name="mass_matrix_product"))
            builder.Connect(combine.get_output_port(), product.get_input_port())
            builder.ExportInput(combine.get_input_port(0), "estimated_state")
            builder.ExportInput(combine.get_input_port(1), "control")
            output = product.get_output_port()
        else:
            # InverseDynamics keeps a pointer to the model, not the model: this system holds it.
            model = self._model = controller_plant.Clone()
            if not self._gravity:
                model.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
            # [q, q'] -> [q, 0]: at rest the inverse dynamics is M(q) u - tau_g(q).
            positions = np.zeros((2 * n, 2 * n))
            positions[:n, :n] = np.eye(n)
            at_rest = builder.AddSystem(MatrixGain(positions))
            dynamics = builder.AddSystem(InverseDynamics(
                model, InverseDynamics.InverseDynamicsMode.kInverseDynamics))
            dynamics.set_name("inverse_dynamics_at_rest")
            builder.Connect(at_rest.get_output_port(), dynamics.get_input_port_estimated_state())
            builder.ExportInput(at_rest.get_input_port(), "estimated_state")
            builder.ExportInput(dynamics.get_input_port_desired_acceleration(), "control")
            output = dynamics.get_output_port_generalized_force()
            if self._scale != 1.0:
                scale = builder.AddSystem(Gain(self._scale, n))
                builder.Connect(output, scale.get_input_port())
                output = scale.get_output_port()
        builder.ExportOutput(output, "generalized_force")
        builder.BuildInto(self)

    def get_estimated_state_input_port(self):
        return self.get_input_port(0)

    def get_control_input_port(self):
        return self.get_input_port(1)

    def get_generalized_force_output_port(self):
        return self.get_output_port(0)

    @property
    def gravity_feedforward(self) -> bool:
        return self._gravity

    def mass_matrix(self, q) -> np.ndarray:
        """M_hat(q) of the controller's model."""
        self._plant.SetPositions(self._plant_context, np.asarray(q, dtype=float))
        return self._scale * self._plant.CalcMassMatrix(self._plant_context)

    def gravity_torque(self, q) -> np.ndarray:
        """g_hat(q): the torque that holds the controller's model still at ``q`` (zero
        without the feedforward)."""
        if not self._gravity:
            return np.zeros(self._n)
        self._plant.SetPositions(self._plant_context, np.asarray(q, dtype=float))
        return -self._scale * self._plant.CalcGravityGeneralizedForces(self._plant_context)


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


def _symbolic_gravity(plant: MultibodyPlant, q) -> np.ndarray:
    """``g(q) = -tau_g(q)`` of ``plant`` as expressions of the variables ``q`` (zero terms
    where gravity does no work, as on a horizontal arm)."""
    symbolic_plant = plant.ToSymbolic()
    context = symbolic_plant.CreateDefaultContext()
    symbolic_plant.SetPositions(context, np.asarray(q, dtype=object))
    return np.array([-term for term in symbolic_plant.CalcGravityGeneralizedForces(context)])
