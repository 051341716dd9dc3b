"""Loading an arm from its own description into a continuous-time ``MultibodyPlant``.

Any URDF, SDFormat or MJCF file that Drake parses, as published: ``package://`` URIs are
resolved by a package map (``ModelOptions.packages``, the ``package.xml`` files beside or
above the model, and the packages installed under ``site-packages/cmeel.prefix/share``,
each by the name its ``package.xml`` declares and by its folder's name); Drake's warnings
are shown once and are not fatal (``strict`` makes them errors); a base that floats is
welded to the world at a given pose; joints can be locked (welded at a position: a
gripper's fingers); each remaining joint without an actuator gets one, its effort limit the
description's ``<limit effort>``; collision geometry is dropped unless kept (an arm in free
space needs none, and Drake cannot take STL collision meshes), visual meshes kept.
"""

import functools
import glob
import json
import logging
import math
import os
import re
import sys
from dataclasses import asdict, dataclass, field
from importlib import resources
from xml.etree import ElementTree

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, WeldJoint
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.systems.per_joint import describe

# The description formats Drake parses, by file ending.
FORMATS = {".urdf": "urdf", ".sdf": "sdf", ".xml": "mjcf", ".mjcf": "mjcf"}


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


@dataclass
class BaseWeld:
    """Where the arm's base is fixed to the world."""

    # The frame welded to the world; empty: the model's root link, where it floats (a
    # description with its own joint to the world keeps it).
    frame: str = ""
    # Its position in the world [m].
    xyz_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Its orientation, roll-pitch-yaw about the world's axes [deg].
    rpy_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class ModelOptions:
    """How an arm's description is loaded (see the module docstring)."""

    # Package name -> folder, for the description's package:// URIs (in a scenario file, a
    # relative folder is beside the file).
    packages: dict[str, str] = field(default_factory=dict)
    # Drake's parser warnings as errors.
    strict: bool = False
    # Where the base is welded.
    base: BaseWeld = field(default_factory=BaseWeld)
    # Joints held at fixed positions (welded there): name -> position [deg for a revolute
    # joint, m for a prismatic one].
    locked_joints: dict[str, float] = field(default_factory=dict)
    # Keep the collision geometry (needed for contact only).
    collisions: bool = False

    def key(self) -> str:
        """The options as text (equal keys: the same plant)."""
        return json.dumps(asdict(self), sort_keys=True)


def installed_packages() -> dict[str, str]:
    """Package name -> folder of the robot description packages installed with Python
    (``site-packages/cmeel.prefix/share/NAME/package.xml``, the layout of the robotics
    packages on the package index, example-robot-data's among them), each under its
    folder's name and the name its ``package.xml`` declares."""
    found = {}
    for entry in sys.path:
        for xml in sorted(glob.glob(os.path.join(entry, "cmeel.prefix", "share", "*",
                                                 "package.xml"))):
            folder = os.path.dirname(xml)
            found.setdefault(os.path.basename(folder), folder)
            declared = _declared_name(xml)
            if declared:
                found.setdefault(declared, folder)
    return found


def _declared_name(package_xml: str) -> str:
    try:
        name = ElementTree.parse(package_xml).getroot().findtext("name")
    except (ElementTree.ParseError, OSError):
        return ""
    return (name or "").strip()


def package_map(model_file: str, options: "ModelOptions") -> PackageMap:
    """The package map a model is parsed with (see the module docstring): the options'
    packages first, then the ``package.xml`` files above ``model_file``, then the installed
    ones.

    Raises:
        ValueError: a package folder of the options does not exist.
    """
    packages = PackageMap.MakeEmpty()

    def add(name: str, folder: str) -> None:
        if name and not packages.Contains(name):
            packages.Add(name, folder)

    for name, folder in options.packages.items():
        folder = os.path.abspath(folder)
        if not os.path.isdir(folder):
            raise ValueError(f"model_options.packages: the folder of package {name!r} does "
                             f"not exist: {folder!r}")
        add(name, folder)
    folder = os.path.dirname(os.path.abspath(model_file)) if model_file else ""
    while folder:  # the package.xml files beside and above the model
        xml = os.path.join(folder, "package.xml")
        if os.path.isfile(xml):
            add(_declared_name(xml), folder)
            add(os.path.basename(folder), folder)
        parent = os.path.dirname(folder)
        folder = "" if parent == folder else parent
    for name, folder in installed_packages().items():
        add(name, folder)
    return packages


def resolve_model_path(path: str, options: "ModelOptions | None" = None) -> str:
    """An existing description file: ``path`` as given, relative to the shipped models
    folder, or a ``package://NAME/...`` URI of a known package."""
    if not isinstance(path, str) or not path:
        raise ValueError(f"a model must be a file name; got {describe(path)}")
    if path.startswith("package://"):
        name, _, rest = path[len("package://"):].partition("/")
        packages = package_map("", options or ModelOptions())
        if not packages.Contains(name):
            raise ValueError(f"model {path!r}: no package {name!r} is known (give its folder "
                             "in model_options.packages, or install it)")
        candidate = os.path.join(packages.GetPath(name), rest)
        if os.path.isfile(candidate):
            return os.path.abspath(candidate)
        raise ValueError(f"model file not found: {path!r} (no {rest!r} in package {name!r})")
    candidates = [path] if os.path.isabs(path) else [path, os.path.join(models_dir(), path)]
    for candidate in candidates:
        if os.path.isfile(candidate):
            return os.path.abspath(candidate)
    raise ValueError(f"model file not found: {path!r}")


def description_format(path: str) -> str:
    """``urdf``, ``sdf`` or ``mjcf``, by the file's ending."""
    kind = FORMATS.get(os.path.splitext(path)[1].lower())
    if kind is None:
        raise ValueError(f"model {path!r}: Drake parses URDF (.urdf), SDFormat (.sdf) and "
                         f"MJCF (.xml) files; got {os.path.splitext(path)[1] or 'no ending'}")
    return kind


def _without_collisions(path: str, kind: str) -> str:
    """The description's text without its collision elements, its relative mesh paths made
    absolute (the text is parsed from elsewhere)."""
    tree = ElementTree.parse(path)
    root = tree.getroot()
    for parent in root.iter():
        for child in list(parent):
            if child.tag == "collision":
                parent.remove(child)
    folder = os.path.dirname(path)
    for element in root.iter():
        if kind == "urdf" and element.tag == "mesh" and "filename" in element.attrib:
            element.set("filename", _absolute(element.attrib["filename"], folder))
        if kind == "sdf" and element.tag == "uri" and element.text:
            element.text = _absolute(element.text.strip(), folder)
    return ElementTree.tostring(root, encoding="unicode")


def _absolute(reference: str, folder: str) -> str:
    if "://" in reference or os.path.isabs(reference):
        return reference
    return os.path.normpath(os.path.join(folder, reference))


def joint_efforts(path: str) -> dict[str, float]:
    """Joint name -> its effort limit in the description (URDF ``<limit effort>``, SDFormat
    ``<axis><limit><effort>``; none for MJCF)."""
    kind = description_format(path)
    efforts = {}
    if kind == "mjcf":
        return efforts
    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, OSError):
        return efforts
    for joint in root.iter("joint"):
        name = joint.get("name")
        text = None
        if kind == "urdf":
            limit = joint.find("limit")
            text = limit.get("effort") if limit is not None else None
        else:
            text = joint.findtext("axis/limit/effort")
        try:
            value = float(text) if text is not None else math.nan
        except ValueError:
            value = math.nan
        if name and math.isfinite(value) and value > 0:
            efforts[name] = value
    return efforts


class _Once(logging.Filter):
    """Lets each of Drake's parser warnings through once per process: the same warning of
    another line, or of the same file parsed again (the model without its collisions, the
    controller's copy), is not repeated."""

    def __init__(self):
        super().__init__()
        self.seen = set()

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if any(sign in message for sign in _ALTERED):
            return True  # the loader refuses the model on it, every time it is parsed
        # "<file>:<line>: warning: <text>": the text alone says what is wrong.
        key = message.split(": warning: ", 1)[-1]
        if key in self.seen:
            return False
        self.seen.add(key)
        return True


_ONCE = _Once()
logging.getLogger("drake").addFilter(_ONCE)

# Drake's parser warnings that mean the plant is not what the file describes.
_ALTERED = ("While parsing inertia", "central inertia", "triangle inequality",
            "not physically valid", "non-physical")


class _Heard(logging.Handler):
    """Collects the messages of Drake's logger while a model is parsed (what passes the
    ``_Once`` filter: every message that alters the model does)."""

    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def load_arm(model: str, builder: DiagramBuilder | None = None,
             options: ModelOptions | None = None, *, gravity: bool = True) -> MultibodyPlant:
    """Parses ``model`` (a file, or a ``package://`` URI) into a finalized continuous-time
    ``MultibodyPlant`` with ``options`` (``ModelOptions``; see the module docstring).

    With ``builder`` the plant is added to it with a scene graph (for visualisation);
    without, a stand-alone plant without geometry is returned (the controller's model, the
    checks). ``gravity`` False zeroes the plant's gravity (a model of ``M(q)`` alone).

    Raises:
        ValueError: one line naming the model, and the joint or body and what to set: the
            file is missing, malformed or not a chain this package can drive (one actuated
            degree of freedom per joint, nq == nv, physical inertias).
    """
    if builder is not None:
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    else:
        plant = MultibodyPlant(time_step=0.0)
    path, _ = add_arm(plant, model, options, geometry=builder is not None)
    if not gravity:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    _check_chain(plant, path)
    return plant


def add_arm(plant: MultibodyPlant, model: str, options: ModelOptions | None = None, *,
            scope: str = "", geometry: bool = True) -> tuple[str, list]:
    """Adds ``model`` to ``plant`` (not yet finalized) with ``options``: parsed, its base
    welded, its joints locked, actuators added (see the module docstring); with ``scope``
    its model instances are named ``scope::...`` (a second copy in the same plant: the
    animation's ghost). ``geometry`` False parses the file as it is (a plant without a
    scene graph registers no geometry). Returns the description's path and the model
    instances added.

    Raises:
        ValueError: as ``load_arm``.
    """
    options = options or ModelOptions()
    path = resolve_model_path(model, options)
    kind = description_format(path)
    parser = Parser(plant, scope) if scope else Parser(plant)
    parser.package_map().AddMap(package_map(path, options))
    if options.strict:
        parser.SetStrictParsing()
    heard = _Heard()
    logging.getLogger("drake").addHandler(heard)
    try:
        if geometry and not options.collisions and kind in ("urdf", "sdf"):
            instances = parser.AddModelsFromString(_without_collisions(path, kind), kind)
        else:
            instances = parser.AddModels(path)
    except Exception as error:  # noqa: BLE001 (Drake's parser raises RuntimeError, SyntaxError...)
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        first = first.split(": error: ", 1)[-1]  # the file is named already
        first = re.sub(r"Failure at \S+ in \w+\(\): ", "", first)  # Drake's source location
        raise ValueError(f"cannot load model {path!r}: {first[:200]}") from None
    finally:
        logging.getLogger("drake").removeHandler(heard)
    for message in heard.messages:
        # Not a tag Drake ignores: a body whose inertia Drake replaced is not the arm
        # described, and a run on it would be silently wrong.
        if any(sign in message for sign in _ALTERED):
            text = " ".join(message.split(": warning: ", 1)[-1].split())
            raise ValueError(f"cannot load model {path!r}: {text[:200]} (fix the description; "
                             "Drake would simulate another inertia)")
    _weld_base(plant, instances, options.base, path)
    # A description's constraints (a mimic joint's coupling) act only in a discrete plant;
    # in this continuous one they would do nothing, and they keep joints from being locked.
    for constraint in plant.GetConstraintIds():
        plant.RemoveConstraint(constraint)
    _lock_joints(plant, instances, options.locked_joints, path)
    _add_actuators(plant, instances, joint_efforts(path), path)
    return path, list(instances)


def _root_bodies(plant: MultibodyPlant, instances) -> list:
    """The bodies of ``instances`` without an inboard joint (they would float)."""
    children = {plant.get_joint(index).child_body().index()
                for index in plant.GetJointIndices()}
    roots = []
    for instance in instances:
        for index in plant.GetBodyIndices(instance):
            if index not in children and index != plant.world_body().index():
                roots.append(plant.get_body(index))
    return roots


def _weld_base(plant: MultibodyPlant, instances, base: BaseWeld, path: str) -> None:
    pose = _pose(base, path)
    if base.frame:
        frames = [plant.GetFrameByName(base.frame, instance) for instance in instances
                  if plant.HasFrameNamed(base.frame, instance)]
        if not frames:
            raise ValueError(f"model {path!r}: no frame named {base.frame!r} to weld to the "
                             "world (model_options.base.frame)")
        frame = frames[0]
        roots = _root_bodies(plant, instances)
        if frame.body().index() not in {body.index() for body in roots}:
            raise ValueError(f"model {path!r}: frame {base.frame!r} is on body "
                             f"{frame.body().name()!r}, which a joint already carries; weld "
                             "the root link (model_options.base.frame empty)")
        plant.WeldFrames(plant.world_frame(), frame, pose)
        return
    roots = _root_bodies(plant, instances)
    if len(roots) > 1:
        raise ValueError(f"model {path!r} has {len(roots)} bodies without a joint "
                         f"({', '.join(body.name() for body in roots[:4])}): name the base in "
                         "model_options.base.frame")
    for body in roots:
        plant.WeldFrames(plant.world_frame(), body.body_frame(), pose)


def _pose(base: BaseWeld, path: str) -> RigidTransform:
    xyz, rpy = np.asarray(base.xyz_m, dtype=float), np.asarray(base.rpy_deg, dtype=float)
    if xyz.shape != (3,) or rpy.shape != (3,) or not (np.all(np.isfinite(xyz))
                                                      and np.all(np.isfinite(rpy))):
        raise ValueError(f"model {path!r}: model_options.base needs xyz_m and rpy_deg of 3 "
                         "finite numbers each")
    return RigidTransform(RollPitchYaw(np.radians(rpy)), xyz)


def _lock_joints(plant: MultibodyPlant, instances, locked: dict, path: str) -> None:
    """Each locked joint replaced by a weld at its position."""
    for name, value in locked.items():
        joints = [plant.GetJointByName(name, instance) for instance in instances
                  if plant.HasJointNamed(name, instance)]
        if not joints:
            raise ValueError(f"model {path!r}: no joint named {name!r} to lock "
                             "(model_options.locked_joints)")
        joint = joints[0]
        kind = joint.type_name()
        if kind not in ("revolute", "prismatic"):
            raise ValueError(f"model {path!r}: joint {name!r} is {kind}; only revolute and "
                             "prismatic joints can be locked")
        if not math.isfinite(value):
            raise ValueError(f"model {path!r}: locked joint {name!r} needs a finite position")
        axis = np.asarray(joint.revolute_axis() if kind == "revolute"
                          else joint.translation_axis(), dtype=float)
        motion = (RigidTransform(AngleAxis(math.radians(value), axis).rotation())
                  if kind == "revolute" else RigidTransform(value * axis))
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        for index in plant.GetJointActuatorIndices():
            if plant.get_joint_actuator(index).joint().index() == joint.index():
                plant.RemoveJointActuator(plant.get_joint_actuator(index))
        plant.RemoveJoint(joint)
        plant.AddJoint(WeldJoint(f"{name}_locked", parent, child, motion))


def _add_actuators(plant: MultibodyPlant, instances, efforts: dict[str, float],
                   path: str) -> None:
    """An actuator for each joint of one degree of freedom of ``instances`` that has none,
    its effort limit the description's (infinite where it gives none)."""
    actuated = {plant.get_joint_actuator(index).joint().index()
                for index in plant.GetJointActuatorIndices()}
    for index in (i for instance in instances for i in plant.GetJointIndices(instance)):
        joint = plant.get_joint(index)
        if joint.num_velocities() == 1 and index not in actuated:
            plant.AddJointActuator(f"{joint.name()}_actuator", joint,
                                   efforts.get(joint.name(), math.inf))


def _check_chain(plant: MultibodyPlant, path: str) -> None:
    n = plant.num_velocities()
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() > 1 or joint.num_positions() != joint.num_velocities():
            raise ValueError(f"model {path!r}: joint {joint.name()!r} is {joint.type_name()} "
                             f"({joint.num_velocities()} degrees of freedom); only joints of one "
                             "degree of freedom are driven (a floating base: weld it with "
                             "model_options.base.frame)")
    if n == 0 or plant.num_positions() != n or plant.num_actuators() != n:
        raise ValueError(
            f"model {path!r} must have one actuated joint per degree of freedom with nq == nv; "
            f"got nq={plant.num_positions()}, nv={n}, actuators={plant.num_actuators()}")
    context = plant.CreateDefaultContext()
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        if body.index() == plant.world_body().index():
            continue
        inertia = body.CalcSpatialInertiaInBodyFrame(context)
        if not inertia.IsPhysicallyValid():
            raise ValueError(f"model {path!r}: body {body.name()!r} has a non-physical "
                             f"inertia (mass {inertia.get_mass():g} kg)")


@dataclass(frozen=True)
class ModelFacts:
    """What a scenario is checked against, read from its model once."""

    num_joints: int
    # The bodies that move (a payload goes on one of them).
    moving_bodies: tuple[str, ...]
    # Per degree of freedom (the plant's velocity order): the joint's name, its position and
    # velocity limits [rad, rad/s or m, m/s; infinite: none], the actuator's effort limit
    # [N m or N; infinite: none].
    joint_names: tuple[str, ...]
    position_lower: tuple[float, ...]
    position_upper: tuple[float, ...]
    velocity_limit: tuple[float, ...]
    effort_limit: tuple[float, ...]


@functools.lru_cache(maxsize=64)
def _model_facts(path: str, modified_ns: int, size: int, options: str) -> ModelFacts:
    plant = load_arm(path, options=_options_from(options))
    fixed = {body.index() for body in plant.GetBodiesWeldedTo(plant.world_body())}
    bodies = (plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies()))
    moving = tuple(body.name() for body in bodies if body.index() not in fixed)
    names = [""] * plant.num_velocities()
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() == 1:
            names[joint.velocity_start()] = joint.name()
    effort = [math.inf] * plant.num_velocities()
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        effort[actuator.joint().velocity_start()] = actuator.effort_limit()
    return ModelFacts(
        num_joints=plant.num_velocities(), moving_bodies=moving, joint_names=tuple(names),
        position_lower=tuple(map(float, plant.GetPositionLowerLimits())),
        position_upper=tuple(map(float, plant.GetPositionUpperLimits())),
        velocity_limit=tuple(map(float, np.minimum(np.abs(plant.GetVelocityLowerLimits()),
                                                   np.abs(plant.GetVelocityUpperLimits())))),
        effort_limit=tuple(map(float, effort)))


def _options_from(key: str) -> ModelOptions:
    data = json.loads(key)
    data["base"] = BaseWeld(**data["base"])
    return ModelOptions(**data)


def model_facts(model: str, options: ModelOptions | None = None,
                base_dir: str = "") -> ModelFacts:
    """``ModelFacts`` of ``model`` loaded with ``options``, remembered per file version, so
    resolving many scenarios of one arm parses it once.

    Raises:
        ValueError: as ``load_arm``.
    """
    options = options or ModelOptions()
    path = resolve_model_path(model, options)
    status = os.stat(path)
    return _model_facts(path, status.st_mtime_ns, status.st_size, options.key())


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
