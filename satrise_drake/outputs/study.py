"""Outputs of the studies: the run table (Parquet, or CSV without pyarrow), the sweep
report and its figures, the region-of-attraction map."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from satrise_drake.assembly.registry import controller_label
from satrise_drake.outputs.files import atomic_output_dir


def table_format() -> str:
    """``parquet`` when pyarrow is importable, else ``csv``."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return "csv"
    return "parquet"


def write_table(rows: list[dict], folder: Path, stem: str) -> Path:
    """Writes ``rows`` (same keys each) to ``folder/stem.parquet`` or ``.csv``; the path."""
    columns = list(rows[0]) if rows else []
    for row in rows:
        for key in row:
            if key not in columns:
                columns.append(key)
    if table_format() == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        data = {c: [row.get(c) for row in rows] for c in columns}
        path = folder / f"{stem}.parquet"
        pq.write_table(pa.table(data), path)
        return path
    path = folder / f"{stem}.csv"
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    return path


def read_table(path: Path) -> list[dict]:
    """The rows of a table written by ``write_table``."""
    path = Path(path)
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        return pq.read_table(path).to_pylist()
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return [{k: _parse(v) for k, v in row.items()} for row in rows]


def _parse(text: str):
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def sweep_markdown(rows: list[dict], config, limits, table: Path, wall_s: float,
                   workers: int | None, missing: int = 0, drawn: tuple = ()) -> str:
    """The sweep report: what varied, and per controller the spread of the steady-state error
    and the worst-case torque; ``missing``: runs that never finished (an interrupted sweep);
    ``drawn``: the figures drawn."""
    controllers = list(dict.fromkeys(row["controller"] for row in rows))
    lines = [
        "# Sweep",
        "",
        (f"Base scenario `{config.base}`, {len(rows)} runs "
         f"({len(rows) // max(len(controllers), 1)} cases x {len(controllers)} controllers), "
         f"seed {config.seed}; table `{table.name}`. {wall_s:.0f} s wall"
         + (f" on {workers} workers" if workers else "")
         + f" ({60 * len(rows) / max(wall_s, 1e-9):.1f} runs per minute)."),
        "",
    ]
    if missing:
        lines += [(f"**Interrupted: {missing} runs of {len(rows) + missing} did not finish**; "
                  "the table and these figures hold the ones that did."), ""]
    lines += [
        "Varied: " + ("; ".join(_describe(p) for p in config.parameters) or "nothing") + ".",
        "",
        ("Steady-state RMS error summed over joints [deg] over the runs that finished (`ok`), "
         "its median per joint, and the largest torque of any run against the limits:"),
        "",
        ("| controller | ok | non-finite | failed | median | 90th percentile | worst | "
         "median per joint [deg] | worst torque per joint [N m] | limits [N m] | "
         "all within limits |"),
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in controllers:
        mine = [r for r in rows if r["controller"] == name]
        ok = [r for r in mine if r["status"] == "ok"]
        errors = np.array([r["rms_error_sum_deg"] for r in ok], dtype=float)
        errors = errors[np.isfinite(errors)]
        torque_keys = sorted(k for k in mine[0] if k.startswith("max_abs_torque_nm["))
        worst = [np.nanmax([r[k] for r in mine]) if ok else math.nan for k in torque_keys]
        stats = ([f"{np.median(errors):.4f}", f"{np.percentile(errors, 90):.4f}",
                  f"{errors.max():.4f}"] if errors.size else ["-"] * 3)
        joints = [np.array([r[f"rms_error_deg[{j}]"] for r in ok], dtype=float)
                  for j in range(len(torque_keys))]
        per_joint = ", ".join(f"{np.median(e[np.isfinite(e)]):.4f}" if np.isfinite(e).any()
                              else "-" for e in joints)
        lines.append(
            f"| {controller_label(name)} | {len(ok)} | {sum(r['status'] == 'non-finite' for r in mine)} | "
            f"{sum(r['status'] == 'failed' for r in mine)} | " + " | ".join(stats) + " | "
            + per_joint + " | " + ", ".join(f"{w:.1f}" for w in worst) + " | "
            + ", ".join(f"{v:g}" for v in limits) + " | "
            + f"{all(r['within_limits'] for r in ok)} |")
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["", "Runs that did not finish:", ""]
        lines += [f"- run {r['run']} ({controller_label(r['controller'])}): {r['status']}: {r['message']}"
                  for r in failed[:20]]
        if len(failed) > 20:
            lines.append(f"- ... and {len(failed) - 20} more (see the table)")
    lines.append("")
    for name, caption in (("error_distribution.png", "error distribution"),
                          ("worst_torque.png", "worst torque")):
        lines.append(f"![{caption}]({name})" if name in drawn
                     else f"(No {caption} figure: no run finished with figures to draw.)")
    lines.append("")
    return "\n".join(lines)


def _describe(parameter) -> str:
    for kind in ("values", "uniform", "loguniform", "normal"):
        spec = getattr(parameter, kind)
        if spec:
            verb = "scaled by" if parameter.scale else "="
            return f"`{parameter.path}` {verb} {kind} {list(spec)}"
    return f"`{parameter.path}`"


def sweep_figures(rows: list[dict], limits, folder: Path) -> tuple[str, ...]:
    """``error_distribution.png`` (per controller, log scale) and ``worst_torque.png``, each
    drawn from the runs that have its figures (none drawn where none has); the names
    drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = list(dict.fromkeys(row["controller"] for row in rows))
    drawn = []
    panels = [("summed over joints", "rms_error_sum_deg")] + [
        (f"joint {j + 1}", f"rms_error_deg[{j}]") for j in range(len(limits))]
    data = {title: [_positive([r.get(key, np.nan) for r in rows
                               if r["controller"] == name and r["status"] == "ok"])
                    for name in controllers] for title, key in panels}
    if any(d.size for d in data[panels[0][0]]):
        _error_distribution(controllers, data, folder / "error_distribution.png", plt)
        drawn.append("error_distribution.png")
    torques = np.array([[r.get(f"max_abs_torque_nm[{j}]", np.nan) for j in range(len(limits))]
                        for r in rows], dtype=float)
    if torques.size and np.isfinite(torques).any():
        _worst_torque(rows, controllers, limits, folder / "worst_torque.png", plt)
        drawn.append("worst_torque.png")
    return tuple(drawn)


def _positive(values) -> np.ndarray:
    e = np.array(values, dtype=float)
    return e[np.isfinite(e) & (e > 0)]


def _error_distribution(controllers, data: dict, path: Path, plt) -> None:
    """One panel per figure of merit (the sum, then each joint), a box per controller."""
    fig, axes = plt.subplots(1, len(data), figsize=(4.2 * len(data), 4), squeeze=False)
    for ax, (title, values) in zip(axes[0], data.items()):
        ax.boxplot([d if d.size else [np.nan] for d in values], showfliers=True)
        ax.set_xticks(range(1, len(controllers) + 1), [controller_label(c) for c in controllers],
                      rotation=20, ha="right", fontsize=8)
        for i, d in enumerate(values, start=1):
            ax.plot(np.full(d.size, i) + np.linspace(-0.15, 0.15, d.size), d, ".", alpha=0.5,
                    ms=4)
        ax.set_yscale("log")
        ax.set_title(title, fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[0, 0].set_ylabel("steady-state RMS error [deg]")
    fig.suptitle("Distribution over the sweep", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _worst_torque(rows, controllers, limits, path: Path, plt) -> None:
    n = len(limits)
    fig, axes = plt.subplots(1, n, figsize=(3.5 * n, 3.5), squeeze=False)
    for j in range(n):
        ax = axes[0, j]
        worst = [np.nanmax([r[f"max_abs_torque_nm[{j}]"] for r in rows if r["controller"] == c]
                           or [np.nan]) for c in controllers]
        ax.bar(range(len(controllers)), worst, color="tab:blue")
        ax.axhline(limits[j], color="tab:red", lw=1.5, label="limit")
        ax.set_xticks(range(len(controllers)), [controller_label(c) for c in controllers], rotation=20,
                      ha="right", fontsize=8)
        ax.set_title(f"joint {j + 1}: worst |torque| [N m]")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def region_figure(rows: list[dict], path: Path, *, title: str, threshold_deg: float,
                  steady_state_from_s: float, marked_offset_deg, offsets) -> None:
    """The region map on the grid ``offsets`` [deg]: one cell per initial offset, green
    converged, red not, grey failed, white not run (an interrupted map); the scenario's own
    initial offset (the paper's initial condition) marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    offsets = list(offsets)
    k = len(offsets)
    grid = np.full((k, k), 3.0)  # rows: joint 2 offset, columns: joint 1 offset
    for r in rows:
        grid[r["j"], r["i"]] = (0.0 if r["converged"] else 1.0) if r["status"] == "ok" else 2.0
    step = offsets[1] - offsets[0]
    extent = (offsets[0] - step / 2, offsets[-1] + step / 2, offsets[0] - step / 2,
              offsets[-1] + step / 2)
    fig, ax = plt.subplots(figsize=(5.2, 5))
    ax.imshow(grid, origin="lower", extent=extent, vmin=0, vmax=3,
              cmap=ListedColormap(["#4caf50", "#e53935", "#9e9e9e", "#ffffff"]))
    ax.plot(*marked_offset_deg, marker="*", color="k", ms=14, mfc="gold", ls="none")
    ax.set_xlabel("q1(0) - q_d1(0) [deg]")
    ax.set_ylabel("q2(0) - q_d2(0) [deg]")
    ticks = np.arange(-720, 721, 360) if offsets[-1] >= 720 else offsets
    ax.set_xticks(ticks)
    ax.set_yticks(ticks)
    converged = int(sum(r["converged"] for r in rows))
    ax.set_title(f"{title}: {converged} of {len(rows)} converge", fontsize=10)
    ax.legend(handles=[Patch(color="#4caf50", label=f"RMS error < {threshold_deg:g} deg "
                                                     f"over t >= {steady_state_from_s:g} s"),
                       Patch(color="#e53935", label="not converged"),
                       Patch(color="#9e9e9e", label="failed"),
                       plt.Line2D([], [], marker="*", color="k", mfc="gold", ls="none", ms=10,
                                  label="the scenario's initial condition")],
              loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def region_markdown(rows: list[dict], controller: str, scenario_name: str, threshold_deg: float,
                    steady_state_from_s: float, table: Path, marked_offset_deg, offsets) -> str:
    offsets = [float(o) for o in offsets]
    by_cell = {(r["i"], r["j"]): r for r in rows}
    lines = [f"# Region of attraction: {controller_label(controller)}, scenario `{scenario_name}`", "",
             (f"{len(rows)} runs on a {len(offsets)} x {len(offsets)} grid of initial offsets"
              + (f" ({len(offsets) ** 2 - len(rows)} not run: interrupted)"
                 if len(rows) < len(offsets) ** 2 else "") + "; "
              f"converged: {sum(r['converged'] for r in rows)} (every joint's RMS error over "
              f"t >= {steady_state_from_s:g} s below {threshold_deg:g} deg: converged by then); "
              f"table `{table.name}`. Rows: joint 2's "
              "offset, columns: joint 1's; `+` converged, `-` not, `x` failed, `?` not run; the "
              "scenario's "
              f"initial offset is ({', '.join(f'{o:g}' for o in marked_offset_deg)})."), "",
             "| q2 \\ q1 [deg] | " + " | ".join(f"{o:g}" for o in offsets) + " |",
             "|---" * (len(offsets) + 1) + "|"]
    for j in reversed(range(len(offsets))):
        cells = []
        for i in range(len(offsets)):
            r = by_cell.get((i, j))
            cells.append("?" if r is None else "x" if r["status"] != "ok"
                         else "+" if r["converged"] else "-")
        lines.append(f"| {offsets[j]:g} | " + " | ".join(cells) + " |")
    lines += ["", "![region](region.png)", ""]
    return "\n".join(lines)


def write_sweep(rows, config, limits, out_dir: str, wall_s: float, workers,
                missing: int = 0) -> Path:
    """``runs.parquet`` (or ``.csv``), ``sweep.md`` and the figures that can be drawn, as one
    folder; ``missing``: runs of an interrupted sweep that never finished."""
    with atomic_output_dir(out_dir, final_file="sweep.md") as staging:
        folder = Path(staging)
        table = write_table(rows, folder, "runs")
        drawn = sweep_figures(rows, limits, folder)
        (folder / "sweep.md").write_text(sweep_markdown(rows, config, limits, table, wall_s,
                                                        workers, missing, drawn))
    return Path(out_dir) / table.name


def write_tune(result, out_dir: str) -> Path:
    """``history.parquet`` (or ``.csv``), ``tune.md``, ``history.png`` and, if the search ran
    to its end and some trial was feasible, ``gains.yaml``, of a ``studies.tune.TuneResult``,
    as one folder; the path of ``gains.yaml``, or of ``tune.md`` without one (an
    interrupted search's best is not the search's result)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pydrake.common.yaml import yaml_dump

    with atomic_output_dir(out_dir, final_file="tune.md") as staging:
        folder = Path(staging)
        table = write_table(result.trials, folder, "history")
        values = np.array([t["value"] for t in result.trials], dtype=float)
        feasible = np.array([t["feasible"] for t in result.trials], dtype=bool)
        lines = [f"# Tuning {controller_label(result.controller)}", "",
                 (f"{len(result.trials)} trials ({int(feasible.sum())} feasible); loop speed at "
                  f"most {', '.join(f'{w:.2f}' for w in result.space.w_max)} rad/s; history "
                  f"`{table.name}`."), ""]
        if result.missing:
            lines += [(f"**Interrupted ({result.interrupted}): {result.missing} trials did not "
                      "run.**"), ""]
        if feasible.any():
            fig, ax = plt.subplots(figsize=(6, 3.5))
            trials = np.arange(len(values))
            ax.plot(trials[feasible], values[feasible], ".", label="trial")
            best = np.minimum.accumulate(np.where(feasible, values, np.inf))
            ax.plot(trials, best, "-", label="best so far")
            ax.set_yscale("log")
            ax.set_xlabel("trial")
            ax.set_ylabel("summed steady-state RMS error [deg]")
            ax.legend()
            ax.grid(True, alpha=0.3)
            fig.tight_layout()
            fig.savefig(folder / "history.png", dpi=120)
            plt.close(fig)
            gains = result.gains_document()
            block = "\n".join(f"  {k}: [{', '.join(f'{v:.6g}' for v in vs)}]"
                              for k, vs in gains[result.controller].items())
            where = ("the best trial so far (no `gains.yaml`: the search did not finish)"
                     if result.missing else "`gains.yaml`")
            lines += [(f"Best summed steady-state RMS error {result.best_value:.5f} deg, "
                      f"{where}:"), "", "```yaml", f"{result.controller}:", block, "```", "",
                      "![history](history.png)", ""]
            if not result.missing:
                (folder / "gains.yaml").write_text(
                    f"# satrise-drake tune: best of {len(result.trials)} trials: summed "
                    f"steady-state RMS error {result.best_value:.5f} deg\n" + yaml_dump(gains))
        else:
            lines += [("No trial was feasible (every run failed, went non-finite or left the "
                      "limits; the table says why): no `gains.yaml`."), ""]
        (folder / "tune.md").write_text("\n".join(lines))
    final = "gains.yaml" if feasible.any() and not result.missing else "tune.md"
    return Path(out_dir) / final


def write_region(rows, controller, scenario_name, threshold_deg, steady_state_from_s,
                 out_dir: str, marked_offset_deg, offsets) -> Path:
    """``region.parquet`` (or ``.csv``), ``region.png``, ``region.md`` (last); the map marks
    ``marked_offset_deg`` (the scenario's own initial offset)."""
    with atomic_output_dir(out_dir, final_file="region.md") as staging:
        folder = Path(staging)
        table = write_table(rows, folder, "region")
        region_figure(rows, folder / "region.png", title=controller_label(controller),
                      threshold_deg=threshold_deg, steady_state_from_s=steady_state_from_s,
                      marked_offset_deg=marked_offset_deg, offsets=offsets)
        (folder / "region.md").write_text(region_markdown(rows, controller, scenario_name,
                                                          threshold_deg, steady_state_from_s,
                                                          table, marked_offset_deg, offsets))
    return Path(out_dir) / "region.md"
