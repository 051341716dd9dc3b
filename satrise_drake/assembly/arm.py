"""Loading arms from URDF into a continuous-time MultibodyPlant."""

from __future__ import annotations

import functools
import os
import re
from dataclasses import dataclass
from importlib import resources

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.systems.per_joint import describe


def models_dir() -> str:
    """The folder of shipped models and scenarios (``models/`` in the source tree).

    Installed, it is the package ``satrise_drake.models``; run from a source checkout
    without installing, it is the ``models/`` folder beside the package.
    """
    try:
        installed = str(resources.files("satrise_drake.models"))
    except ModuleNotFoundError:
        installed = ""
    if os.path.isdir(installed):
        return installed
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    return os.path.join(os.path.dirname(package), "models")


def resolve_model_path(path: str) -> str:
    """An existing file: ``path`` as given, or relative to the shipped models folder."""
    if not isinstance(path, str) or not path:
        raise ValueError(f"a model must be a file name; got {describe(path)}")
    candidates = [path] if os.path.isabs(path) else [path, os.path.join(models_dir(), path)]
    for candidate in candidates:
        if os.path.isfile(candidate):
            return os.path.abspath(candidate)
    raise ValueError(f"model file not found: {path!r}")


def load_arm(urdf_path: str, builder: DiagramBuilder | None = None) -> MultibodyPlant:
    """Parses ``urdf_path`` into a finalized continuous-time ``MultibodyPlant``.

    With ``builder`` the plant is added to it (and gets a scene graph, for visualisation);
    without, a stand-alone plant is returned (for example the controller's model).

    Raises:
        ValueError: the file is missing, malformed, or not a fully actuated chain with
            one actuator per joint and nq == nv.
    """
    path = resolve_model_path(urdf_path)
    if builder is not None:
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    else:
        plant = MultibodyPlant(time_step=0.0)
    parser = Parser(plant)
    parser.SetStrictParsing()  # what Drake would only warn of (a negative mass) is an error
    try:
        parser.AddModels(path)
    except Exception as error:  # noqa: BLE001 (Drake's parser raises RuntimeError, SyntaxError...)
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        first = first.split(": error: ", 1)[-1]  # the file is named already
        first = re.sub(r"Failure at \S+ in \w+\(\): ", "", first)  # Drake's source location
        raise ValueError(f"cannot load model {path!r}: {first[:160]}") from None
    plant.Finalize()
    n = plant.num_velocities()
    if n == 0 or plant.num_positions() != n or plant.num_actuators() != n:
        raise ValueError(
            f"model {path!r} must have one actuated joint per degree of freedom with nq == nv; "
            f"got nq={plant.num_positions()}, nv={n}, actuators={plant.num_actuators()}")
    return plant


@dataclass(frozen=True)
class ModelFacts:
    """What a scenario is checked against, read from its model once."""

    num_joints: int
    # The bodies that move (a payload goes on one of them).
    moving_bodies: tuple[str, ...]


@functools.lru_cache(maxsize=64)
def _model_facts(path: str, modified_ns: int, size: int) -> ModelFacts:
    plant = load_arm(path)
    fixed = {body.index() for body in plant.GetBodiesWeldedTo(plant.world_body())}
    bodies = (plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies()))
    moving = tuple(body.name() for body in bodies if body.index() not in fixed)
    return ModelFacts(num_joints=plant.num_velocities(), moving_bodies=moving)


def model_facts(model: str) -> ModelFacts:
    """``ModelFacts`` of ``model`` (``load_arm``'s plant), remembered per file version, so
    resolving many scenarios of one arm parses it once.

    Raises:
        ValueError: as ``load_arm``.
    """
    path = resolve_model_path(model)
    status = os.stat(path)
    return _model_facts(path, status.st_mtime_ns, status.st_size)


def model_joint_count(model: str) -> int:
    """The degrees of freedom of ``model`` (``model_facts``)."""
    return model_facts(model).num_joints


@dataclass(frozen=True)
class TwoLinkParameters:
    """The lumped inertia parameters of a planar two-link arm [kg m^2]."""

    p1: float
    p2: float
    p3: float

    def mass_matrix(self, q2: float) -> np.ndarray:
        """``[[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]]`` (the authors' arm model)."""
        c2 = np.cos(q2)
        return np.array([[self.p1 + 2 * self.p3 * c2, self.p2 + self.p3 * c2],
                         [self.p2 + self.p3 * c2, self.p2]])

    def max_mass_matrix_norm(self) -> float:
        """``max_q ||M(q)||`` (spectral norm); the largest eigenvalue peaks at c2 = +-1."""
        return max(np.linalg.norm(self.mass_matrix(q2), 2) for q2 in (0.0, np.pi))


def two_link_parameters(plant: MultibodyPlant) -> TwoLinkParameters:
    """p1, p2, p3 computed from the links' masses, centres of mass and inertias.

    Expects the planar arm of ``models/two_link_arm.urdf``: bodies ``link1``, ``link2``,
    vertical joint axes, links along +x.
    """
    link1, link2 = plant.GetBodyByName("link1"), plant.GetBodyByName("link2")
    joint2 = plant.GetJointByName("joint2")
    l1 = joint2.frame_on_parent().GetFixedPoseInBodyFrame().translation()[0]
    context = plant.CreateDefaultContext()
    terms = []
    for link in (link1, link2):
        spatial = link.CalcSpatialInertiaInBodyFrame(context)
        mass = spatial.get_mass()
        com = spatial.get_com()
        unit = spatial.get_unit_inertia().ShiftToCenterOfMass(com)
        izz = mass * unit.get_moments()[2]
        terms.append((mass, float(np.hypot(com[0], com[1])), izz))
    (m1, lc1, i1), (m2, lc2, i2) = terms
    return lumped_parameters(m1, lc1, i1, m2, lc2, i2, l1)


def lumped_parameters(m1: float, lc1: float, i1: float, m2: float, lc2: float, i2: float,
                      l1: float) -> TwoLinkParameters:
    """``p1 = m1 lc1^2 + I1 + m2 (l1^2 + lc2^2) + I2``, ``p2 = m2 lc2^2 + I2``,
    ``p3 = m2 l1 lc2`` of a planar two-link arm (masses, centres of mass from the joints,
    inertias about the centres of mass and the joint axis, link 1's length)."""
    return TwoLinkParameters(p1=m1 * lc1 ** 2 + i1 + m2 * (l1 ** 2 + lc2 ** 2) + i2,
                             p2=m2 * lc2 ** 2 + i2, p3=m2 * l1 * lc2)
