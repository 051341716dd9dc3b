"""Fair gains: the coordinates in which the baselines' gains are searched, and the loop-speed
bound that makes a comparison fair (docs/comparison.md, "Fair gains").

"Each controller was tuned to achieve the best possible performance, given the saturation
bounds." In an ideal simulation any baseline improves with more gain without end, so gains
are searched at equal loop speed: each joint's linearised closed loop may be no faster than
the saturated RISE law's with the scenario's gains (the largest ``|pole|`` of its loop,
linearised from the scenario's Drake diagram by ``joint_poles``), or, with
``speed="hardware"``, than half the 1 kHz rate. A controller's own module maps its search
coordinates to its gains (a ``GainSpace`` subclass) with ``m_i``, the arm's effective inertia
of joint i (``effective_inertia``).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.experiment import (
    build_experiment,
    set_context,
    structure_key,
    with_controller_block,
)
from satrise_drake.assembly.linearization import linear_scenario, linearize
from satrise_drake.assembly.registry import DEFAULT_CONTROLLER
from satrise_drake.assembly.scenario import Scenario
from satrise_drake.assembly.torque_budget import configuration_range
from satrise_drake.assembly.viscous import viscous_poles
from satrise_drake.systems.inertia_shaping import inertia_free_positions

HARDWARE_SPEED_RAD_S = 500.0  # 0.5 / T at the hardware's 1 kHz
SPEEDS = ("rise", "hardware")  # the loop-speed bounds of ``loop_speed_bound``
# The inertia is searched over a grid of this many points per free coordinate while the grid
# stays below GRID_LIMIT points; over that many seeded draws otherwise.
GRID_POINTS, GRID_LIMIT = 73, 10_000


def effective_inertia(scenario: Scenario) -> np.ndarray:
    """``min_q 1 / (M^-1(q))_ii``: the inertia joint i feels with the other joints free, the
    minimum over the arm's configurations: while few coordinates matter, a grid of
    ``GRID_POINTS`` per coordinate over its position limits, or a full turn where it has
    none (a planar two-link arm: exactly q2 over a turn); else over the configurations the
    trajectory's range spans (``assembly.torque_budget.configuration_range``), not the whole
    limits: there the inertia varies far more (a Panda's joint 3 by 70 times against 9 along
    its trajectory), and a fixed-gain loop set for an inertia the arm never has is unstable
    at the ones it has (a PID's ``m (s + w)^3`` needs the actual inertia below 9 m)."""
    plant = scenario.load_arm()
    context = plant.CreateDefaultContext()
    n = plant.num_velocities()
    lower = np.where(np.isfinite(plant.GetPositionLowerLimits()), plant.GetPositionLowerLimits(),
                     -np.pi)
    upper = np.where(np.isfinite(plant.GetPositionUpperLimits()), plant.GetPositionUpperLimits(),
                     np.pi)
    free = inertia_free_positions(plant)
    if GRID_POINTS ** len(free) <= GRID_LIMIT:
        axes = [np.linspace(lower[k], upper[k], GRID_POINTS) for k in free]
        points = list(itertools.product(*axes))
    else:
        points = configuration_range(scenario).points[:, free]
    worst = np.full(n, np.inf)
    q = np.zeros(plant.num_positions())
    for point in points:
        q[free] = point
        plant.SetPositions(context, q)
        worst = np.minimum(worst, 1.0 / np.diag(np.linalg.inv(plant.CalcMassMatrix(context))))
    return worst


def joint_poles(scenario: Scenario, controller: str = DEFAULT_CONTROLLER) -> list[np.ndarray]:
    """Per joint, the poles of ``scenario``'s closed loop linearised at rest on the desired
    trajectory's start (``e = 0``, the law's states 0), without friction, sensors, payload,
    disturbance or model mismatch, in continuous time (``linear_scenario(nominal=True)``):
    the loop the gains set.

    There the arm is decoupled (``tau = M(q) u`` with ``u = 0`` and ``q' = 0``): each
    joint's error obeys ``e1'' = -u_i`` (``- a_i e1'`` with the description's joint damping,
    ``assembly.viscous``), and for the saturated RISE law these are the roots of
    ``linearized_error_poles`` (eqs. (6), (8), (11), (12) linearised), here taken from the
    Drake diagram itself. Each pole is assigned to a joint by its eigenvector: the pairs of
    largest weight first, each joint taking as many poles as it has states.
    """
    rest = linear_scenario(with_controller_block(scenario, controller), nominal=True)
    key = structure_key(rest, controller)
    if key not in _POLES:
        _POLES[key] = _joint_poles(rest, controller)
        while len(_POLES) > POLES_KEPT:
            _POLES.pop(next(iter(_POLES)))
    return [poles.copy() for poles in _POLES[key]]


# joint_poles of the last few loops (a pure function of the loop's structure: the fair rule
# of every case of a study is formed once).
POLES_KEPT = 16
_POLES: dict[str, list[np.ndarray]] = {}


def _joint_poles(rest: Scenario, controller: str) -> list[np.ndarray]:
    n = rest.num_joints
    experiment = build_experiment(rest, controller, log=False, break_at="torque")
    context = experiment.diagram.CreateDefaultContext()
    set_context(experiment, context, rest)
    model = linearize(experiment.diagram, context)
    m = model.D.shape[0]
    closed = model.A + model.B @ np.linalg.solve(np.eye(m) - model.D, model.C)
    values, vectors = np.linalg.eig(closed)
    # Each state's joint: the plant's q_i and q'_i, and the law's per-joint states (its
    # state vector holds n entries per quantity), by their index modulo n.
    joint_of = np.array([int(name[name.rindex("[") + 1: -1]) % n for name in model.states])
    weight = np.zeros((len(values), n))
    for k, joint in enumerate(joint_of):
        weight[:, joint] += np.abs(vectors[k, :])
    capacity = np.bincount(joint_of, minlength=n)
    per_joint = [[] for _ in range(n)]
    taken = np.zeros(len(values), dtype=bool)
    for flat in np.argsort(-weight, axis=None):
        pole, joint = divmod(int(flat), n)
        if not taken[pole] and len(per_joint[joint]) < capacity[joint]:
            per_joint[joint].append(values[pole])
            taken[pole] = True
    return [np.array(poles) for poles in per_joint]


def loop_speed_bound(scenario: Scenario, speed: str = "rise") -> np.ndarray:
    """Per joint, the fastest closed loop a baseline may have [rad/s]: the saturated RISE
    loop's (``"rise"``, ``joint_poles``: its largest magnitude, less a real pole that the
    joint's own viscous terms set, near ``-a_i``, which no gain moves) or half the 1 kHz
    rate (``"hardware"``)."""
    if speed == "rise":
        poles = joint_poles(scenario)
        viscous = viscous_poles(scenario)
        speeds = []
        for p, a in zip(poles, viscous):
            own = (np.abs(p.imag) < 1e-9 * np.abs(p)) & (np.abs(p + a) < 0.25 * a)
            kept = p[~own] if a > 0 and np.any(~own) else p
            speeds.append(float(np.abs(kept).max()))
        return np.array(speeds)
    if speed == "hardware":
        return np.full(scenario.num_joints, HARDWARE_SPEED_RAD_S)
    raise ValueError(f"speed must be one of {', '.join(SPEEDS)}; got {speed!r}")


@dataclass
class GainSpace:
    """A box of search coordinates ``x`` and the map from ``x`` to a controller's gains
    (a subclass per controller writes ``_gains`` and, for the trial tables, ``columns``)."""

    controller: str
    names: list[str]
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    inertia: np.ndarray
    w_max: np.ndarray

    def gains(self, x):
        """The gains at ``x`` (clipped onto the box)."""
        return self._gains(np.clip(np.asarray(x, dtype=float), self.lower, self.upper))

    def _gains(self, x: np.ndarray):
        raise NotImplementedError

    def columns(self, gains) -> dict[str, float]:
        """The searched gains as flat columns ``name[i]`` (a trial table's)."""
        raise NotImplementedError


def per_joint_names(names: list[str], n: int) -> list[str]:
    """``name [i]`` for each name and joint, name by name (a box's coordinate names)."""
    return [f"{name} [{i}]" for name in names for i in range(n)]
