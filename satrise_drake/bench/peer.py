"""The peer of the benchmark: the paper's closed loop as one numpy right-hand side for
``scipy.integrate.solve_ivp``, the script a user without this package would write.

The same equations as the Drake diagram of the paper scenario with the saturated RISE law:

- plant (31) with the planar two-link model (``assembly.arm.TwoLinkParameters``):
  ``M(q) q'' + V_m(q, q') q' + F(q') = tau``, ``M = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]]``,
  ``V_m = [[-p3 s2 q2', -p3 s2 (q1' + q2')], [p3 s2 q1', 0]]``, with p1, p2, p3 from the URDF;
- friction ``F(q') = g1 (tanh(g2 q') - tanh(g3 q')) + g4 tanh(g5 q') + g6 q'`` (section VI);
- the law in the coordinates ``s_f = Tanh(e_f)``, ``s_v = Tanh(v)``: eqs. (5), (6), (8) and (12)
  divided by their ``Cosh^2`` factors, with ``sgn(e2)`` evaluated inside the right-hand side
  and the derivatives projected onto ``[-1, 1]``; ``u = gamma1 s_v``, eq. (11);
- inertia shaping ``tau = M(q) u`` (footnote 9) and the torque limits.

State ``y = [q, q', s_f, s_v]`` (8 numbers). Nothing here imports the package's systems: only
the scenario's numbers are shared, so a disagreement with the Drake diagram is a bug in one of
the two (tests/test_bench.py checks the right-hand sides against each other).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from satrise_drake.assembly.arm import load_arm, two_link_parameters
from satrise_drake.assembly.registry import DEFAULT_CONTROLLER
from satrise_drake.assembly.scenario import Scenario


@dataclass
class PeerResult:
    """One solve_ivp run of the peer."""

    t: np.ndarray  # the output grid [s]
    e1: np.ndarray  # (len(t), 2) [rad]
    wall_time_s: float
    steps: int  # accepted steps
    derivative_evaluations: int
    sign_switches: list[int]  # sign changes of e2_i between accepted steps


class PaperLoopRhs:
    """``y' = f(t, y)`` of the paper's closed loop (see the module docstring)."""

    def __init__(self, scenario: Scenario):
        p = two_link_parameters(load_arm(scenario.model))
        self.p1, self.p2, self.p3 = p.p1, p.p2, p.p3
        f = scenario.friction.arrays()
        self.g1, self.g2, self.g3 = f["stribeck_nm"], f["stribeck_fast_s_per_rad"], f["stribeck_slow_s_per_rad"]
        self.g4, self.g5, self.g6 = f["coulomb_nm"], f["coulomb_sharpness_s_per_rad"], f["viscous_nm_s_per_rad"]
        g = scenario.controllers[DEFAULT_CONTROLLER].gains.arrays()
        self.alpha1, self.alpha2, self.alpha3 = g["alpha1"], g["alpha2"], g["alpha3"]
        self.gamma1, self.gamma2, self.beta = g["gamma1"], g["gamma2"], g["beta"]
        self.tau_max = np.asarray(scenario.torque_limits_nm, dtype=float)
        tr = scenario.trajectory.arrays()
        self.offset, self.amplitude = np.radians(tr["offset_deg"]), np.radians(tr["amplitude_deg"])
        self.omega, self.ramp = tr["frequency_rad_s"], tr["ramp_per_s3"]

    def desired(self, t: float):
        """q_d and q_d' of section VI."""
        s, c = np.sin(self.omega * t), np.cos(self.omega * t)
        h = np.exp(-self.ramp * t ** 3)
        f0 = self.offset + self.amplitude * s
        return f0 * (1 - h), self.amplitude * self.omega * c * (1 - h) + f0 * 3 * self.ramp * t * t * h

    def errors(self, t: float, y: np.ndarray):
        """e1, eq. (5), and e2, eq. (6)."""
        qd, qd_dot = self.desired(t)
        e1 = qd - y[0:2]
        e2 = qd_dot - y[2:4] + self.alpha1 * np.tanh(e1) + y[4:6]
        return e1, e2

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        q2, dq1, dq2 = y[1], y[2], y[3]
        s_f, s_v = y[4:6], y[6:8]
        e1, e2 = self.errors(t, y)
        tanh_e1 = np.tanh(e1)
        ds_f = -self.gamma1 * e2 + tanh_e1 - self.gamma2 * s_f
        ds_v = (self.alpha2 * np.tanh(e2) + self.alpha3 * e2 + self.beta * np.sign(e2)
                - self.alpha1 * (1 - tanh_e1 ** 2) * e2 + self.gamma2 * e2)
        s = np.concatenate([s_f, s_v])
        ds = np.concatenate([ds_f, ds_v])
        ds[((s >= 1.0) & (ds > 0)) | ((s <= -1.0) & (ds < 0))] = 0.0
        c2, s2 = np.cos(q2), np.sin(q2)
        m = np.array([[self.p1 + 2 * self.p3 * c2, self.p2 + self.p3 * c2],
                      [self.p2 + self.p3 * c2, self.p2]])
        u = self.gamma1 * np.clip(s_v, -1.0, 1.0)
        tau = np.clip(m @ u, -self.tau_max, self.tau_max)
        dq = y[2:4]
        coriolis = self.p3 * s2 * np.array([-dq2 * dq1 - (dq1 + dq2) * dq2, dq1 * dq1])
        friction = (self.g1 * (np.tanh(self.g2 * dq) - np.tanh(self.g3 * dq))
                    + self.g4 * np.tanh(self.g5 * dq) + self.g6 * dq)
        ddq = np.linalg.solve(m, tau - coriolis - friction)
        return np.concatenate([dq, ddq, ds])


def initial_state(scenario: Scenario) -> np.ndarray:
    """``[q(0), q'(0), 0, 0, 0, 0]``: e_f(0) = v(0) = 0 (section VI)."""
    return np.concatenate([np.radians(scenario.initial_position_deg),
                           np.radians(scenario.initial_velocity_deg_s), np.zeros(4)])


def run_peer(scenario: Scenario, *, rtol: float, atol: float, duration_s: float | None = None,
             method: str = "RK45", output_period_s: float = 1e-3,
             max_step_s: float = np.inf) -> PeerResult:
    """Integrates the peer with ``solve_ivp`` and samples e1 on the output grid."""
    from scipy.integrate import solve_ivp  # the peer's own dependency (extra "bench")

    rhs = PaperLoopRhs(scenario)
    duration = scenario.duration_s if duration_s is None else duration_s
    grid = np.arange(0.0, duration + 0.5 * output_period_s, output_period_s)
    start = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, duration), initial_state(scenario), method=method,
                         rtol=rtol, atol=atol, dense_output=True, max_step=max_step_s)
    wall = time.perf_counter() - start
    if not solution.success:
        raise RuntimeError(f"the peer's solve_ivp ({method}, rtol {rtol:g}) failed at "
                           f"t = {solution.t[-1]:.6g} s: {solution.message}")
    y = solution.sol(grid)
    e1 = np.array([rhs.errors(t, y[:, k])[0] for k, t in enumerate(grid)])
    e2_steps = np.array([rhs.errors(t, solution.y[:, k])[1] for k, t in enumerate(solution.t)])
    signs = np.sign(e2_steps)
    switches = [int(np.count_nonzero(np.diff(signs[:, i][signs[:, i] != 0]))) for i in range(2)]
    return PeerResult(t=grid, e1=e1, wall_time_s=wall, steps=len(solution.t) - 1,
                      derivative_evaluations=int(solution.nfev), sign_switches=switches)
