"""Loading an arm from its own description into a continuous-time ``MultibodyPlant``.

Any URDF, SDFormat or MJCF file that Drake parses, as published. ``package://`` URIs are
resolved by Drake's ``PackageMap``: the packages of ``ModelOptions.packages``, then the
``package.xml`` files beside or above the model (``AddPackageXml``), then the packages
installed under ``site-packages/cmeel.prefix/share`` (``PopulateFromFolder``). Drake's
warnings are shown once and are not fatal (``strict`` makes them errors). A base that floats
is welded to the world at a pose (Drake's schema ``Transform``); joints can be locked (welded
at a position: a gripper's fingers); each remaining joint without an actuator gets one, its
effort limit the description's; an actuator's rotor inertia and gear ratio (Drake's
``drake:rotor_inertia``, ``drake:gear_ratio``, or the options) add the reflected inertia to
the joint. Collision geometry is dropped unless kept (an arm in free space needs none, and
Drake cannot take STL collision meshes); visual meshes are kept.

The file is parsed by Drake itself. Where a scene graph registers the geometry and the
description has collision elements, Drake is given the file's text without them (Drake's
scene graph processes a collision mesh the moment it is registered), every relative file
reference made absolute, nothing else changed: ``drake:`` attributes with or without their
``xmlns``, repeated materials and relative mesh paths load as Drake loads the file. What Drake
leaves out of the plant it simulates (a mimic joint's coupling, a transmission's reduction, a
joint's friction attribute) is said, one line each, in ``ModelFacts.notes``.
"""


import functools
import glob
import logging
import math
import os
import re
import sys
from dataclasses import dataclass, field
from importlib import resources

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import PackageMap, Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, WeldJoint
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.assembly.description import (
    DescriptionFacts,
    description_text,
    read_description,
)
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
    # Its pose in the world: Drake's schema Transform, e.g. {translation: [0, 0, 0.5],
    # rotation: !Rpy {deg: [0, 0, 30]}} (translation [m]; its base_frame, if given, must be
    # the world).
    pose: Transform = field(default_factory=Transform)

    def _text(self) -> str:
        return yaml_dump_typed(self)

    def __eq__(self, other) -> bool:
        # pydrake's Transform compares by identity: compare the YAML it writes.
        return isinstance(other, BaseWeld) and self._text() == other._text()

    def __reduce__(self):
        # pydrake's Transform does not pickle (a scenario crosses to Dask workers by
        # pickle): carry its YAML instead.
        return (_base_weld, (self._text(),))


def _base_weld(text: str) -> BaseWeld:
    return yaml_load_typed(schema=BaseWeld, data=text)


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
    # or screw joint, m for a prismatic one; 0 for a joint of several degrees of freedom,
    # which is held at its default pose].
    locked_joints: dict[str, float] = field(default_factory=dict)
    # Keep the collision geometry (needed for contact only).
    collisions: bool = False
    # Per joint name, its actuator's rotor inertia [kg m^2] and gear ratio [-]: the plant
    # adds the reflected inertia rotor_inertia * gear_ratio^2 to the joint (Drake's
    # JointActuator rotor inertia and gear ratio). Where the description gives them
    # (drake:rotor_inertia, drake:gear_ratio) they are kept unless given here.
    rotor_inertia_kg_m2: dict[str, float] = field(default_factory=dict)
    gear_ratio: dict[str, float] = field(default_factory=dict)

    def key(self) -> str:
        """The options as text (equal keys: the same plant)."""
        return yaml_dump_typed(self)


# ----- packages ------------------------------------------------------------------------


def _share_folders() -> list[str]:
    """The ``cmeel.prefix/share`` folders on ``sys.path`` (where robotics packages on the
    package index install their descriptions)."""
    folders = []
    for entry in sys.path:
        share = os.path.join(entry, "cmeel.prefix", "share")
        if os.path.isdir(share) and share not in folders:
            folders.append(share)
    return folders


@functools.lru_cache(maxsize=8)
def _installed_map(shares: tuple[str, ...], stamps: tuple[int, ...]) -> PackageMap:
    packages = PackageMap.MakeEmpty()
    for share in shares:
        for xml in sorted(glob.glob(os.path.join(share, "*", "package.xml"))):
            _add_package_xml(packages, xml)
    return packages


def _installed() -> PackageMap:
    shares = tuple(_share_folders())
    return _installed_map(shares, tuple(os.stat(share).st_mtime_ns for share in shares))


def installed_packages() -> dict[str, str]:
    """Package name -> folder of the robot description packages installed with Python
    (``site-packages/cmeel.prefix/share/NAME/package.xml``, the layout of the robotics
    packages on the package index, example-robot-data's among them), each under the name
    its ``package.xml`` declares and under its folder's name."""
    packages = _installed()
    return {name: packages.GetPath(name) for name in sorted(packages.GetPackageNames())}


def _add_package_xml(packages: PackageMap, xml: str) -> None:
    """Adds the package of ``xml`` (Drake's ``AddPackageXml``) under the name it declares
    and under its folder's name, unless known: published descriptions name their package
    either way (example-robot-data's URIs say ``example-robot-data``, its ``package.xml``
    ``example_robot_descriptions``)."""
    found = PackageMap.MakeEmpty()
    try:
        found.AddPackageXml(xml)
    except RuntimeError:
        return  # not a package.xml Drake reads (no name): not a package
    folder = os.path.dirname(os.path.abspath(xml))
    if not found.Contains(os.path.basename(folder)):
        found.Add(os.path.basename(folder), folder)
    _merge(packages, found)


def _merge(packages: PackageMap, other: PackageMap) -> None:
    for name in other.GetPackageNames():
        if not packages.Contains(name):
            packages.Add(name, other.GetPath(name))


def package_map(model_file: str, options: ModelOptions) -> PackageMap:
    """The package map a model is parsed with (see the module docstring): the options'
    packages first, then the ``package.xml`` files beside and above ``model_file``, then
    the installed ones.

    Raises:
        ValueError: a package folder of the options does not exist.
    """
    packages = PackageMap.MakeEmpty()
    for name, folder in options.packages.items():
        folder = os.path.abspath(folder)
        if not os.path.isdir(folder):
            raise ValueError(f"model_options.packages: the folder of package {name!r} does "
                             f"not exist: {folder!r}")
        if not packages.Contains(name):
            packages.Add(name, folder)
    folder = os.path.dirname(os.path.abspath(model_file)) if model_file else ""
    while folder:  # the package.xml files beside and above the model
        xml = os.path.join(folder, "package.xml")
        if os.path.isfile(xml):
            _add_package_xml(packages, xml)
        parent = os.path.dirname(folder)
        folder = "" if parent == folder else parent
    _merge(packages, _installed())
    return packages


def resolve_model_path(path: str, options: ModelOptions | None = None) -> str:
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


# ----- Drake's messages ------------------------------------------------------------------


class _Once(logging.Filter):
    """Lets each of Drake's parser warnings through once per process: the same warning of
    another line, or of the same file parsed again (the controller's copy, the animation),
    is not repeated (a refusal on one is the loader's own message, every time)."""

    def __init__(self):
        super().__init__()
        self.seen = set()

    def filter(self, record: logging.LogRecord) -> bool:
        key = _warning_text(record.getMessage())
        if key in self.seen:
            return False
        self.seen.add(key)
        return True


_ONCE = _Once()
logging.getLogger("drake").addFilter(_ONCE)

# Drake's parser warnings that mean the plant is not what the file describes.
_ALTERED = ("While parsing inertia", "central inertia", "triangle inequality",
            "not physically valid", "non-physical")
# Drake's warnings that the notes say per joint instead (``_notes``).
_SAID_PER_JOINT = ("'friction' attribute", "mechanicalReduction", "mimic")


def _warning_text(message: str) -> str:
    """"<file>:<line>: warning: <text>": the text alone says what is wrong (without Drake's
    source location)."""
    text = " ".join(message.split(": warning: ", 1)[-1].split())
    return re.sub(r"Failure at \S+ in \w+\(\): ", "", text)


class _Heard(logging.Filter):
    """Records every warning of Drake's logger while a model is parsed, also one that
    ``_Once`` keeps from being shown again (it stands before ``_Once`` on the logger)."""

    def __init__(self):
        super().__init__()
        self.messages: list[str] = []

    def filter(self, record: logging.LogRecord) -> bool:
        if record.levelno >= logging.WARNING:
            self.messages.append(record.getMessage())
        return True


class _Listening:
    """While a model is parsed: the messages Drake gives (``_Heard``)."""

    def __enter__(self) -> _Heard:
        self.heard = _Heard()
        self.logger = logging.getLogger("drake")
        self.logger.filters.insert(0, self.heard)
        return self.heard

    def __exit__(self, *exc) -> None:
        self.logger.removeFilter(self.heard)


# ----- loading ---------------------------------------------------------------------------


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
            degree of freedom per joint, nq == nv, physical inertias, a mass on every
            moving joint).
    """
    if builder is not None:
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    else:
        plant = MultibodyPlant(time_step=0.0)
    loaded = add_arm(plant, model, options, geometry=builder is not None)
    if not gravity:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    plant.Finalize()
    _check_altered(plant, loaded)
    _check_chain(plant, loaded.path)
    return plant


@dataclass
class LoadedArm:
    """What ``add_arm`` added: the description's path, its model instances, and the notes
    on what Drake left out of the plant (one line each)."""

    path: str
    instances: list
    notes: list[str] = field(default_factory=list)
    # (body, Drake's warning) for each inertia Drake replaced (``_check_altered``).
    altered: list[tuple[str, str]] = field(default_factory=list)


def add_arm(plant: MultibodyPlant, model: str, options: ModelOptions | None = None, *,
            scope: str = "", geometry: bool = True) -> LoadedArm:
    """Adds ``model`` to ``plant`` (not yet finalized) with ``options``: parsed, its base
    welded, its joints locked, actuators added (see the module docstring); with ``scope``
    its model instances are named ``scope::...`` (a second copy in the same plant: the
    animation's ghost). ``geometry`` False: the plant registers no geometry (it has no
    scene graph), so the file is parsed as it is.

    Raises:
        ValueError: as ``load_arm``.
    """
    options = options or ModelOptions()
    path = resolve_model_path(model, options)
    kind = description_format(path)
    facts = read_description(path)
    drop = () if (options.collisions or not geometry or kind == "mjcf") else ("collision",)
    notes: list[str] = []
    if kind == "urdf" and facts.mimics and _refuses_mimic(path, options):
        drop += ("mimic",)
        notes.append("Drake refuses a <mimic> element of this description in a continuous "
                     "plant (a joint of no degree of freedom mimics one); the mimic elements "
                     "were left out before parsing (Drake applies their couplings only in a "
                     "discrete plant)")
    with _Listening() as heard:
        instances = _parse(plant, path, kind, options, scope, drop)
    altered = [(_inertia_body(message, facts), _warning_text(message))
               for message in heard.messages if any(sign in message for sign in _ALTERED)]
    _weld_base(plant, instances, options.base, path)
    # A description's constraints (a mimic joint's coupling) act only in a discrete plant;
    # in this continuous one they would do nothing, and they keep joints from being locked.
    for constraint in plant.GetConstraintIds():
        plant.RemoveConstraint(constraint)
    _lock_joints(plant, instances, options.locked_joints, path)
    _add_actuators(plant, instances, facts, options, path)
    notes += _notes(plant, instances, facts, options, heard.messages)
    return LoadedArm(path, list(instances), notes, altered)


def _inertia_body(message: str, facts: DescriptionFacts) -> str:
    """The link of Drake's warning about an inertia, by its line ("<file>:<line>: ..."), or
    "" where the line names none."""
    match = re.search(r":(\d+): warning:", message)
    return facts.inertial_lines.get(int(match.group(1)), "") if match else ""


def _check_altered(plant: MultibodyPlant, loaded: "LoadedArm") -> None:
    """A body whose inertia Drake replaced (not physical as written) is not the arm
    described: refused where it moves, since a run on it would be silently wrong; noted
    where it is fixed to the world (the dynamics never see its inertia)."""
    fixed = {body.name() for body in plant.GetBodiesWeldedTo(plant.world_body())}
    for body, text in loaded.altered:
        if body and body in fixed:
            loaded.notes.append(f"body {body!r}: Drake replaced its inertia, which is not "
                                f"physical as written; it is fixed to the world, so the arm's "
                                f"dynamics do not see it ({text[:120]})")
            continue
        where = f"body {body!r}: " if body else ""
        raise ValueError(f"cannot load model {loaded.path!r}: {where}{text[:200]} (fix the "
                         "description; Drake would simulate another inertia)")


def _parser(plant, path: str, options: ModelOptions, scope: str) -> Parser:
    parser = Parser(plant, scope) if scope else Parser(plant)
    parser.package_map().AddMap(package_map(path, options))
    if options.strict:
        parser.SetStrictParsing()
    return parser


def _parse(plant, path: str, kind: str, options: ModelOptions, scope: str,
           drop: tuple[str, ...]) -> list:
    parser = _parser(plant, path, options, scope)
    try:
        text = description_text(path, kind, drop) if drop else None
        if text is None:
            return parser.AddModels(path)
        return parser.AddModelsFromString(text, kind)
    except Exception as error:  # noqa: BLE001 (Drake's parser raises RuntimeError, SyntaxError...)
        raise ValueError(f"cannot load model {path!r}: {_first_line(error)}") from None


def _first_line(error: Exception) -> str:
    first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    first = first.split(": error: ", 1)[-1]  # the file is named already
    first = re.sub(r"Failure at \S+ in \w+\(\): ", "", first)  # Drake's source location
    return first[:200]


def _refuses_mimic(path: str, options: ModelOptions) -> bool:
    """Whether Drake's URDF parser refuses a ``<mimic>`` of the file in a continuous plant
    (a mimic between joints of different degrees of freedom is an error there, while a
    discrete plant of another solver ignores it with a warning)."""
    scratch = MultibodyPlant(time_step=0.0)
    try:
        _parser(scratch, path, ModelOptions(packages=options.packages), "").AddModels(path)
    except Exception as error:  # noqa: BLE001
        return "mimic" in str(error)
    return False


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
    pose = base.pose
    if pose.base_frame not in (None, "", "world"):
        raise ValueError(f"model {path!r}: model_options.base.pose is in the world; got "
                         f"base_frame {pose.base_frame!r}")
    if not pose.IsDeterministic():
        raise ValueError(f"model {path!r}: model_options.base.pose must be one pose, not a "
                         "distribution")
    value = pose.GetDeterministicValue()
    if not np.all(np.isfinite(value.GetAsMatrix34())):
        raise ValueError(f"model {path!r}: model_options.base.pose must be finite")
    return value


def _lock_joints(plant: MultibodyPlant, instances, locked: dict, path: str) -> None:
    """Each locked joint replaced by a weld at its position: ``X_FM`` of the joint there
    (its frame on the child in its frame on the parent), so the child sits where the joint
    at that position puts it."""
    for name, value in locked.items():
        joints = [plant.GetJointByName(name, instance) for instance in instances
                  if plant.HasJointNamed(name, instance)]
        if not joints:
            raise ValueError(f"model {path!r}: no joint named {name!r} to lock "
                             "(model_options.locked_joints)")
        joint = joints[0]
        if not math.isfinite(value):
            raise ValueError(f"model {path!r}: locked joint {name!r} needs a finite position")
        motion = _joint_pose(joint, float(value), path)
        parent, child = joint.frame_on_parent(), joint.frame_on_child()
        for index in plant.GetJointActuatorIndices():
            if plant.get_joint_actuator(index).joint().index() == joint.index():
                plant.RemoveJointActuator(plant.get_joint_actuator(index))
        plant.RemoveJoint(joint)
        plant.AddJoint(WeldJoint(f"{name}_locked", parent, child, motion))


def _joint_pose(joint, value: float, path: str) -> RigidTransform:
    """``X_FM`` of ``joint`` at ``value`` (deg for an angle, m for a translation)."""
    kind = joint.type_name()
    if kind == "weld":
        raise ValueError(f"model {path!r}: joint {joint.name()!r} is fixed already; it needs "
                         "no lock (model_options.locked_joints)")
    if kind == "revolute":
        axis = np.asarray(joint.revolute_axis(), dtype=float)
        return RigidTransform(RotationMatrix(AngleAxis(math.radians(value), axis)),
                              np.zeros(3))
    if kind == "prismatic":
        return RigidTransform(value * np.asarray(joint.translation_axis(), dtype=float))
    if kind == "screw":
        axis = np.asarray(joint.screw_axis(), dtype=float)
        angle = math.radians(value)
        return RigidTransform(RotationMatrix(AngleAxis(angle, axis)),
                              joint.screw_pitch() * angle / (2 * math.pi) * axis)
    if value != 0.0:
        raise ValueError(f"model {path!r}: joint {joint.name()!r} is {kind} "
                         f"({joint.num_positions()} positions); it can be locked at 0 (its "
                         "default pose) only")
    try:
        return joint.GetDefaultPose()
    except RuntimeError:
        raise ValueError(f"model {path!r}: joint {joint.name()!r} is {kind}, which Drake "
                         "cannot give a pose to lock at") from None


def _add_actuators(plant: MultibodyPlant, instances, facts: DescriptionFacts,
                   options: ModelOptions, path: str) -> None:
    """An actuator for each joint of one degree of freedom of ``instances`` that has none,
    its effort limit the description's (infinite where it gives none); every actuator's
    rotor inertia and gear ratio from the options, where they give them."""
    actuated = {plant.get_joint_actuator(index).joint().index()
                for index in plant.GetJointActuatorIndices()}
    joints = [plant.get_joint(i) for instance in instances
              for i in plant.GetJointIndices(instance)]
    for joint in joints:
        if joint.num_velocities() == 1 and joint.index() not in actuated:
            plant.AddJointActuator(f"{joint.name()}_actuator", joint,
                                   facts.efforts.get(joint.name(), math.inf))
    names = {joint.name() for joint in joints if joint.num_velocities() == 1}
    for field_name in ("rotor_inertia_kg_m2", "gear_ratio"):
        for name, value in getattr(options, field_name).items():
            if name not in names:
                raise ValueError(f"model {path!r}: model_options.{field_name} names "
                                 f"{name!r}, not a moving joint of one degree of freedom")
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"model {path!r}: model_options.{field_name} of {name!r} "
                                 f"must be finite and >= 0; got {value}")
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        name = actuator.joint().name()
        if name in options.rotor_inertia_kg_m2:
            actuator.set_default_rotor_inertia(options.rotor_inertia_kg_m2[name])
        if name in options.gear_ratio:
            actuator.set_default_gear_ratio(options.gear_ratio[name])


def _notes(plant, instances, facts: DescriptionFacts, options: ModelOptions,
           messages: list[str]) -> list[str]:
    """One line for each thing the plant simulated is not of the description (see the
    module docstring), and for the reflected inertia it adds."""
    notes = []
    joints = {plant.get_joint(i).name() for instance in instances
              for i in plant.GetJointIndices(instance)}
    moving = {plant.get_joint(i).name() for instance in instances
              for i in plant.GetJointIndices(instance) if plant.get_joint(i).num_velocities()}
    for name, (leader, multiplier, offset) in facts.mimics.items():
        if name in options.locked_joints:
            state = "it is locked"
        elif name in moving:
            state = "it moves on its own, driven as any joint"
        else:
            continue  # a fixed joint: its coupling means nothing
        notes.append(f"joint {name!r} mimics {leader!r} (multiplier {multiplier:g}, offset "
                     f"{offset:g}) in the description; the continuous plant drops the "
                     f"coupling (Drake applies it only in a discrete plant): {state}")
    for name, reduction in sorted(facts.reductions.items()):
        if name in joints:
            notes.append(f"joint {name!r}: its transmission's mechanical reduction "
                         f"{reduction:g} is ignored by Drake: no reflected rotor inertia "
                         "(give model_options.rotor_inertia_kg_m2 and gear_ratio)")
    for name, friction in sorted(facts.friction.items()):
        if name in joints:
            notes.append(f"joint {name!r}: its <dynamics friction> {friction:g} is ignored by "
                         "Drake's MultibodyPlant (the scenario's friction block models "
                         "friction)")
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        rotor, ratio = actuator.default_rotor_inertia(), actuator.default_gear_ratio()
        if rotor > 0:
            notes.append(f"joint {actuator.joint().name()!r}: reflected rotor inertia "
                         f"{rotor * ratio ** 2:.4g} kg m^2 (rotor {rotor:g} kg m^2, gear ratio "
                         f"{ratio:g}) added to the joint")
    seen = set()
    for message in messages:
        text = _warning_text(message)
        if any(sign in text for sign in _SAID_PER_JOINT) or text in seen:
            continue
        seen.add(text)
        notes.append(f"Drake: {text[:300]}")
    return notes


def _check_chain(plant: MultibodyPlant, path: str) -> None:
    n = plant.num_velocities()
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() > 1 or joint.num_positions() != joint.num_velocities():
            raise ValueError(f"model {path!r}: joint {joint.name()!r} is {joint.type_name()} "
                             f"({joint.num_velocities()} degrees of freedom); only joints of one "
                             "degree of freedom are driven (a floating base: weld it with "
                             "model_options.base.frame; a ball or planar joint: lock it at 0 "
                             "with model_options.locked_joints)")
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
    _check_mass(plant, context, path)


def _check_mass(plant: MultibodyPlant, context, path: str) -> None:
    """One line naming the body whose joint moves no inertia (a link without
    ``<inertial>`` at the end of the chain): ``M(q)`` would be singular there."""
    mass = plant.CalcMassMatrix(context)
    scale = max(float(np.max(np.abs(np.diag(mass)))), 1e-300)
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() != 1:
            continue
        k = joint.velocity_start()
        if mass[k, k] <= 1e-12 * scale:
            body = joint.child_body()
            raise ValueError(f"model {path!r}: joint {joint.name()!r} moves no inertia: body "
                             f"{body.name()!r} and what it carries have no mass or inertia "
                             "about the joint (give the link an <inertial>, or lock the "
                             "joint with model_options.locked_joints)")


def joint_damping(plant: MultibodyPlant) -> np.ndarray:
    """Per degree of freedom of a finalized ``plant`` (its velocity order), the viscous damping
    of its joint [N m s/rad or N s/m] (the description's ``<dynamics damping>``)."""
    damping = np.zeros(plant.num_velocities())
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() == 1:
            damping[joint.velocity_start()] = float(joint.default_damping_vector()[0])
    return damping


@dataclass(frozen=True)
class ModelFacts:
    """What a scenario is checked against, read from its model once."""

    num_joints: int
    # The bodies that move (a payload goes on one of them).
    moving_bodies: tuple[str, ...]
    # Per degree of freedom (the plant's velocity order): the joint's name, its position and
    # velocity limits [rad, rad/s or m, m/s; infinite: none], the actuator's effort limit
    # [N m or N; infinite: none], the joint's viscous damping [N m s/rad or N s/m].
    joint_names: tuple[str, ...]
    position_lower: tuple[float, ...]
    position_upper: tuple[float, ...]
    velocity_limit: tuple[float, ...]
    effort_limit: tuple[float, ...]
    damping: tuple[float, ...] = ()
    # What the plant simulated is not of the description, one line each (``add_arm``).
    notes: tuple[str, ...] = ()


@functools.lru_cache(maxsize=64)
def _model_facts(path: str, modified_ns: int, size: int, options: str) -> ModelFacts:
    plant = MultibodyPlant(time_step=0.0)
    loaded = add_arm(plant, path, yaml_load_typed(schema=ModelOptions, data=options),
                     geometry=False)
    plant.Finalize()
    _check_altered(plant, loaded)
    _check_chain(plant, path)
    fixed = {body.index() for body in plant.GetBodiesWeldedTo(plant.world_body())}
    bodies = (plant.get_body(BodyIndex(i)) for i in range(plant.num_bodies()))
    moving = tuple(body.name() for body in bodies if body.index() not in fixed)
    n = plant.num_velocities()
    names = [""] * n
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_velocities() == 1:
            names[joint.velocity_start()] = joint.name()
    effort = [math.inf] * n
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        effort[actuator.joint().velocity_start()] = actuator.effort_limit()
    return ModelFacts(
        num_joints=n, moving_bodies=moving, joint_names=tuple(names),
        position_lower=tuple(map(float, plant.GetPositionLowerLimits())),
        position_upper=tuple(map(float, plant.GetPositionUpperLimits())),
        velocity_limit=tuple(map(float, np.minimum(np.abs(plant.GetVelocityLowerLimits()),
                                                   np.abs(plant.GetVelocityUpperLimits())))),
        effort_limit=tuple(map(float, effort)),
        damping=tuple(map(float, joint_damping(plant))),
        notes=tuple(loaded.notes))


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
