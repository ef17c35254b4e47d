"""The package's layers import downward only, and no import circle hides anywhere.

The import graph is read from the sources with :mod:`ast` (every ``import`` statement, also
those inside functions, ``try`` blocks and ``if TYPE_CHECKING``, and every
``importlib.import_module("railviz...")`` of a literal name), so that a function-level or
by-name import cannot hide a circle or an upward dependency. The layers, lowest first::

    leaves (units, parameters, validation, warnings, file writing)
      -> models (vehicle, rail, track, irregularity, presets)
      -> assembly (matrices, static states)
      -> solver (time integration, frequency response)
      -> simulation and results
      -> studies
      -> sensitivity
      -> interfaces (command line, dashboard, test helpers)

A module may import its own layer or any layer below it. The test also checks the checker:
it finds a planted circle and a planted upward import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "railviz"

#: Layer of each module, by the longest matching dotted prefix (lowest layer first).
LAYERS = {
    "railviz._validation": 0, "railviz._files": 0, "railviz._warnings": 0, "railviz.units": 0,
    "railviz.parameters": 0,
    "railviz.vehicle": 1, "railviz.rail": 1, "railviz.track": 1, "railviz.irregularity": 1,
    "railviz.presets": 1,
    "railviz.assembly": 2, "railviz.static_states": 2,
    "railviz.solver": 3, "railviz.newmark": 3, "railviz.frequency_response": 3,
    "railviz.simulation": 4, "railviz.result": 4, "railviz": 4,  # the package's front page
    "railviz.studies": 5,
    "railviz.sensitivity": 6,
    "railviz.cli": 7, "railviz._argtypes": 7, "railviz._receptance_cli": 7,
    "railviz.studies._cli": 7, "railviz.sensitivity._cli": 7, "railviz.app": 7,
    "railviz.testing": 7,
}
LAYER_NAMES = ["leaves", "models", "assembly", "solver", "simulation and results", "studies",
               "sensitivity", "interfaces"]


def module_files(package: Path = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> source file, for every module of the package."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _known(name: str, modules) -> str:
    """The module ``name`` loads: itself, or the nearest enclosing module (a name in it)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name


def imports_of(module: str, path: Path, modules) -> set[str]:
    """The package's modules that ``module`` imports anywhere in its source."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the package, up level - 1 packages
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            # ``from a import b`` loads the module a.b when there is one, else names of a
            names = [f"{source}.{alias.name}" if f"{source}.{alias.name}" in modules else source
                     for alias in node.names]
        elif (isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant)
              and isinstance(node.args[0].value, str)
              and ast.unparse(node.func) in ("importlib.import_module", "import_module",
                                             "__import__")):
            names = [node.args[0].value]  # an import by name: seen as any other
        else:
            continue
        found.update(_known(name, modules) for name in names if name.split(".")[0] == "railviz")
    found.discard(module)
    found.discard("")
    return found


def import_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (statically, function-level ones too)."""
    modules = module_files(package)
    return {m: imports_of(m, p, modules) for m, p in modules.items()}


def layer_of(module: str) -> int:
    """The module's layer, from the longest prefix in :data:`LAYERS`."""
    name = module
    while name not in LAYERS:
        if "." not in name:
            raise KeyError(f"{module} has no layer: add it to LAYERS in {Path(__file__).name}")
        name = name.rpartition(".")[0]
    return LAYERS[name]


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles: strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every import of a module from a higher layer, as a readable line."""
    out = []
    for module, targets in sorted(graph.items()):
        for target in sorted(targets):
            if layer_of(target) > layer_of(module):
                out.append(f"{module} ({LAYER_NAMES[layer_of(module)]}) imports {target} "
                           f"({LAYER_NAMES[layer_of(target)]})")
    return out


GRAPH = import_graph()


def test_the_graph_sees_the_package():
    # a broken reader would find nothing and pass everything below
    assert len(GRAPH) > 60
    assert "railviz.solver.problem" in GRAPH["railviz.simulation"] or \
        "railviz.solver" in GRAPH["railviz.simulation"]
    assert "railviz.studies.schema" in GRAPH["railviz.studies.case"]
    assert "railviz.irregularity.base" in GRAPH["railviz.irregularity.defects"]  # relative


def test_every_module_has_a_layer():
    missing = []
    for module in GRAPH:
        try:
            layer_of(module)
        except KeyError as exc:
            missing.append(str(exc))
    assert not missing, "\n".join(missing)


def test_no_import_circles():
    found = circles(GRAPH)
    assert not found, "import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_layers_import_downward_only():
    found = upward_imports(GRAPH)
    assert not found, "upward imports:\n" + "\n".join(found)


def test_the_checks_find_a_planted_circle_and_an_upward_import(tmp_path):
    pkg = tmp_path / "railviz"
    (pkg / "studies").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "units.py").write_text("def f():\n    from railviz.studies import runner\n")
    (pkg / "rail.py").write_text("import importlib\nimportlib.import_module('railviz.studies')\n")
    (pkg / "studies" / "__init__.py").write_text("from . import runner\n")
    (pkg / "studies" / "runner.py").write_text("import railviz.units\n")
    graph = import_graph(pkg)
    assert graph["railviz.units"] == {"railviz.studies.runner"}  # function-level, seen
    assert circles(graph) == [["railviz.studies.runner", "railviz.units"]]
    assert upward_imports(graph) == [
        "railviz.rail (models) imports railviz.studies (studies)",  # by name
        "railviz.units (leaves) imports railviz.studies.runner (studies)"]


@pytest.mark.parametrize("module, layer", [("railviz.studies._cli", 7), ("railviz.studies.case", 5),
                                           ("railviz.irregularity.spectra", 1), ("railviz", 4)])
def test_layer_lookup_takes_the_longest_prefix(module, layer):
    assert layer_of(module) == layer


#: Longest function body the house accepts [lines], docstring included.
MAX_FUNCTION_LINES = 150


def long_functions(package: Path = PACKAGE, limit: int = MAX_FUNCTION_LINES) -> list[str]:
    """Every function or method of the package longer than ``limit`` lines."""
    out = []
    for module, path in module_files(package).items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                if lines > limit:
                    out.append(f"{module}.{node.name} (line {node.lineno}): {lines} lines")
    return out


def test_no_function_is_longer_than_the_limit(tmp_path):
    found = long_functions()
    assert not found, f"functions over {MAX_FUNCTION_LINES} lines:\n" + "\n".join(found)
    (tmp_path / "railviz").mkdir()
    (tmp_path / "railviz" / "__init__.py").write_text(
        "def long():\n" + "    x = 1\n" * MAX_FUNCTION_LINES)
    assert long_functions(tmp_path / "railviz") == ["railviz.long (line 1): 151 lines"]
