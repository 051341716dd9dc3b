"""Loop margins as files: margins.json, margins.md, bode.png, nyquist.png."""

from __future__ import annotations

import math
import os

import numpy as np

from satrise_drake.assembly.registry import controller_label
from satrise_drake.outputs.files import atomic_output_dir, write_json
from satrise_drake.runs.margins import MarginsResult, frequency_grid

MARGINS_FILES = ("margins.json", "margins.md", "bode.png", "nyquist.png")


def _number(value: float) -> float | None:
    """JSON has no infinities: None stands for "none" (no crossover)."""
    return float(value) if math.isfinite(value) else None


def _clean(value):
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    if isinstance(value, float):
        return _number(value)
    return value


def margins_document(result: MarginsResult) -> dict:
    """margins.json: the summary per channel and every point's figures."""
    def points(r: MarginsResult):
        return [{"time_s": t, "stable": stable,
                 "channels": {c: {"crossover_rad_s": m.crossover_rad_s,
                                  "phase_margin_deg": m.phase_margin_deg,
                                  "gain_margin_up_db": m.gain_margin_up_db,
                                  "gain_margin_down_db": m.gain_margin_down_db}
                              for c, m in zip(r.channels, row)}}
                for t, stable, row in zip(r.times, r.stable, r.margins)]

    document = {
        "scenario": result.scenario, "controller": result.controller,
        "break_at": result.break_at, "control_period_s": result.period,
        "without_friction": result.without_friction,
        "summary": result.summary(), "points": points(result),
    }
    if result.continuous is not None:
        document["continuous_counterpart"] = {"summary": result.continuous.summary(),
                                              "points": points(result.continuous)}
    return _clean(document)


def _format(value: float, digits: int = 1) -> str:
    return "none" if not math.isfinite(value) else f"{value:.{digits}f}"


def margins_markdown(result: MarginsResult) -> str:
    where = {"torque": "the plant's torque input",
             "control": "the controller's output (before the inertia shaping)",
             "state": "the measured state"}[result.break_at]
    kind = (f"sampled at {result.period * 1e3:g} ms (the map of one period)" if result.period
            else "continuous")
    lines = [
        f"# Loop margins: {controller_label(result.controller)}, `{result.scenario}`", "",
        f"The loop broken at {where}, one channel at a time (the others closed), linearised "
        f"at {len(result.times)} points of the steady state ({result.times[0]:.2f} to "
        f"{result.times[-1]:.2f} s, one period of the desired trajectory); {kind}"
        + ("; without the arm's friction" if result.without_friction else "")
        + ". The encoder's rounding and the noise are not in the linear loop.", "",
        (f"The linear loop, all channels closed, is stable at {sum(result.stable)} of "
        f"{len(result.stable)} points."), "",
        ("| channel | phase margin, worst / median [deg] | crossover, median (range) [rad/s] | "
        "gain margin up / down, worst [dB] |"),
        "|---|---|---|---|",
    ]
    for row in result.summary():
        wc = row["crossover_rad_s"]
        lines.append(
            f"| {row['channel']} | {_format(row['phase_margin_deg']['worst'])} / "
            f"{_format(row['phase_margin_deg']['median'])} | {_format(wc['median'])} "
            f"({_format(wc['min'])} to {_format(wc['max'])}) | "
            f"{_format(row['gain_margin_up_db']['worst'])} / "
            f"{_format(row['gain_margin_down_db']['worst'])} |")
    if result.continuous is not None:
        lines += ["", "## What the sampled chain costs", "",
                  ("The same loop in continuous time (no control period, no sensors), and the "
                  "phase the sampled chain (hold, velocity difference, filter) takes at its "
                  "crossover (medians over the points):"), "",
                  ("| channel | phase margin, continuous / sampled [deg] | crossover [rad/s] | "
                  "phase lost [deg] | as a delay [ms] |"), "|---|---|---|---|---|"]
        for row in result.summary():
            lines.append(
                f"| {row['channel']} | {_format(row['continuous_phase_margin_deg'])} / "
                f"{_format(row['phase_margin_deg']['median'])} | "
                f"{_format(row['continuous_crossover_rad_s'])} | "
                f"{_format(row['delay_phase_deg'])} | {_format(row['delay_ms'], 2)} |")
    lines += ["", ("Gain margin up: how much more loop gain before instability; down (<= 0): "
              "how much less (the double integrator and the law's integrators make the loop "
              "conditionally stable). Figures: [bode.png](bode.png), "
              "[nyquist.png](nyquist.png)."), ""]
    return "\n".join(lines)


def _responses(result: MarginsResult, channel: int, omega: np.ndarray) -> list[np.ndarray]:
    return [np.asarray(result.loop(k, channel)(
        np.exp(1j * omega * result.period) if result.period else 1j * omega)).reshape(-1)
        for k in range(len(result.times))]


def _phase_deg(response: np.ndarray) -> np.ndarray:
    """The angle [deg] in (-360, 0], the line broken where it wraps (a sharp resonance
    turns the phase faster than any grid follows, so no unwrapping is trusted)."""
    phase = np.degrees(np.angle(response))
    phase = np.where(phase > 0, phase - 360.0, phase)
    jumps = np.flatnonzero(np.abs(np.diff(phase)) > 180.0)
    return np.insert(phase, jumps + 1, np.nan), jumps


def plot_bode(result: MarginsResult, path: str) -> None:
    import matplotlib.pyplot as plt

    omega = frequency_grid(result.period, 600)
    channels = len(result.channels)
    fig, axes = plt.subplots(2, channels, figsize=(4.2 * channels, 6), sharex=True,
                             squeeze=False)
    for i in range(channels):
        crossovers = result.column(i, "crossover_rad_s")
        crossover = float(np.nanmedian(crossovers)) if np.isfinite(crossovers).any() else math.nan
        curves = [(result, "C0", f"{len(result.times)} points")]
        if result.continuous is not None:
            curves.append((result.continuous, "C1", "continuous counterpart"))
        for source, color, name in curves:
            for k, response in enumerate(_responses(source, i, omega)):
                axes[0, i].semilogx(omega, 20 * np.log10(np.abs(response)), color=color,
                                    lw=0.7, alpha=0.6, label=name if k == 0 else None)
                phase, jumps = _phase_deg(response)
                axes[1, i].semilogx(np.insert(omega, jumps + 1, np.nan), phase, color=color,
                                    lw=0.7, alpha=0.6)
        for ax in axes[:, i]:
            if math.isfinite(crossover):
                ax.axvline(crossover, color="0.5", ls=":", lw=0.8)
            ax.grid(True, which="both", lw=0.3)
        axes[0, i].axhline(0.0, color="0.3", lw=0.6)
        axes[1, i].axhline(-180.0, color="0.3", lw=0.6)
        axes[1, i].set_ylim(-360, 0)
        axes[0, i].set_title(result.channels[i])
        axes[1, i].set_xlabel("frequency [rad/s]")
    axes[0, 0].set_ylabel("|L| [dB]")
    axes[1, 0].set_ylabel("angle L, in (-360, 0] [deg]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Return ratio at {result.break_at}: {controller_label(result.controller)}, "
                 f"{result.scenario}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_nyquist(result: MarginsResult, path: str) -> None:
    import matplotlib.pyplot as plt

    omega = frequency_grid(result.period, 3000)
    channels = len(result.channels)
    fig, axes = plt.subplots(1, channels, figsize=(4.2 * channels, 4.2), squeeze=False)
    circle = np.exp(1j * np.linspace(0, 2 * np.pi, 200))
    for i in range(channels):
        ax = axes[0, i]
        for k, response in enumerate(_responses(result, i, omega)):
            shown = np.abs(response) < 4  # the part near -1 that decides the margins
            ax.plot(np.where(shown, response.real, np.nan), np.where(shown, response.imag,
                                                                     np.nan),
                    color="C0", lw=0.7, alpha=0.6)
        ax.plot(circle.real, circle.imag, color="0.6", lw=0.6, ls="--")
        ax.plot([-1], [0], "r+", ms=10)
        ax.set_xlim(-2.5, 1.0)
        ax.set_ylim(-2.0, 2.0)
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3)
        ax.set_title(result.channels[i])
        ax.set_xlabel("Re L")
    axes[0, 0].set_ylabel("Im L")
    fig.suptitle("Nyquist, |L| < 4 (the unit circle dashed, -1 marked)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_margins(result: MarginsResult, out_dir: str) -> dict[str, str]:
    """Writes ``MARGINS_FILES`` into ``out_dir`` (replaced whole)."""
    with atomic_output_dir(out_dir, final_file="margins.json") as staging:
        with open(os.path.join(staging, "margins.md"), "w") as f:
            f.write(margins_markdown(result))
        plot_bode(result, os.path.join(staging, "bode.png"))
        plot_nyquist(result, os.path.join(staging, "nyquist.png"))
        write_json(os.path.join(staging, "margins.json"), margins_document(result))
    return {name: os.path.join(os.path.abspath(out_dir), name) for name in MARGINS_FILES}
