"""A run is plain data: recorded arrays and a summary. Nothing re-simulates to draw."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Summary:
    """The figures of ``summary.json``; angles in degrees, torques in N m, per joint."""

    controller: str
    scenario: str
    duration_s: float
    steady_state_from_s: float
    # Steady-state RMS of e1 = q_d - q (section VI).
    rms_error_deg: list[float]
    # Steady-state RMS of the applied (saturated) torque.
    rms_torque_nm: list[float]
    # Largest |tau| over the whole run.
    max_abs_torque_nm: list[float]
    # |e1| at the end of the run.
    final_abs_error_deg: list[float]
    # Sign switches of each e2_i (saturated RISE), None for a controller without a sign.
    sign_switch_events: list[int] | None
    wall_time_s: float
    # Simulated seconds per wall-clock second.
    real_time_factor: float
    # False if any recorded signal or state went non-finite (the run then stopped early).
    all_finite: bool
    # Largest |u| over the run (the controller's output: an acceleration for the saturated
    # RISE law, bounded by gamma1; a torque for the baselines).
    max_abs_control: list[float] = field(default_factory=list)
    # Each joint limit of the model the arm crossed (position or speed), one line each with
    # the first time and the extreme value; empty: none.
    limits_crossed: list[str] = field(default_factory=list)
    # The joints' names, in the order of every per-joint figure.
    joint_names: list[str] = field(default_factory=list)
    # What the simulated plant is not of the description (a mimic coupling dropped, a
    # transmission's reduction or a friction attribute Drake ignores...), one line each.
    model_notes: list[str] = field(default_factory=list)
    # How the run was integrated (``runs.integration.Integration``: the scheme, whether the
    # scenario's or one chosen for a stiff arm, and why); empty for a driven run.
    integration: dict = field(default_factory=dict)
    # Per joint, the fraction of the steady state with the law at its bound (|u_i| >= 0.99
    # gamma1_i): a joint held there is not tracking by feedback; empty without a bound.
    saturated_fraction: list[float] = field(default_factory=list)

    def to_dict(self) -> dict:
        """Plain data for JSON; a figure that could not be formed (NaN, e.g. the steady-state
        RMS of a run shorter than ``steady_state_from_s``) becomes None (null)."""
        def clean(value):
            if isinstance(value, float) and math.isnan(value):
                return None
            if isinstance(value, list):
                return [clean(v) for v in value]
            return value
        return {key: clean(value) for key, value in dataclasses.asdict(self).items()}


@dataclass
class Run:
    """Recorded signals of one simulation (SI units: rad, rad/s, N m) and its summary."""

    summary: Summary
    # Sample times [s].
    t: np.ndarray
    # Arrays of shape (samples, n) or (samples, k), by name (see ``ARRAY_DOC``).
    arrays: dict[str, np.ndarray]
    # Integrator statistics (steps, derivative evaluations, ...).
    stats: dict[str, float] = field(default_factory=dict)
    # Why the run stopped early, if it did.
    failure: str | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.t if name == "t" else self.arrays[name]

    def to_npz_dict(self) -> dict[str, np.ndarray]:
        out = {"t": self.t}
        out.update(self.arrays)
        return out


ARRAY_DOC = {
    "t": "sample times [s]",
    "q": "joint positions [rad]",
    "qdot": "joint velocities [rad/s]",
    "q_desired": "desired positions q_d [rad]",
    "qdot_desired": "desired velocities [rad/s]",
    "e1": "tracking error q_d - q, eq. (5) [rad]",
    "u": "controller output (acceleration u of eq. (11) [rad/s^2], or torque) before shaping",
    "tau": "applied, saturated torque [N m]",
    "q_measured": "positions as the controller measured them [rad] (noise, encoder counts)",
    "qdot_measured": "velocities as the controller measured them [rad/s] (estimate if set)",
    "e2": "filtered error, eq. (6) [rad/s]",
    "tanh_e_f": "controller state Tanh(e_f), eq. (8)",
    "tanh_v": "controller state Tanh(v), eq. (12); u = gamma1 tanh_v",
    "integral": "PID integrator state z [rad s]",
    "theta_hat": "adaptive parameter estimates (p1, p2, p3, f_d1, f_d2)",
}
