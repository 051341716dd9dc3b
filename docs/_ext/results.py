"""Sphinx extension ``results``: the documentation's measured numbers, read from stored results.

Every measured table and number of the pages comes from a results file committed under
``docs/results/`` (the JSON, YAML and Parquet files the package's commands write). Two
constructs, both checked by ``tests/test_docs_results.py`` and by the build itself (which runs
with warnings as errors):

``{results-table} KIND FILE [FILE ...]``
    A table built from the files by the function ``TABLES[KIND]``, followed by a line naming
    the files and the commands that regenerate them (from ``docs/results/manifest.yaml``).
    Nothing in such a table is typed by hand.

``{res}`SHOWN <REFERENCE>```
    A number in the prose: the page shows ``SHOWN``, and the build fails unless ``SHOWN`` is
    the value of ``REFERENCE`` at the precision shown (``0.0010`` matches 0.00104835, ``25``
    matches 24.9). ``REFERENCE`` is arithmetic (``+ - * /``, parentheses, numbers,
    ``median max min mean count quantile``) over references ``ALIAS:PATH``: ``ALIAS`` is a
    results file declared in the page's front matter (``results: {cmp:
    compare/comparison.json}``), ``PATH`` a dotted path into it
    (``controllers.saturated-rise.rms_error_deg.0``) or, for a table, a column with filters
    (``rms_error_sum_deg|controller=saturated-rise``, a list of values).

So a number in the prose is typed once, by the writer who interprets it, and is held to its
file: when a rerun changes the file, the build and the test name every sentence to revisit.
"""

from __future__ import annotations

import ast
import json
import math
import operator
import re
import statistics
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import yaml

DOCS = Path(__file__).resolve().parents[1]
RESULTS = DOCS / "results"
MANIFEST = RESULTS / "manifest.yaml"

ROLE = re.compile(r"\{res\}`([^`<]+?)\s*<([^`>]+)>`")
TABLE = re.compile(r"^```\{results-table\}\s+(\S+)\s+(.+?)\s*$", re.MULTILINE)
REFERENCE = re.compile(r"([A-Za-z_][\w-]*):([\w.\-\[\]]+(?:\|[\w.\-\[\]]+=[\w.\-]+)*)")
NUMBER = re.compile(r"^[-+]?(\d[\d,]*)(\.\d+)?(?:[eE]([-+]?\d+))?$")


# --- Reading the results files ------------------------------------------------------------

@cache
def load(relative: str):
    """A results file under ``docs/results``: JSON or YAML as parsed, Parquet as a list of
    row mappings."""
    path = RESULTS / relative
    if not path.is_file():
        raise ValueError(f"no results file '{relative}' under docs/results")
    if path.suffix == ".json":
        return json.loads(path.read_text())
    if path.suffix in (".yaml", ".yml"):
        return yaml.safe_load(path.read_text())
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        return pq.read_table(path).to_pylist()
    raise ValueError(f"'{relative}': not a results file (JSON, YAML or Parquet)")


def lookup(data, path: str):
    """``data`` at a dotted path; on a table (a list of rows), the column ``path`` of the
    rows that pass the ``|key=value`` filters, as a list."""
    column, *filters = path.split("|")
    if isinstance(data, list) and data and isinstance(data[0], dict) and column in data[0]:
        rows = data
        for f in filters:
            key, value = f.split("=", 1)
            rows = [r for r in rows if str(r.get(key)) == value]
        if not rows:
            raise ValueError(f"no rows pass the filters of '{path}'")
        return [r[column] for r in rows]
    if filters:
        raise ValueError(f"filters apply to tables only: '{path}'")
    value = data
    for part in column.split("."):
        if isinstance(value, list):
            try:
                value = value[int(part)]
            except (ValueError, IndexError):
                raise ValueError(f"'{part}' of '{path}' is not an index of its list") from None
        elif isinstance(value, dict) and part in value:
            value = value[part]
        else:
            raise ValueError(f"no '{part}' in '{path}'")
    return value


def manifest() -> dict[str, str]:
    return yaml.safe_load(MANIFEST.read_text())


def command_for(relative: str) -> str:
    """The command that regenerates a results file (the manifest's longest matching folder)."""
    entries = manifest()
    best = max((k for k in entries if relative == k or relative.startswith(k.rstrip("/") + "/")),
               key=len, default=None)
    if best is None:
        raise ValueError(f"'{relative}' has no entry in docs/results/manifest.yaml")
    return entries[best]


# --- Numbers in the prose -----------------------------------------------------------------

def _quantile(values, q):
    values = sorted(values)
    position = (len(values) - 1) * q
    low, high = math.floor(position), math.ceil(position)
    return values[low] + (values[high] - values[low]) * (position - low)


FUNCTIONS = {"median": statistics.median, "mean": statistics.fmean, "max": max, "min": min,
             "count": len, "quantile": _quantile, "abs": abs}
OPERATORS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
             ast.Div: operator.truediv, ast.USub: operator.neg}


def evaluate(expression: str, aliases: dict[str, str]) -> float:
    """The value of a reference expression (see the module's docstring)."""
    values = {}

    def substitute(match):
        alias, path = match.groups()
        if alias not in aliases:
            raise ValueError(f"'{alias}' is not a results file of this page "
                             f"(front matter 'results:' has {sorted(aliases)})")
        name = f"_r{len(values)}"
        values[name] = lookup(load(aliases[alias]), path)
        return name

    text = REFERENCE.sub(substitute, expression)

    def run(node):
        if isinstance(node, ast.Expression):
            return run(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return node.value
        if isinstance(node, ast.Name) and node.id in values:
            return values[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in OPERATORS:
            return OPERATORS[type(node.op)](run(node.left), run(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in OPERATORS:
            return OPERATORS[type(node.op)](run(node.operand))
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id in FUNCTIONS and not node.keywords):
            return FUNCTIONS[node.func.id](*[run(a) for a in node.args])
        raise ValueError(f"'{expression}': only numbers, references, + - * / and "
                         f"{', '.join(FUNCTIONS)} are allowed")

    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        raise ValueError(f"'{expression}' is not an expression") from None
    value = run(tree)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"'{expression}' is not a number (got {type(value).__name__})")
    return float(value)


def shown_matches(shown: str, value: float) -> bool:
    """Whether ``shown`` is ``value`` at the precision shown (half a unit of its last digit)."""
    match = NUMBER.match(shown.strip())
    if not match:
        raise ValueError(f"'{shown}' is not a number")
    decimals = len(match.group(2) or ".") - 1
    exponent = int(match.group(3) or 0)
    typed = float(shown.replace(",", ""))
    tolerance = 0.5 * 10.0 ** (exponent - decimals)
    return abs(typed - value) <= tolerance * (1 + 1e-9) + 1e-15


def front_matter(text: str) -> dict:
    if not text.startswith("---\n"):
        return {}
    end = text.find("\n---", 4)
    return yaml.safe_load(text[4:end]) or {} if end > 0 else {}


def page_aliases(text: str) -> dict[str, str]:
    aliases = front_matter(text).get("results") or {}
    if not isinstance(aliases, dict):
        raise ValueError("front matter 'results' must map aliases to files")
    return aliases


FENCE = re.compile(r"^\s*(`{3,}|~{3,})(.*)$")


def _prose(text: str) -> str:
    """``text`` without its code: fenced blocks (but not the directives' fences) and inline
    code spans, where a role is an example, not a claim."""
    kept, fence, directive = [], None, False
    for line in text.splitlines():
        match = FENCE.match(line)
        if fence is None:
            if match:
                # A directive's fence (```{name}) holds MyST content, a code fence code.
                fence, directive = match.group(1), match.group(2).startswith("{")
            if fence is None or directive:
                kept.append(line)
        else:
            if match and match.group(1).startswith(fence) and not match.group(2).strip():
                fence = None
            if directive:
                kept.append(line)
    return re.sub(r"``.+?``", "", "\n".join(kept), flags=re.DOTALL)


def check_page(text: str) -> list[str]:
    """Every problem of a page's numbers: a shown number that differs from its file, a
    reference that does not resolve, a table that cannot be built."""
    problems = []
    try:
        aliases = page_aliases(text)
    except ValueError as error:
        return [str(error)]
    prose = _prose(text)
    for shown, reference in ROLE.findall(prose):
        try:
            value = evaluate(reference, aliases)
            if not shown_matches(shown, value):
                problems.append(f"shows {shown} where {reference} is {value:.6g}")
        except ValueError as error:
            problems.append(f"{shown} <{reference}>: {error}")
    for kind, files in TABLE.findall(text):
        try:
            build_table(kind, files.split())
        except (ValueError, KeyError) as error:
            problems.append(f"results-table {kind} {files}: {error}")
    return problems


# --- Tables -------------------------------------------------------------------------------

@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]

    def markdown(self) -> list[str]:
        lines = ["| " + " | ".join(self.header) + " |",
                 "|" + "---|" * len(self.header)]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        return lines


def _label(name: str) -> str:
    from satrise_drake.assembly.registry import controller_label

    try:
        return controller_label(name)
    except ValueError:
        return name


def _paper(name: str) -> dict | None:
    from satrise_drake.assembly.registry import controller_spec

    try:
        return controller_spec(name).paper_hardware
    except ValueError:
        return None


def _f(value, digits: int) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}f}"


def _g(value, digits: int = 3) -> str:
    """``value`` to ``digits`` significant figures (the digits that carry a result on any
    arm: 0.000285, not 0.0003), ``n/a`` for none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return format(value, f".{digits}g")


def _joint_names(document: dict, n: int) -> list[str]:
    """The joints' names a results file gives (``joint_names``), or ``joint 1`` ..."""
    names = document.get("joint_names") or []
    return list(names) if len(names) == n else [f"joint {i + 1}" for i in range(n)]


def _pair(values, digits: int) -> str:
    return ", ".join(_f(v, digits) for v in values)


def _bold_if(text: str, condition: bool) -> str:
    return f"**{text}**" if condition else text


def _controllers(document: dict) -> dict:
    return document["controllers"]


def table_experiment(summary_file: str) -> Table:
    """One run's summary beside the paper's hardware figures (section VI)."""
    s = load(summary_file)
    paper = _paper(s["controller"]) or {}
    n = len(s["rms_error_deg"])
    paper = paper if n == 2 else {}
    header = ["", *_joint_names(s, n)]
    rows = [["RMS error, this simulation", *[f"{_g(v, 4)} deg" for v in s["rms_error_deg"]]]]
    if paper:
        rows.append(["RMS error, the paper's hardware",
                     *[f"{v:.4f} deg" for v in paper["rms_error_deg"]]])
    rows.append(["RMS torque, this simulation", *[f"{_g(v)} N m" for v in s["rms_torque_nm"]]])
    if paper:
        rows.append(["RMS torque, the paper's hardware",
                     *[f"{v:.4f} N m" for v in paper["rms_torque_nm"]]])
    rows.append(["largest torque over the run",
                 *[f"{_g(v)} N m" for v in s["max_abs_torque_nm"]]])
    rows.append(["sign switches (witness events)", *[f"{v:,}" for v in
                                                     s.get("sign_switch_events") or []]])
    return Table(header, rows)


def table_comparison(comparison_file: str) -> Table:
    """Section VI's table: steady-state RMS error and torque per controller, the paper's
    hardware figures in brackets (on an arm of the paper's two joints only), the lowest error
    per joint in bold."""
    runs = _controllers(load(comparison_file))
    first = next(iter(runs.values()))
    n = len(first["rms_error_deg"])
    joints = _joint_names(first, n)
    best = [min(r["rms_error_deg"][j] for r in runs.values()) for j in range(n)]
    header = ["controller", *[f"error {joints[j]} [deg]" for j in range(n)],
              *[f"torque {joints[j]} [N m]" for j in range(n)]]
    rows = []
    for name, r in runs.items():
        paper = _paper(name) if n == 2 else None
        errors = []
        for j in range(n):
            text = _bold_if(_g(r["rms_error_deg"][j], 4), r["rms_error_deg"][j] == best[j])
            errors.append(text + (f" ({paper['rms_error_deg'][j]:.4f})" if paper else ""))
        torques = [_g(r["rms_torque_nm"][j])
                   + (f" ({paper['rms_torque_nm'][j]:.2f})" if paper else "") for j in range(n)]
        rows.append([_label(name), *errors, *torques])
    return Table(header, rows)


def table_scenarios(*comparison_files: str) -> Table:
    """The steady-state RMS errors of each controller on several scenarios, side by side."""
    documents = [_controllers(load(f)) for f in comparison_files]
    names = list(documents[0])
    header = ["controller"]
    for d in documents:
        header.append(f"`{next(iter(d.values()))['scenario']}` joint 1 / 2 [deg]")
    rows = []
    for name in names:
        row = [_label(name)]
        for d in documents:
            best = [min(r["rms_error_deg"][j] for r in d.values()) for j in range(2)]
            row.append(" / ".join(_bold_if(f"{d[name]['rms_error_deg'][j]:.4f}",
                                           d[name]["rms_error_deg"][j] == best[j])
                                  for j in range(2)))
        rows.append(row)
    return Table(header, rows)


def table_beside(sampled_file: str, continuous_file: str) -> Table:
    """Per controller and joint: the sampled scenario's error, the continuous one's, the
    paper's hardware."""
    sampled, continuous = _controllers(load(sampled_file)), _controllers(load(continuous_file))
    n = len(next(iter(sampled.values()))["rms_error_deg"])
    best = [min(r["rms_error_deg"][j] for r in sampled.values()) for j in range(n)]
    header = ["controller", *[f"joint {j + 1} [deg]: sampled / continuous / paper"
                              for j in range(n)]]
    rows = []
    for name, r in sampled.items():
        paper = _paper(name)
        row = [_label(name)]
        for j in range(n):
            row.append(" / ".join([
                _bold_if(f"{r['rms_error_deg'][j]:.4f}", r["rms_error_deg"][j] == best[j]),
                f"{continuous[name]['rms_error_deg'][j]:.4f}",
                f"{paper['rms_error_deg'][j]:.4f}" if paper else "n/a"]))
        rows.append(row)
    return Table(header, rows)


def _cases(robustness_file: str) -> list[tuple[str, dict]]:
    return list(load(robustness_file)["cases"].items())


def table_cases(robustness_file: str) -> Table:
    """The robustness matrix: per case and controller, the errors, the largest torque
    against what the actuators deliver, and the verdicts; the case's best (lowest summed
    error) in bold."""
    header = ["case", "controller", "error joint 1 [deg]", "error joint 2 [deg]",
              "max torque [N m]", "actuator limits [N m]", "all finite", "within limits"]
    rows = []
    for case, entry in _cases(robustness_file):
        limits = _pair(entry["actuator_limits_nm"], 0)
        for name, s in entry["controllers"].items():
            rows.append([case, _bold_if(_label(name), name == entry.get("best")),
                         _f(s["rms_error_deg"][0], 4),
                         _f(s["rms_error_deg"][1], 4), _pair(s["max_abs_torque_nm"], 1),
                         limits, str(s["all_finite"]), str(s["within_limits"])])
        for name, reason in entry.get("refused", {}).items():
            rows.append([case, _label(name), f"refused: {reason}", "", "", limits, "", ""])
    return Table(header, rows)


def table_case_errors(robustness_file: str) -> Table:
    """Per case, each controller's steady-state RMS errors (joint 1 / 2), the lowest sum in
    bold."""
    cases = _cases(robustness_file)
    names = list(cases[0][1]["controllers"]) + list(cases[0][1].get("refused", {}))
    header = ["case", *[f"{_label(n)} joint 1 / 2 [deg]" for n in names]]
    rows = []
    for case, entry in cases:
        runs = entry["controllers"]
        sums = {n: sum(s["rms_error_deg"]) for n, s in runs.items()}
        best = min(sums.values()) if sums else None
        row = [case]
        for n in names:
            row.append("refused" if n not in runs else _bold_if(
                " / ".join(f"{v:.4f}" for v in runs[n]["rms_error_deg"]), sums[n] == best))
        rows.append(row)
    return Table(header, rows)


def _margin_cells(summary: list[dict]) -> list[str]:
    cells = []
    for ch in summary:
        text = (f"{ch['phase_margin_deg']['median']:.1f} ({ch['phase_margin_deg']['worst']:.1f})"
                f" at {ch['crossover_rad_s']['median']:.1f}")
        if "delay_phase_deg" in ch:
            text += (f"; the sampled chain costs {ch['delay_phase_deg']:.1f} deg, "
                     f"{ch['delay_ms']:.2f} ms")
        cells.append(text)
    return cells


def table_margins(*margins_files: str) -> Table:
    """Phase margin [deg], median over the points (worst), at the median crossover [rad/s],
    per joint and results file."""
    joints = max(len(load(f)["summary"]) for f in margins_files)
    header = ["scenario", "controller", "loop broken at",
              "joint 1: phase margin [deg] (worst) at crossover [rad/s]",
              *[f"joint {i + 1}" for i in range(1, joints)]]
    rows = []
    for f in margins_files:
        m = load(f)
        broken = m["break_at"] + (", without friction" if m["without_friction"] else "")
        unstable = sum(not p["stable"] for p in m["points"])
        cells = _margin_cells(m["summary"])
        if unstable:
            cells = [c + f"; closed loop unstable at {unstable} of {len(m['points'])} points"
                     for c in cells]
        cells += [""] * (joints - len(cells))
        rows.append([f"`{m['scenario']}`", _label(m["controller"]), broken, *cells])
    return Table(header, rows)


def _rows_ok(rows, controller):
    return [r for r in rows if r["controller"] == controller and r["status"] == "ok"]


def table_sweep(runs_file: str) -> Table:
    """A sweep's steady-state RMS error summed over joints [deg], over its finished runs,
    and the largest torque of any run."""
    rows = load(runs_file)
    names = list(dict.fromkeys(r["controller"] for r in rows))
    best_median = min(statistics.median(r["rms_error_sum_deg"] for r in _rows_ok(rows, n))
                      for n in names)
    header = ["controller", "runs ok / all", "median", "90th percentile", "worst",
              "worst torque [N m]"]
    out = []
    for n in names:
        ok = _rows_ok(rows, n)
        errors = [r["rms_error_sum_deg"] for r in ok]
        median = statistics.median(errors)
        torque = [max(r[f"max_abs_torque_nm[{j}]"] for r in ok) for j in range(2)]
        out.append([_label(n), f"{len(ok)} / {sum(r['controller'] == n for r in rows)}",
                    _bold_if(f"{median:.4f}", median == best_median),
                    f"{_quantile(errors, 0.9):.4f}", f"{max(errors):.4f}", _pair(torque, 1)])
    return Table(header, out)


def table_region(*region_files: str) -> Table:
    """Empirical regions of attraction: the share of the grid that converged."""
    header = ["controller", "converged", "non-finite or failed", "grid"]
    out = []
    for f in region_files:
        rows = load(f)
        offsets = sorted({r["offset_deg[0]"] for r in rows})
        bad = sum(r["status"] != "ok" for r in rows)
        out.append([_label(rows[0]["controller"]),
                    f"{sum(bool(r['converged']) for r in rows)} of {len(rows)}", str(bad),
                    (f"{len(offsets)} x {len(rows) // len(offsets)} over "
                    f"{offsets[0]:+.0f} to {offsets[-1]:+.0f} deg")])
    return Table(header, out)


def table_tune(history_file: str) -> Table:
    """A tuning run: its trials, the best objective (the steady-state RMS error summed over
    joints and scenarios) and the gains there."""
    rows = load(history_file)
    feasible = [r for r in rows if r["feasible"]]
    if not feasible:
        raise ValueError(f"'{history_file}' has no feasible trial")
    best = min(feasible, key=lambda r: r["value"])
    names = list(dict.fromkeys(k.split("[")[0] for k in best
                               if re.fullmatch(r"\w+\[\d+\]", k)))
    header = ["trials (feasible)", "best summed error [deg]", "at trial",
              *[f"`{g}`" for g in names]]
    gains = []
    for g in names:
        values = [best[k] for k in best if re.fullmatch(rf"{g}\[\d+\]", k)]
        gains.append(", ".join(f"{v:.6g}" for v in values))
    return Table(header, [[f"{len(rows)} ({len(feasible)})", f"{best['value']:.5f}",
                           str(best["trial"]), *gains]])


def table_bench(results_file: str) -> Table:
    """The benchmark's variants: wall time, real-time factor, time against the peer's,
    derivative evaluations, switch events, accuracy."""
    r = load(results_file)
    peer = r["peer_wall_time_s"]
    header = ["variant", "wall [s]", "real-time factor", "time / peer",
              "derivative evaluations", "switch events", "max e1 deviation [deg]"]
    rows = []
    # The last variant is the peer at the matched tolerance.
    for v in r["variants"]:
        name = v["variant"] + (f" ({v['settings']})" if v.get("settings") else "")
        rows.append([name, f"{v['wall_time_s']:.1f}", f"{v['real_time_factor']:.2f}",
                     f"{v['wall_time_s'] / peer:.2f}", f"{v['derivative_evaluations']:,}",
                     " / ".join(f"{e:,}" for e in v["switch_events"]),
                     f"{v['max_e1_deviation_deg']:.2e}"])
    return Table(header, rows)


def table_costs(*results_files: str) -> Table:
    """Per evaluation: the loop's derivative against the plant's, its parts, one sample of
    the law, the sweep's throughput; one column per benchmark run."""
    runs = [load(f) for f in results_files]
    header = ["per evaluation", *[f"{r['date']}" for r in runs]]

    def cell(r, get):
        try:
            return get(r)
        except (KeyError, TypeError):
            return "n/a"

    lines = [
        ("whole loop's derivative / the `MultibodyPlant`'s alone", lambda r:
         f"{r['loop_derivative']['ratio']:.1f} ({r['loop_derivative']['loop_us']:.1f} / "
         f"{r['loop_derivative']['plant_us']:.1f} us)"),
        ("of it: the saturated RISE law [us]",
         lambda r: f"{r['loop_derivative']['parts']['law_us']:.1f}"),
        ("of it: the friction, the trajectory, the inertia shaping [us]", lambda r: ", ".join(
            f"{r['loop_derivative']['parts'][k]:.1f}"
            for k in ("friction_us", "trajectory_us", "shaping_us"))),
        ("of it: the plant and the saturation [us]",
         lambda r: f"{r['loop_derivative']['parts']['plant_and_saturation_us']:.1f}"),
        ("one 1 kHz sample of the law alone [us]",
         lambda r: f"{r['controller_cost']['sampled_us_per_sample']:.1f}"),
        ("sweep throughput, runs per minute on 1 / 2 workers", lambda r:
         f"{r['sweep_throughput']['runs_per_minute_1']:.1f} / "
         f"{r['sweep_throughput']['runs_per_minute_2']:.1f}"),
    ]
    return Table(header, [[label, *[cell(r, get) for r in runs]] for label, get in lines])


def table_design(design_file: str) -> Table:
    """A gain design (``satrise-drake design``): per joint the proposed gains, the linear
    loop's crossover and phase margin, the diagram's worst, the torque bound against the
    limit, the bounds (18)."""
    d = load(design_file)
    n = len(d["gains"]["gamma1"])

    def number(v, fmt=".4g"):
        return "inf" if v is None else format(v, fmt)

    rows = [[name, *[number(v) for v in d["gains"][name]]]
            for name in ("gamma1", "alpha1", "alpha2", "alpha3", "gamma2", "beta")]
    rows += [
        ["crossover [rad/s]", *[_g(j["crossover_rad_s"]) for j in d["joints"]]],
        ["phase margin, linear [deg]", *[_g(j["phase_margin_deg"]) for j in d["joints"]]],
    ]
    if d.get("diagram_phase_margin_deg"):
        rows.append(["phase margin, diagram's worst [deg]",
                     *["none" if v is None else _g(v) for v in d["diagram_phase_margin_deg"]]])
    if d.get("viscous_pole_per_s"):
        rows.append(["viscous pole of the loop [1/s]", *[_g(v) for v in d["viscous_pole_per_s"]]])
    rows += [
        ["torque bound / limit [N m]", *[f"{b:.3g} / {limit:.3g}" for b, limit in
                                        zip(d["torque_bound_nm"], d["torque_limits_nm"])]],
        ["max abs g_hat [N m]", *[f"{v:.3g}" for v in d["gravity_abs_max_nm"]]],
        ["zeta_Nd1, zeta_Nd2", *[f"{number(a, '.3g')}, {number(b, '.3g')}"
                                 for a, b in zip(d["zeta_nd1"], d["zeta_nd2"])]],
    ]
    return Table(["", *_joint_names(d, n)], rows)


def table_zoo(zoo_file: str) -> Table:
    """The zoo (``satrise-drake zoo``): per arm its joints, damping, the design's time, the
    worst steady-state RMS error of each loop, the worst torque over its limit, the
    diagram's worst phase margin, the real-time factors, and whether it meets the figures
    (or why not)."""
    z = load(zoo_file)
    header = ["arm", "joints", "damping [N m s/rad]", "fastest viscous mode [s]", "design [s]",
              "worst RMS, continuous [deg]", "worst RMS, 1 kHz [deg]", "worst torque / limit",
              "worst phase margin [deg]", "real time, continuous / 1 kHz", "result"]
    rows = []
    for r in z["rows"]:
        damping = [v for v in r["damping"] if v] or [0.0]
        spread = (_g(damping[0]) if min(damping) == max(damping)
                  else f"{_g(min(damping))} to {_g(max(damping))}")
        loops = [r["continuous"], r["sampled"]]
        torque = max((f["torque_over_limit"] for f in loops if f), default=None)
        worst = [_g(max(f["rms_error_deg"])) if f else "n/a" for f in loops]
        speed = " / ".join(f"{_g(f['real_time_factor'], 2)}x" if f else "n/a" for f in loops)
        status = r["status"]
        result = "meets" if status == ["meets"] else "; ".join(status)
        rows.append([f"`{r['arm']}`", str(r["joints"]), spread,
                     _g(r["viscous_time_constant_s"]) if r["viscous_time_constant_s"] else "none",
                     _g(r["design_time_s"]), *worst, _g(torque),
                     _g(r["worst_phase_margin_deg"]), speed, result])
    return Table(header, rows)


def table_design_paper(design_file: str) -> Table:
    """A design on the paper's arm beside the paper's gains."""
    d = load(design_file)
    keys = ["alpha1", "alpha2", "alpha3", "gamma1", "gamma2", "beta", "torque_bound_nm",
            "crossover_rad_s", "phase_margin_deg"]
    header = ["gains", "joint", "alpha1", "alpha2", "alpha3", "gamma1", "gamma2", "beta",
              "torque bound [N m]", "crossover [rad/s]", "phase margin [deg]"]
    rows = [[r["gains"], str(r["joint"]), *[f"{r[k]:.4g}" for k in keys]] for r in d["paper"]]
    return Table(header, rows)


def table_targets(results_file: str) -> Table:
    """The speed targets of the benchmark and what it measured."""
    r = load(results_file)
    rows = [[t["name"], f"{t['measured']:.2f}", ("at most " if t.get("at_most") else "")
             + f"{t['target']:g}", "met" if t["met"] else "not met"] for t in r["targets"]]
    return Table(["target", "measured", "target value", ""], rows)


def table_timing(*timing_files: str) -> Table:
    """Driven runs' timing (``timing.json``), one row each: the status period, the time from
    status to command, the controller's compute per sample [ms] (median / p99 / max), the
    missed statuses and the robot's stale commands."""
    header = ["run", "samples", "status period [ms]", "status to command [ms]",
              "compute [ms]", "missed", "stale commands"]
    rows = []
    for f in timing_files:
        t = load(f)
        c, robot = t["controller"], t.get("robot") or {}

        def ms(key, c=c):
            return " / ".join(_f(1e3 * c[key][q], 3) for q in ("median", "p99", "max"))
        share = robot.get("stale_share")
        stale = (f"{robot['stale']} ({100 * share:.2f} %)" if share is not None else "n/a")
        rows.append([f"`{f.rsplit('/', 1)[0]}`", str(c["samples"]), ms("status_period_s"),
                     ms("status_to_command_s"), ms("compute_s"), str(c["missed_statuses"]),
                     stale])
    return Table(header, rows)


def table_tracking(*summary_files: str) -> Table:
    """Steady-state RMS errors [deg] of runs of one arm side by side, one row each, with the
    ratio of each to the first row's (the reference) on its worst joint."""
    summaries = [load(f) for f in summary_files]
    n = len(summaries[0]["rms_error_deg"])
    header = ["run", *[f"joint {j + 1}" for j in range(n)], "largest ratio to the first row"]
    reference = summaries[0]["rms_error_deg"]
    rows = []
    for f, s in zip(summary_files, summaries):
        errors = s["rms_error_deg"]
        ratio = max(e / r for e, r in zip(errors, reference))
        rows.append([f"`{f.rsplit('/', 1)[0]}`", *[_f(e, 4) for e in errors], f"{ratio:.2f}"])
    return Table(header, rows)


TABLES = {
    "experiment": table_experiment,
    "comparison": table_comparison,
    "scenarios": table_scenarios,
    "beside": table_beside,
    "cases": table_cases,
    "case-errors": table_case_errors,
    "margins": table_margins,
    "sweep": table_sweep,
    "region": table_region,
    "tune": table_tune,
    "bench": table_bench,
    "costs": table_costs,
    "targets": table_targets,
    "design": table_design,
    "design-paper": table_design_paper,
    "timing": table_timing,
    "tracking": table_tracking,
    "zoo": table_zoo,
}


def build_table(kind: str, files: list[str]) -> tuple[Table, str]:
    """The table of ``kind`` from ``files`` and the line that names their sources."""
    if kind not in TABLES:
        raise ValueError(f"unknown table kind '{kind}' (known: {', '.join(TABLES)})")
    table = TABLES[kind](*files)
    commands = list(dict.fromkeys(command_for(f) for f in files))
    source = ("From " + ", ".join(f"`{f}`" for f in files) + "; regenerate with "
              + "; ".join(f"`{c}`" for c in commands) + ".")
    return table, source


# --- Sphinx -------------------------------------------------------------------------------

def setup(app):
    from docutils import nodes
    from docutils.parsers.rst import Directive
    from docutils.statemachine import StringList

    class ResultsTable(Directive):
        required_arguments = 2
        optional_arguments = 8
        has_content = False

        def run(self):
            env = self.state.document.settings.env
            for f in self.arguments[1:]:
                # A rerun that rewrites the file rebuilds the page.
                env.note_dependency(str(RESULTS / f))
            try:
                table, source = build_table(self.arguments[0], self.arguments[1:])
            except (ValueError, KeyError) as error:
                raise self.error(f"results-table: {error}") from None
            container = nodes.container(classes=["results-table"])
            lines = [*table.markdown(), "", source]
            self.state.nested_parse(StringList(lines, source="results"), self.content_offset,
                                    container)
            return [container]

    def res_role(name, rawtext, text, lineno, inliner, options=None, content=None):
        match = re.match(r"^(.+?)\s*<(.+)>$", text, re.DOTALL)
        if not match:
            message = inliner.reporter.warning(f"res: '{text}' is not 'SHOWN <REFERENCE>'",
                                               line=lineno)
            return [nodes.inline(rawtext, text)], [message]
        shown, reference = match.groups()
        env = inliner.document.settings.env
        messages = []
        try:
            aliases = page_aliases(Path(env.doc2path(env.docname)).read_text())
            for f in aliases.values():
                env.note_dependency(str((RESULTS / f).resolve()))
            value = evaluate(reference, aliases)
            if not shown_matches(shown, value):
                messages.append(inliner.reporter.warning(
                    f"the page shows {shown} where {reference} is {value:.6g}", line=lineno))
        except ValueError as error:
            messages.append(inliner.reporter.warning(f"res {shown}: {error}", line=lineno))
        return [nodes.inline(rawtext, shown, classes=["result"])], messages

    app.add_directive("results-table", ResultsTable)
    app.add_role("res", res_role)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
