"""The registries: a controller is one ``ControllerSpec``, a sensor one ``SensorSpec``.

Everything the package asks of a controller or a sensor is in its spec, so general code names
none: ``compare``, ``robustness``, ``margins``, the studies, the reports and the command line
iterate the registries. A spec is registered once, by its own module; the shipped ones are
the modules listed in ``assembly/controllers/__init__.py`` and ``assembly/sensors/__init__.py``
(docs/contributing.md)::

    SPEC = register_controller(ControllerSpec(
        name="computed-torque", label="computed-torque PD", config_type=ComputedTorqueConfig,
        make=make_computed_torque, control_is_acceleration=True))

A scenario holds a controller's block under ``controllers.NAME`` and a sensor's under
``sensors.NAME`` (each block an instance of the spec's ``config_type``, a dataclass with
``validate(num_joints)``); a scenario states only the blocks of what it runs.

This module knows nothing of scenarios beyond these callables' signatures.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.systems.framework import Context, LeafSystem, System

# The registries sit beneath the scenarios (a scenario's blocks are looked up here), so a
# spec's callables take a scenario (``assembly.scenario.Scenario``) typed as this.
Scenario = Any

# The controller a command runs when none is named.
DEFAULT_CONTROLLER = "saturated-rise"


def _as_logged(port: str, data: np.ndarray, num_joints: int) -> dict[str, np.ndarray]:
    """The default unpacking of a logged controller output: the array under its port's name."""
    return {port: data}


def _applies_to_any(scenario: Scenario) -> str | None:
    return None


@dataclass(frozen=True)
class ControllerSpec:
    """Everything the package asks of one controller.

    A spec crosses to Dask workers by pickle (a study's task carries the spec of the
    controller it runs, so a controller registered only in the parent runs on the workers),
    so its callables are module-level functions.
    """

    # Its name in the registry, on the command line, in scenario and result files.
    name: str
    # Its name in tables and figures.
    label: str
    # ``make(scenario, block)``: the (not yet added) LeafSystem, from a resolved scenario and
    # the controller's validated block; raises ValueError to refuse the scenario.
    make: Callable[[Scenario, Any], LeafSystem]
    # True if its "control" output is an acceleration (then tau = M_hat(q) u is applied).
    control_is_acceleration: bool
    # The dataclass of its scenario block (``controllers.NAME``), with
    # ``validate(num_joints)``; None if it takes none.
    config_type: type | None = None
    description: str = ""
    # Its place in tables and figures (ascending): section VI's panels a) PID 10,
    # b) adaptive 20, c) saturated RISE 30.
    order: int = 100
    # ``applies_to(scenario)``: why it cannot control the scenario's arm (one line), or None.
    applies_to: Callable[[Scenario], str | None] = _applies_to_any
    # ``fair_config(scenario)``: the block to use when the scenario has none (a rule that
    # makes the comparison fair), or None to use the block's defaults.
    fair_config: Callable[[Scenario], Any] | None = None
    # ``unpack(port, data, n)``: the arrays a logged output (samples x size) becomes in a
    # Run, by name (default: the port's name).
    unpack: Callable[[str, np.ndarray, int], dict[str, np.ndarray]] = _as_logged
    # ``switch_counts(system, context)``: sign switches per joint, or None (no sign).
    switch_counts: Callable[[LeafSystem, Context], list[int]] | None = None
    # Section VI's hardware figures, {"rms_error_deg": (j1, j2), "rms_torque_nm": (j1, j2)}.
    paper_hardware: dict | None = None
    # ``gain_space(scenario, speed)``: the fair coordinates ``tune`` searches; None if its
    # gains are not tuned.
    gain_space: Callable[[Scenario, str], Any] | None = None
    # ``control_bound(block)``: the bound its control output keeps a priori, per joint
    # (``|control_i| <= bound_i``), or None where it has none.
    control_bound: Callable[[Any], Any] | None = None


@dataclass(frozen=True)
class SensorSpec:
    """Everything the package asks of one sensor of the measurement chain (between the plant's
    state and the controllers' ``estimated_state``)."""

    # Its name in the registry and its scenario block's key (``sensors.NAME``).
    name: str
    # The dataclass of its scenario block, with ``validate(num_joints, control_period_s)``.
    config_type: type
    # ``make(block, num_joints, control_period_s)``: the (not yet added) system, with a
    # ``state`` input and output ``[q, q']`` and their getters.
    make: Callable[[Any, int, float], System]
    # Its place in the chain, from the plant (ascending).
    order: int
    # True for a disturbance of the measurement (rounding, noise, a fault): left out of the
    # linear loop of ``margins``. False for dynamics (a velocity estimator), which stay in.
    disturbance: bool
    # True if it needs a sampled loop (``control_period_s > 0``); such sensors are also
    # left out of a sampled scenario's continuous counterpart.
    sampled_only: bool = True
    description: str = ""


_CONTROLLERS: dict[str, ControllerSpec] = {}
_SENSORS: dict[str, SensorSpec] = {}


def _register(registry: dict, spec, kind: str):
    if not isinstance(spec.name, str) or not spec.name or spec.name != spec.name.strip():
        raise ValueError(f"a {kind}'s name must be a non-empty string; got {spec.name!r}")
    if spec.name in registry:
        raise ValueError(f"{kind} {spec.name!r} is registered already")
    registry[spec.name] = spec
    return spec


def register_controller(spec: ControllerSpec) -> ControllerSpec:
    """Adds ``spec`` to the registry (a name can be registered once); returns it."""
    if not isinstance(spec, ControllerSpec):
        raise ValueError(f"register_controller takes a ControllerSpec; got {type(spec).__name__}")
    return _register(_CONTROLLERS, spec, "controller")


def register_sensor(spec: SensorSpec) -> SensorSpec:
    """Adds ``spec`` to the sensor registry (a name can be registered once); returns it."""
    if not isinstance(spec, SensorSpec):
        raise ValueError(f"register_sensor takes a SensorSpec; got {type(spec).__name__}")
    return _register(_SENSORS, spec, "sensor")


def unregister_controller(name: str) -> None:
    """Removes a registered controller (for tests and notebooks that register their own)."""
    del _CONTROLLERS[controller_spec(name).name]


def unregister_sensor(name: str) -> None:
    """Removes a registered sensor."""
    del _SENSORS[sensor_spec(name).name]


def ensure_registered(spec: ControllerSpec | SensorSpec) -> None:
    """Registers ``spec`` unless a spec of its name is registered (a Dask worker receiving a
    task of a controller or sensor that its parent registered)."""
    registry = _CONTROLLERS if isinstance(spec, ControllerSpec) else _SENSORS
    registry.setdefault(spec.name, spec)


def registered_controllers() -> list[ControllerSpec]:
    """Every registered controller, in table order."""
    return sorted(_CONTROLLERS.values(), key=lambda spec: (spec.order, spec.name))


def registered_sensors() -> list[SensorSpec]:
    """Every registered sensor, in chain order (from the plant)."""
    return sorted(_SENSORS.values(), key=lambda spec: (spec.order, spec.name))


def controller_names() -> list[str]:
    """The registered controllers' names, in table order."""
    return [spec.name for spec in registered_controllers()]


def sensor_names() -> list[str]:
    """The registered sensors' names, in chain order."""
    return [spec.name for spec in registered_sensors()]


def _lookup(registry: dict, name, kind: str):
    try:
        return registry[name]
    except (KeyError, TypeError):
        names = [spec.name for spec in sorted(registry.values(), key=lambda s: (s.order, s.name))]
        raise ValueError(f"unknown {kind} {name!r}; choose from {', '.join(names)}") from None


def controller_spec(name: str) -> ControllerSpec:
    """The spec of a registered controller.

    Raises:
        ValueError: one line naming the unknown name and the registered ones.
    """
    return _lookup(_CONTROLLERS, name, "controller")


def sensor_spec(name: str) -> SensorSpec:
    """The spec of a registered sensor.

    Raises:
        ValueError: one line naming the unknown name and the registered ones.
    """
    return _lookup(_SENSORS, name, "sensor")


def controller_label(name: str) -> str:
    """The label of a registered controller; the name itself for any other."""
    spec = _CONTROLLERS.get(name)
    return spec.label if spec else name


def tunable_controllers() -> list[str]:
    """The registered controllers whose gains ``tune`` searches."""
    return [spec.name for spec in registered_controllers() if spec.gain_space is not None]


def gain_space(scenario: Scenario, controller: str, speed: str = "rise"):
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
