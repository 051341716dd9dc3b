"""Meshcat animations of runs, exported as one standalone, offline HTML file.

A run is *replayed*, not re-simulated: a visualisation-only plant holds the arm and a
translucent green "ghost" copy that follows ``q_d``; Drake's ``MeshcatVisualizer`` records
one frame per ``1/fps`` seconds; a red disc appears at a joint while that joint's torque is
at its limit; ``Meshcat.StaticHtml()`` writes the page, which embeds the viewer's scripts and
every command as ``data:`` URIs, so it opens offline. Meshcat listens on localhost only,
and its server stops when the ``Meshcat`` object is released (``meshcat_session``).
"""

import contextlib
import logging
import os
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    Cylinder,
    IllustrationProperties,
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    RoleAssign,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.assembly.arm import ModelOptions, add_arm
from satrise_drake.outputs.files import atomic_write_text
from satrise_drake.runs.run import Run

GHOST_PREFIX = "desired"
GHOST_RGBA = Rgba(0.2, 0.8, 0.3, 0.35)
SATURATION_RGBA = Rgba(0.9, 0.05, 0.05, 0.85)
DEFAULT_FPS = 30.0
VISUALIZER_PREFIX = "/drake/visualizer"


@dataclass(frozen=True)
class HtmlExport:
    """What ``export_run_html`` wrote."""

    path: str
    size_bytes: int
    frames: int
    fps: float


@contextlib.contextmanager
def _drake_log_level(level):
    """Temporarily sets the level of Drake's logger (its C++ messages follow it)."""
    logger = logging.getLogger("drake")
    previous = logger.level
    logger.setLevel(level)
    try:
        yield
    finally:
        logger.setLevel(previous)


@contextlib.contextmanager
def meshcat_session():
    """A Meshcat server on localhost (first free port from 7000), stopped on exit."""
    with _drake_log_level(logging.WARNING):  # Not the "listening for connections" line.
        meshcat = Meshcat(MeshcatParams(host="localhost", show_stats_plot=False))
    try:
        yield meshcat
    finally:
        meshcat.Delete()
        del meshcat  # The last reference: the server thread stops with it.


def model_path(instance_name: str) -> str:
    """The Meshcat path prefix of a model instance (Drake writes ``a::b`` as ``a/b``)."""
    return f"{VISUALIZER_PREFIX}/{instance_name.replace('::', '/')}"


def write_static_html(meshcat: Meshcat, path: str) -> int:
    """Writes ``meshcat.StaticHtml()`` to ``path`` atomically; returns its size in bytes."""
    try:
        return atomic_write_text(path, meshcat.StaticHtml())
    except ValueError as error:
        raise ValueError(f"cannot write HTML file {path!r}: "
                         f"{str(error).rsplit(': ', 1)[-1]}") from None


def export_recording(meshcat: Meshcat, visualizer: MeshcatVisualizer, path: str) -> int:
    """For your own diagram: stop ``visualizer``'s recording, publish it, write the page.

    Use with ``meshcat_session()`` and a visualizer added by
    ``MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)`` on which
    ``StartRecording()`` was called before simulating (see examples/record_own_diagram.py).
    Returns the file's size in bytes.
    """
    visualizer.StopRecording()
    visualizer.PublishRecording()
    return write_static_html(meshcat, path)


def export_run_html(run: Run, model: str, path: str, torque_limits_nm, *,
                    fps: float = DEFAULT_FPS, meshcat: Meshcat | None = None,
                    options: ModelOptions | None = None) -> HtmlExport:
    """Replays ``run`` on ``model`` with the q_d ghost and saturation markers; writes a
    standalone HTML animation to ``path``. The camera is framed on the space the arm and its
    ghost sweep over the run.

    Args:
        run: a recorded run (``simulate``).
        model: the description of the simulated arm (a file or ``package://`` URI), loaded
            with ``options`` (the scenario's ``model_options``) as the run's was.
        path: the HTML file to write (atomically).
        torque_limits_nm: the limits; a joint is marked while ``|tau_i|`` is at its limit.
        fps: frames per second of the animation (30 keeps a 30 s run near 3 MB).
        meshcat: an existing Meshcat to draw into; by default a fresh local one is started
            and stopped.
    """
    if not np.isfinite(fps) or fps <= 0:
        raise ValueError(f"fps must be positive; got {fps}")
    if meshcat is None:
        with meshcat_session() as session:
            return export_run_html(run, model, path, torque_limits_nm, fps=fps, meshcat=session,
                                   options=options)
    builder, plant, scene_graph, arms, ghosts = _scene(model, options)
    arm, ghost = _moving(plant, arms), _moving(plant, ghosts)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / fps))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    visualizer_context = visualizer.GetMyContextFromRoot(context)

    meshcat.Delete()
    meshcat.SetProperty("/Axes", "visible", False)
    t_end = float(run.t[-1])
    frame_times = np.arange(0.0, t_end + 0.5 / fps, 1.0 / fps)
    q = _resample(run.t, run["q"], frame_times)
    q_desired = _resample(run.t, run["q_desired"], frame_times)
    points = _swept_points(plant, plant_context, arm, ghost, q, q_desired)
    camera, target = camera_pose(points)
    meshcat.SetCameraPose(camera_in_world=camera, target_in_world=target)
    size = float(np.clip(0.11 * np.max(points.max(axis=0) - points.min(axis=0)), 0.025, 0.085))
    saturated = _saturated_per_frame(run.t, run["tau"], torque_limits_nm, frame_times, fps)

    visualizer.StartRecording(set_transforms_while_recording=False)
    for k, t in enumerate(frame_times):
        context.SetTime(t)
        plant.SetPositions(plant_context, arm, q[k])
        plant.SetPositions(plant_context, ghost, q_desired[k])
        visualizer.ForcedPublish(visualizer_context)
    visualizer.StopRecording()
    animation = visualizer.get_mutable_recording()

    markers = _add_saturation_markers(meshcat, plant, arm, size)
    for joint, marker in enumerate(markers):
        previous = None
        for k, t in enumerate(frame_times):
            value = bool(saturated[k, joint])
            if value != previous:
                animation.SetProperty(animation.frame(t), marker, "visible", value)
                previous = value
    visualizer.PublishRecording()
    written = write_static_html(meshcat, path)
    return HtmlExport(path=os.path.abspath(path), size_bytes=written, frames=len(frame_times),
                      fps=fps)


def _scene(model: str, options: ModelOptions | None):
    """The export's arm and its ghost in one plant with a scene graph, finalized: the
    builder, the plant, the scene graph and the two arms' model instances."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    arms = add_arm(plant, model, options).instances
    ghosts = add_arm(plant, model, options, scope=GHOST_PREFIX).instances
    plant.Finalize()
    for instance in ghosts:
        _make_translucent(plant, scene_graph, instance)
    return builder, plant, scene_graph, arms, ghosts


def check_html_geometry(model: str, options: ModelOptions | None = None) -> None:
    """Loads the geometry an export of ``model`` draws, as the export does (the arm and its
    ghost, in a scene graph, a Context made), so that a run with ``--html`` refuses before
    the work, not after it.

    Raises:
        ValueError: one line naming the model and what Drake refuses in its geometry.
    """
    try:
        builder, *_ = _scene(model, options)
        builder.Build().CreateDefaultContext()
    except ValueError as error:
        raise ValueError(f"--html: {error}") from None
    except RuntimeError as error:
        first = str(error).strip().splitlines()[0] if str(error).strip() else "RuntimeError"
        raise ValueError(f"--html: Drake cannot load the geometry of {model!r}: "
                         f"{first[:200]}") from None


def _moving(plant, instances):
    """The one of ``instances`` whose joints move (a description may hold a second, empty
    model)."""
    moving = [i for i in instances if plant.num_positions(i) > 0]
    if len(moving) != 1:
        raise ValueError("the animation needs a model whose moving joints are in one model "
                         f"instance; got {len(moving)}")
    return moving[0]


def _swept_points(plant, context, arm, ghost, q, q_desired, samples: int = 40) -> np.ndarray:
    """The bodies' origins [m] of the arm and its ghost at up to ``samples`` frames of the
    run."""
    points = []
    for k in np.unique(np.linspace(0, len(q) - 1, samples).astype(int)):
        plant.SetPositions(context, arm, q[k])
        plant.SetPositions(context, ghost, q_desired[k])
        for instance in (arm, ghost):
            for index in plant.GetBodyIndices(instance):
                points.append(plant.EvalBodyPoseInWorld(context, plant.get_body(index))
                              .translation())
    return np.array(points)


def camera_pose(points) -> tuple[list[float], list[float]]:
    """A camera looking at the centre of ``points`` [m] (rows) from far enough to hold them
    all: from above for a flat (planar) arm, from the front and above otherwise."""
    points = np.asarray(points, dtype=float)
    low, high = points.min(axis=0), points.max(axis=0)
    target = (low + high) / 2.0
    radius = max(float(np.max(np.linalg.norm(points - target, axis=1))), 0.15)
    flat = (high[2] - low[2]) < 0.2 * max(high[0] - low[0], high[1] - low[1], 1e-9)
    direction = np.array([0.0, -0.5, 1.0]) if flat else np.array([1.0, -1.3, 0.7])
    camera = target + (2.6 if flat else 1.9) * radius * direction / np.linalg.norm(direction)
    return camera.tolist(), target.tolist()


def _make_translucent(plant, scene_graph, instance) -> None:
    """Recolours ``instance``'s visuals (before any visualizer has initialised, so SceneGraph's
    warning about late property changes does not apply and is silenced)."""
    with _drake_log_level(logging.ERROR):
        _recolour(plant, scene_graph, instance)


def _recolour(plant, scene_graph, instance) -> None:
    inspector = scene_graph.model_inspector()
    for body_index in plant.GetBodyIndices(instance):
        for geometry in plant.GetVisualGeometriesForBody(plant.get_body(body_index)):
            properties = IllustrationProperties(inspector.GetIllustrationProperties(geometry))
            properties.UpdateProperty("phong", "diffuse", GHOST_RGBA)
            scene_graph.AssignRole(plant.get_source_id(), geometry, properties,
                                   RoleAssign.kReplace)


def _add_saturation_markers(meshcat, plant, arm, radius: float) -> list[str]:
    """A red disc of ``radius`` [m] at each actuated joint, attached to its child link,
    hidden at first."""
    paths = []
    prefix = model_path(plant.GetModelInstanceName(arm))
    for actuator_index in plant.GetJointActuatorIndices(arm):
        joint = plant.get_joint_actuator(actuator_index).joint()
        path = f"{prefix}/{joint.child_body().name()}/saturated_{joint.name()}"
        meshcat.SetObject(path, Cylinder(radius, 0.8 * radius), SATURATION_RGBA)
        meshcat.SetTransform(path, RigidTransform(
            joint.frame_on_child().GetFixedPoseInBodyFrame().translation()))
        meshcat.SetProperty(path, "visible", False)
        paths.append(path)
    return paths


def _resample(t, values, times) -> np.ndarray:
    return np.column_stack([np.interp(times, t, values[:, i]) for i in range(values.shape[1])])


def _saturated_per_frame(t, tau, limits, frame_times, fps) -> np.ndarray:
    """Per frame and joint: was |tau_i| at its limit at any sample within the frame?"""
    at_limit = np.abs(tau) >= np.asarray(limits, dtype=float) * (1.0 - 1e-9)
    frame_of_sample = np.clip(np.rint(t * fps).astype(int), 0, len(frame_times) - 1)
    out = np.zeros((len(frame_times), tau.shape[1]), dtype=bool)
    for joint in range(tau.shape[1]):
        np.logical_or.at(out[:, joint], frame_of_sample, at_limit[:, joint])
    return out
