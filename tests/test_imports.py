"""The package's imports form no circle: a graph of every module's imports of the package,
those inside functions counted, has no cycle; and no module imports the package inside a
function, except where a start-up cost is the reason (listed below)."""

import ast
import importlib
import pathlib

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "satrise_drake"

# Imports made on purpose at run time, with the reason. Each is an edge of the graph too.
LATE = {
    # PEP 562: `import satrise_drake` loads no Drake; a public name imports its module when
    # first used (`_PUBLIC`), so the command line installs its signal handlers first.
    "satrise_drake": "the public names, on first use",
    # The command line imports its commands (and Drake) after installing the signal
    # handlers, so a signal during the start-up ends it as cleanly as later.
    "satrise_drake.cli": "the command modules, after the signal handlers",
}


def module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, pathlib.Path]:
    return {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def _target(name: str, imported: str | None, known) -> str | None:
    """The package module an import statement loads (a name of ``from X import name`` that
    is a module is that module)."""
    if not name.startswith("satrise_drake"):
        return None
    if imported and f"{name}.{imported}" in known:
        return f"{name}.{imported}"
    while name not in known and "." in name:
        name = name.rsplit(".", 1)[0]
    return name


def imports(path: pathlib.Path, known) -> list[tuple[str, bool]]:
    """``(module, inside a function)`` for every import of the package in ``path``."""
    tree = ast.parse(path.read_text())
    found = []

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                       ast.Lambda))
            if isinstance(child, ast.Import):
                for alias in child.names:
                    target = _target(alias.name, None, known)
                    if target:
                        found.append((target, inner))
            elif isinstance(child, ast.ImportFrom) and child.level == 0:
                for alias in child.names:
                    target = _target(child.module or "", alias.name, known)
                    if target:
                        found.append((target, inner))
            visit(child, inner)

    visit(tree, False)
    return found


def late_imports(name: str) -> set[str]:
    """What a module of ``LATE`` imports at run time (read from the module itself)."""
    module = importlib.import_module(name)
    if name == "satrise_drake":
        return set(module._PUBLIC)
    return {f"satrise_drake.cli.{command}" for command in module.COMMANDS} | {
        "satrise_drake.cli.common"}


def graph() -> dict[str, set[str]]:
    known = modules()
    edges = {name: set() for name in known}
    for name, path in known.items():
        for target, _ in imports(path, known):
            if target != name:
                edges[name].add(target)
    for name in LATE:
        edges[name] |= late_imports(name)
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def connect(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in edges.get(node, ()):
            if nxt not in index:
                connect(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for node in sorted(edges):
        if node not in index:
            connect(node)
    return out


def test_the_imports_of_the_package_form_no_cycle():
    edges = graph()
    assert sum(len(targets) for targets in edges.values()) > 100  # the graph was read
    assert cycles(edges) == []


def test_no_module_imports_the_package_inside_a_function_but_the_listed_ones():
    known = modules()
    inside = sorted({f"{name} -> {target}" for name, path in known.items()
                     for target, in_function in imports(path, known) if in_function})
    assert inside == []
    for name in LATE:  # and those run-time imports are what they say
        assert late_imports(name) and all(target in known for target in late_imports(name))


def test_a_cycle_would_be_found():
    """The check itself: a graph with a circle through three modules has one component."""
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(edges) == [["a", "b", "c"]]
