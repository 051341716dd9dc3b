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
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from satrise_drake.assembly.arm import resolve_model_path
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
                    fps: float = DEFAULT_FPS, meshcat: Meshcat | None = None) -> HtmlExport:
    """Replays ``run`` on ``model`` (URDF) with the q_d ghost and saturation markers; writes
    a standalone HTML animation to ``path``.

    Args:
        run: a recorded run (``simulate``).
        model: the URDF of the simulated arm.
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
            return export_run_html(run, model, path, torque_limits_nm, fps=fps, meshcat=session)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    urdf = resolve_model_path(model)
    arm = Parser(plant).AddModels(urdf)[0]
    ghost = Parser(plant, GHOST_PREFIX).AddModels(urdf)[0]
    plant.Finalize()
    _make_translucent(plant, scene_graph, ghost)
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / fps))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    visualizer_context = visualizer.GetMyContextFromRoot(context)

    meshcat.Delete()
    meshcat.SetProperty("/Axes", "visible", False)
    meshcat.SetCameraPose(camera_in_world=[0.2, -0.55, 1.0], target_in_world=[0.2, 0.0, 0.0])
    t_end = float(run.t[-1])
    frame_times = np.arange(0.0, t_end + 0.5 / fps, 1.0 / fps)
    q = _resample(run.t, run["q"], frame_times)
    q_desired = _resample(run.t, run["q_desired"], frame_times)
    saturated = _saturated_per_frame(run.t, run["tau"], torque_limits_nm, frame_times, fps)

    visualizer.StartRecording(set_transforms_while_recording=False)
    for k, t in enumerate(frame_times):
        context.SetTime(t)
        plant.SetPositions(plant_context, arm, q[k])
        plant.SetPositions(plant_context, ghost, q_desired[k])
        visualizer.ForcedPublish(visualizer_context)
    visualizer.StopRecording()
    animation = visualizer.get_mutable_recording()

    markers = _add_saturation_markers(meshcat, plant, arm)
    for joint, marker in enumerate(markers):
        previous = None
        for k, t in enumerate(frame_times):
            value = bool(saturated[k, joint])
            if value != previous:
                animation.SetProperty(animation.frame(t), marker, "visible", value)
                previous = value
    visualizer.PublishRecording()
    size = write_static_html(meshcat, path)
    return HtmlExport(path=os.path.abspath(path), size_bytes=size, frames=len(frame_times),
                      fps=fps)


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


def _add_saturation_markers(meshcat, plant, arm) -> list[str]:
    """A red disc at each actuated joint, attached to its child link, hidden at first."""
    paths = []
    prefix = model_path(plant.GetModelInstanceName(arm))
    for actuator_index in plant.GetJointActuatorIndices(arm):
        joint = plant.get_joint_actuator(actuator_index).joint()
        path = f"{prefix}/{joint.child_body().name()}/saturated_{joint.name()}"
        meshcat.SetObject(path, Cylinder(0.085, 0.07), SATURATION_RGBA)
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
