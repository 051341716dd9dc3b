"""The registry of controllers: a controller is one ``ControllerSpec``, registered once.

Everything the rest of the package asks about a controller is in its spec: how to build it
from a scenario, whether its ``control`` is an acceleration (then ``tau = M_hat(q) u`` is
applied), its label and place in tables, the scenario field that holds its block, how to
unpack the outputs that a run logs, its sign-switch counts, the section VI hardware figures
when the paper has them, and the coordinates in which its gains are tuned. ``compare``,
``robustness``, ``sweep``, ``tune``, the reports and the command line all iterate the
registry, so a new controller is one ``register_controller`` call (docs/contributing.md)::

    register_controller(ControllerSpec(
        name="computed-torque", label="computed-torque PD", make=make_my_controller,
        control_is_acceleration=True))
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from pydrake.systems.framework import Context, LeafSystem

from satrise_drake.assembly.gain_space import adaptive_gain_space, pid_gain_space
from satrise_drake.systems.adaptive_bounded import (
    AdaptiveBoundedTorqueController,
    feedback_amplitude_available,
)
from satrise_drake.systems.pid_antiwindup import PidAntiWindupController
from satrise_drake.systems.saturated_rise import SaturatedRiseController
from satrise_drake.systems.trajectory import DesiredTrajectory

if TYPE_CHECKING:
    from satrise_drake.assembly.gain_space import GainSpace
    from satrise_drake.assembly.scenario import Scenario


def _as_logged(port: str, data: np.ndarray, num_joints: int) -> dict[str, np.ndarray]:
    """The default unpacking of a logged controller output: the array under its port's name."""
    return {port: data}


@dataclass(frozen=True)
class ControllerSpec:
    """Everything the package asks about one controller (see the module docstring)."""

    # Its name in the registry, on the command line and in result files.
    name: str
    # Its name in tables and figures.
    label: str
    # Builds the (not yet added) LeafSystem from a validated scenario; raises ValueError to
    # refuse the scenario (the robustness matrix reports that and goes on).
    make: Callable[[Scenario], LeafSystem]
    # True if its "control" output is an acceleration (then tau = M_hat(q) u is applied).
    control_is_acceleration: bool
    description: str = ""
    # Its place in tables and figures (ascending): section VI's panels a) PID 10,
    # b) adaptive 20, c) saturated RISE 30.
    order: int = 100
    # The Scenario field that holds its block (a dataclass with ``validate(num_joints)``),
    # which load_scenario checks, gains files may set and ``tune`` writes; None if none.
    scenario_field: str | None = None
    # ``unpack(port, data, n)``: the arrays a logged output (samples x size) becomes in a
    # Run, by name (default: the port's name).
    unpack: Callable[[str, np.ndarray, int], dict[str, np.ndarray]] = _as_logged
    # ``switch_counts(system, context)``: sign switches per joint, or None (no sign).
    switch_counts: Callable[[LeafSystem, Context], list[int]] | None = None
    # Section VI's hardware figures, {"rms_error_deg": (j1, j2), "rms_torque_nm": (j1, j2)}.
    paper_hardware: dict | None = None
    # ``gain_space(scenario, speed)``: the fair coordinates ``tune`` searches; None if its
    # gains are not tuned.
    gain_space: Callable[[Scenario, str], GainSpace] | None = None


_REGISTRY: dict[str, ControllerSpec] = {}


def register_controller(spec: ControllerSpec) -> ControllerSpec:
    """Adds ``spec`` to the registry (a name can be registered once); returns it."""
    if spec.name in _REGISTRY:
        raise ValueError(f"controller {spec.name!r} is registered already")
    _REGISTRY[spec.name] = spec
    return spec


def unregister_controller(name: str) -> None:
    """Removes a registered controller (for tests and notebooks that register their own)."""
    controller_spec(name)
    del _REGISTRY[name]


def registered_controllers() -> list[ControllerSpec]:
    """Every registered controller, in table order."""
    return sorted(_REGISTRY.values(), key=lambda spec: (spec.order, spec.name))


def controller_names() -> list[str]:
    """The registered controllers' names, in table order."""
    return [spec.name for spec in registered_controllers()]


def controller_spec(name: str) -> ControllerSpec:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; choose from "
                         f"{', '.join(controller_names())}") from None


def controller_label(name: str) -> str:
    """The label of a registered controller; the name itself for any other."""
    spec = _REGISTRY.get(name)
    return spec.label if spec else name


def tunable_controllers() -> list[str]:
    """The registered controllers whose gains ``tune`` searches."""
    return [spec.name for spec in registered_controllers() if spec.gain_space is not None]


def gain_space(scenario: Scenario, controller: str, speed: str = "rise") -> GainSpace:
    """The fair search box of ``controller``'s gains on ``scenario`` (its spec's
    ``gain_space``).

    Raises:
        ValueError: the controller is unknown or its gains are not searched.
    """
    spec = controller_spec(controller)
    if spec.gain_space is None:
        raise ValueError(f"gains of {controller!r} are not searched (searchable: "
                         f"{', '.join(tunable_controllers())})")
    return spec.gain_space(scenario, speed)


# ----- the three controllers of section VI ---------------------------------------------


def _make_saturated_rise(scenario: Scenario) -> SaturatedRiseController:
    config = scenario.saturated_rise
    return SaturatedRiseController(
        config.gains,
        projection=config.projection,
        sign_mode=config.sign_mode,
        initial_e_f=config.initial_e_f or None,
        initial_v=config.initial_v or None,
        period=scenario.control_period_s,
    )


def _unpack_rise(port: str, data: np.ndarray, n: int) -> dict[str, np.ndarray]:
    """``signals`` is ``[e1, e2, Tanh(e_f), Tanh(v)]``; e1 a run has already."""
    if port == "signals":
        return {"e2": data[:, n:2 * n], "tanh_e_f": data[:, 2 * n:3 * n], "tanh_v": data[:, 3 * n:]}
    return {port: data}


def _make_pid(scenario: Scenario) -> PidAntiWindupController:
    return PidAntiWindupController(scenario.pid_antiwindup, scenario.torque_limits_nm,
                                   period=scenario.control_period_s)


def _rescaled_adaptive_gains(gains, scale, limits, bounds):
    """The adaptive design for a model ``scale`` times the arm's inertia: the box of
    (p1, p2, p3) scaled, and the feedback amplitudes ``kp + kv`` set again to what the
    a-priori bound leaves under the limits (as the tuning did), with the same split and the
    same slopes ``kp lambda_p``, ``kv lambda_v`` near zero."""
    factors = np.array([scale] * 3 + [1.0, 1.0])
    lower, upper = np.asarray(gains.theta_lower) * factors, np.asarray(gains.theta_upper) * factors
    amplitude = np.asarray(gains.kp) + np.asarray(gains.kv)
    available = np.minimum(amplitude, feedback_amplitude_available(
        limits, bounds[1], bounds[2], lower, upper))
    if np.any(available <= 0):
        raise ValueError(f"controller 'adaptive-bounded': with controller_inertia_scale {scale:g} "
                         "the feedforward alone exceeds the torque limits")
    ratio = available / amplitude
    kp, kv = np.asarray(gains.kp) * ratio, np.asarray(gains.kv) * ratio
    return dataclasses.replace(
        gains, kp=list(kp), kv=list(kv),
        lambda_p=list(np.asarray(gains.lambda_p) / ratio),
        lambda_v=list(np.asarray(gains.lambda_v) / ratio),
        theta_lower=list(lower), theta_upper=list(upper),
        theta_initial=list(np.asarray(gains.theta_initial) * factors) if gains.theta_initial else [])


def _make_adaptive(scenario: Scenario) -> AdaptiveBoundedTorqueController:
    if len(scenario.initial_position_deg) != 2:
        raise ValueError("controller 'adaptive-bounded' has the planar two-link regressor; "
                         f"the scenario has {len(scenario.initial_position_deg)} joints")
    bounds = DesiredTrajectory(scenario.trajectory).derivative_bounds(scenario.duration_s)
    gains = scenario.adaptive_bounded
    if scenario.controller_inertia_scale != 1.0:
        gains = _rescaled_adaptive_gains(gains, scenario.controller_inertia_scale,
                                         np.asarray(scenario.torque_limits_nm), bounds)
    return AdaptiveBoundedTorqueController(
        gains, scenario.torque_limits_nm,
        desired_velocity_bound=bounds[1], desired_acceleration_bound=bounds[2],
        period=scenario.control_period_s)


register_controller(ControllerSpec(
    name="pid-antiwindup", label="PID with anti-windup", make=_make_pid,
    control_is_acceleration=False, order=10, scenario_field="pid_antiwindup",
    description="PID with conditional-integration anti-windup [37]",
    paper_hardware={"rms_error_deg": (8.3857, 1.4096), "rms_torque_nm": (14.5630, 1.8732)},
    gain_space=pid_gain_space,
))
register_controller(ControllerSpec(
    name="adaptive-bounded", label="adaptive bounded-torque", make=_make_adaptive,
    control_is_acceleration=False, order=20, scenario_field="adaptive_bounded",
    description="adaptive full-state feedback with a-priori torque bound (after [25])",
    paper_hardware={"rms_error_deg": (3.8232, 1.6537), "rms_torque_nm": (14.9367, 1.2360)},
    gain_space=adaptive_gain_space,
))
register_controller(ControllerSpec(
    name="saturated-rise", label="saturated RISE", make=_make_saturated_rise,
    control_is_acceleration=True, order=30, scenario_field="saturated_rise",
    description="saturated RISE, eqs. (11), (12), with tau = M_hat(q) u",
    unpack=_unpack_rise,
    switch_counts=lambda system, context: system.switch_counts(context).tolist(),
    paper_hardware={"rms_error_deg": (0.1607, 0.2889), "rms_torque_nm": (14.3363, 1.1883)},
))
