"""Bounds on effort: what one command may ask of the machine before it starts.

Every bound is checked before any work, with one line naming the field and the bound. The
two a user could mean on purpose are overridable on the command line: the simulated time
per run (``--max-duration``) and the runs of one study (``--max-runs``).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Limits:
    """The bounds in force (``LIMITS``; the command line raises the overridable ones)."""

    # Simulated time of one run [s] (--max-duration).
    duration_s: float = 3600.0
    # Runs of one sweep or region map (--max-runs).
    study_runs: int = 100_000
    # Bytes of a scenario, case, sweep or gains file read.
    file_bytes: int = 1_000_000
    # Shortest sample period of the logs and of a sampled controller [s] (100 kHz).
    min_period_s: float = 1e-5
    # Samples one run's logs may hold (duration / log period).
    log_samples: int = 2_000_000
    # Shortest largest-step and switch resolution of the integrator [s].
    min_step_s: float = 1e-6
    # Frames per second of a Meshcat export.
    fps: float = 1000.0
    # Wall-clock time a paced run may take (duration / target_realtime_rate) [s]: a run is
    # paced to at most this, like its simulated time (--max-duration).
    paced_wall_s: float = 3600.0
    # Log samples the steady state must hold at least (its figures come from them).
    steady_samples: int = 10
    # |initial position| [deg] and |initial velocity| [deg/s]: beyond, nothing is physical
    # and the errors' squares overflow.
    max_angle_deg: float = 1e6
    max_rate_deg_s: float = 1e6
    # Animation time a screenshot may play before its picture [s].
    screenshot_s: float = 3600.0


LIMITS = Limits()


def check_duration(duration_s: float, what: str = "duration") -> float:
    """``duration_s`` if within ``LIMITS.duration_s``."""
    if duration_s > LIMITS.duration_s:
        raise ValueError(f"{what} {duration_s:g} s is above the limit of {LIMITS.duration_s:g} s "
                         "(raise it with --max-duration)")
    return duration_s


def check_runs(runs: int, what: str = "the study") -> int:
    """``runs`` if within ``LIMITS.study_runs``."""
    if runs > LIMITS.study_runs:
        raise ValueError(f"{what} has {runs:,} runs, above the limit of {LIMITS.study_runs:,} "
                         "(raise it with --max-runs)")
    return runs
