"""The documentation's numbers against their results files, and its port diagrams against the
systems they draw.

Every page's ``{res}`` numbers must equal their references at the precision shown and every
``{results-table}`` must build from its files (docs/_ext/results.py); every results file a page
reads needs the command that regenerates it (docs/results/manifest.yaml); every
``pydrake_system`` block of a class docstring names the ports the system has.
"""

import copy
import inspect
import json
import sys
import textwrap
from pathlib import Path

import pytest

from satrise_drake.assembly import build_experiment, controller_names, load_scenario
from satrise_drake.assembly.sensors.position_freeze import PositionFreezeConfig

DOCS = Path(__file__).resolve().parents[1] / "docs"
sys.path.insert(0, str(DOCS / "_ext"))

import pydrake_system
import results

PAGES = sorted(p for p in DOCS.rglob("*.md")
               if "_build" not in p.parts and "results" not in p.relative_to(DOCS).parts[:1])


def test_the_pages_are_found():
    names = {p.relative_to(DOCS).as_posix() for p in PAGES}
    for page in ("index.md", "getting-started.md", "experiment.md", "comparison.md",
                 "ranking.md", "hardware.md", "margins.md", "robustness.md", "studies.md",
                 "performance.md", "equations.md", "contributing.md", "own-arm.md", "api/index.md",
                 "notebooks/own_diagram.md"):
        assert page in names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(DOCS).as_posix())
def test_every_number_of_a_page_is_its_results_files(page):
    assert results.check_page(page.read_text()) == []


def test_the_pages_show_numbers_from_files():
    # The measured pages hold their numbers through the extension, not typed (a page that
    # lost its roles and tables would pass the test above vacuously).
    counts = {p.stem: len(results.ROLE.findall(p.read_text()))
              + len(results.TABLE.findall(p.read_text())) for p in PAGES}
    for page in ("experiment", "comparison", "ranking", "hardware", "margins", "robustness",
                 "studies", "performance"):
        assert counts[page] >= 3, page


def test_every_results_file_has_its_command():
    used = set()
    for page in PAGES:
        text = page.read_text()
        used |= {f for f in results.page_aliases(text).values() if not f.startswith("../")}
        for _, files in results.TABLE.findall(text):
            used |= set(files.split())
    assert used
    for relative in sorted(used):
        assert (results.RESULTS / relative).is_file(), relative
        assert results.command_for(relative).split()[0] in ("satrise-drake", "python")


def test_a_changed_number_in_a_results_file_fails_its_page(tmp_path, monkeypatch):
    """What a rerun that moves one figure does: the sentence citing it is named."""
    page = (DOCS / "comparison.md").read_text()
    assert results.check_page(page) == []
    document = json.loads((results.RESULTS / "compare/comparison.json").read_text())
    changed = copy.deepcopy(document)
    changed["controllers"]["saturated-rise"]["rms_error_deg"][1] *= 1.5
    (tmp_path / "compare").mkdir()
    (tmp_path / "compare/comparison.json").write_text(json.dumps(changed))
    (tmp_path / "manifest.yaml").write_text(results.MANIFEST.read_text())
    monkeypatch.setattr(results, "RESULTS", tmp_path)
    monkeypatch.setattr(results, "MANIFEST", tmp_path / "manifest.yaml")
    results.load.cache_clear()
    try:
        problems = results.check_page(page.replace("../../models/", str(
            Path(__file__).resolve().parents[1] / "models") + "/"))
    finally:
        results.load.cache_clear()
    assert len(problems) == 1 and "rms_error_deg.1" in problems[0], problems


@pytest.mark.parametrize(("shown", "value", "expected"), [
    ("0.0010", 0.0010483, True), ("0.0011", 0.0010483, False), ("25", 24.9, True),
    ("24", 24.9, False), ("466,974", 466974, True), ("3.64e-02", 0.036443, True),
    ("3.65e-02", 0.036443, False), ("-2.1", -2.09, True), ("8.7", 8.75000001, False),
])
def test_a_shown_number_matches_at_its_precision(shown, value, expected):
    assert results.shown_matches(shown, value) is expected


def test_references_resolve_or_say_why(tmp_path):
    aliases = {"cmp": "compare/comparison.json", "sw": "sweep/runs.parquet"}
    value = results.evaluate("cmp:controllers.saturated-rise.rms_error_deg.0 * 1000", aliases)
    assert value == pytest.approx(1000 * results.load("compare/comparison.json")[
        "controllers"]["saturated-rise"]["rms_error_deg"][0])
    rows = [r for r in results.load("sweep/runs.parquet") if r["controller"] == "pid-antiwindup"]
    assert results.evaluate("count(sw:rms_error_sum_deg|controller=pid-antiwindup)",
                            aliases) == len(rows)
    for bad, message in [("cmp:controllers.nobody.rms_error_deg.0", "no 'nobody'"),
                         ("xx:a.b", "not a results file of this page"),
                         ("cmp:controllers.saturated-rise.rms_error_deg.9", "not an index"),
                         ("__import__('os')", "only numbers"),
                         ("cmp:controllers", "not a number")]:
        with pytest.raises(ValueError, match=message):
            results.evaluate(bad, aliases)


def _systems(system):
    yield system
    if hasattr(system, "GetSystems"):
        for child in system.GetSystems():
            yield from _systems(child)


def test_port_diagrams_name_the_ports_of_their_systems():
    scenario = load_scenario("paper-experiment-hardware")
    scenario.disturbance.sine_amplitude_nm = [1.0, 0.1]
    scenario.disturbance.sine_frequency_rad_s = [3.0, 3.0]
    scenario.sensors["position_freeze"] = PositionFreezeConfig(start_s=1.0, duration_s=0.1)
    checked = set()
    for controller in controller_names():
        diagram = build_experiment(scenario, controller).diagram
        for system in _systems(diagram):
            doc = inspect.cleandoc(type(system).__doc__ or "")
            if (not type(system).__module__.startswith("satrise_drake")
                    or ".. pydrake_system::" not in doc):
                continue
            lines = []
            for line in doc.split(".. pydrake_system::", 1)[1].splitlines()[1:]:
                if line.strip() and not line.startswith(" "):
                    break
                lines.append(line)
            name, inputs, outputs = pydrake_system.parse_block(textwrap.dedent("\n".join(lines)))
            assert name == type(system).__name__.split("_")[0]  # a template: Name_𝓣float𝓤
            assert inputs == [system.get_input_port(i).get_name()
                              for i in range(system.num_input_ports())], name
            assert outputs == [system.get_output_port(i).get_name()
                               for i in range(system.num_output_ports())], name
            checked.add(name)
    assert checked >= {"SaturatedRiseController", "PidAntiWindupController",
                       "AdaptiveBoundedTorqueController", "InertiaShaping", "JointFriction",
                       "DesiredTrajectory", "DisturbanceTorque", "EncoderQuantizer",
                       "PositionNoise", "BackwardDifferenceVelocity", "PositionFreeze"}, checked


def test_the_port_diagram_is_an_svg_of_its_ports():
    svg = pydrake_system.render_svg("Law", ["estimated_state", "desired_state"], ["control"])
    assert svg.startswith("<svg") and svg.endswith("</svg>")
    for text in ("Law", "estimated_state", "desired_state", "control"):
        assert f">{text}</text>" in svg
    assert svg.count("<line") == 3
    with pytest.raises(ValueError, match="unknown keys"):
        pydrake_system.parse_block("name: X\ninputs: [a]")


@pytest.mark.parametrize("controller", ["pid-antiwindup", "adaptive-bounded"])
def test_the_shipped_baseline_gains_are_the_stored_searches(controller):
    """The documentation says the scenario's baseline gains are `tune`'s: the best feasible
    trial of the stored search equals the shipped block to its six digits."""
    rows = results.load(f"tune/{controller}/history.parquet")
    best = min((r for r in rows if r["feasible"]), key=lambda r: r["value"])
    shipped = load_scenario("paper-experiment").controllers[controller]
    compared = 0
    for key, value in best.items():
        name, _, index = key.partition("[")
        if index and name in vars(shipped) and " " not in key:
            assert float(f"{value:.6g}") == getattr(shipped, name)[int(index[:-1])], key
            compared += 1
    assert compared >= 6


def test_a_table_that_does_not_build_is_a_problem_of_its_page():
    """The check builds every results-table: one naming a missing file, a file of another
    kind, or an unknown kind fails its page (a page whose tables the check skipped would pass
    anything)."""
    good = "```{results-table} comparison compare/comparison.json\n```\n"
    assert results.check_page(good) == []
    for text, problem in (
            ("```{results-table} comparison compare/none.json\n```\n", "comparison"),
            ("```{results-table} comparison robustness/robustness.json\n```\n", "comparison"),
            ("```{results-table} colours compare/comparison.json\n```\n", "unknown table kind")):
        problems = results.check_page(text)
        assert len(problems) == 1 and problem in problems[0], problems


def test_a_table_holds_the_numbers_of_its_file():
    """Section VI's table from compare/comparison.json: a row per controller, its errors and
    torques those of the file, the lowest error of a joint in bold."""
    data = results.load("compare/comparison.json")["controllers"]
    table, source = results.build_table("comparison", ["compare/comparison.json"])
    assert "compare/comparison.json" in source and "satrise-drake compare" in source
    assert len(table.rows) == len(data)
    for row, (name, summary) in zip(table.rows, data.items()):
        assert row[0] == results._label(name)
        for j, error in enumerate(summary["rms_error_deg"]):
            assert results._g(error, 4) in row[1 + j]
        n = len(summary["rms_error_deg"])
        for j, torque in enumerate(summary["rms_torque_nm"]):
            assert row[1 + n + j].startswith(results._g(torque))
    best = min(data, key=lambda name: data[name]["rms_error_deg"][0])
    assert table.rows[list(data).index(best)][1].startswith("**")
