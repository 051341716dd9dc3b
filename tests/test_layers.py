"""The layers import one way: systems, assembly, runs, then the lab, outputs and studies,
then the command line (docs/contributing.md, "Layout, in detail"); the benchmark may use them all."""

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "satrise_drake"
# Each layer and the layers it may import.
ALLOWED = {
    "systems": {"systems"},
    "assembly": {"systems", "assembly"},
    "runs": {"systems", "assembly", "runs"},
    "lab": {"systems", "assembly", "runs", "lab"},
    "outputs": {"systems", "assembly", "runs", "outputs"},
    "studies": {"systems", "assembly", "runs", "outputs", "studies"},
}


def imported_layers(path: pathlib.Path) -> set[str]:
    layers = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = ([alias.name for alias in node.names] if isinstance(node, ast.Import)
                 else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
        for name in names:
            parts = name.split(".")
            if parts[0] == "satrise_drake" and len(parts) > 1:
                layers.add(parts[1])
    return layers


@pytest.mark.parametrize("layer", sorted(ALLOWED))
def test_layer_imports_only_what_is_beneath(layer):
    for path in sorted((PACKAGE / layer).glob("*.py")):
        wrong = imported_layers(path) - ALLOWED[layer]
        assert not wrong, f"{path.relative_to(PACKAGE)} imports {sorted(wrong)}"
