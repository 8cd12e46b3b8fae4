"""The package's layers: each module imports only its own layer and the layers below it.

The data's path is config -> Scene -> LIGGGHTS input -> run -> dumps -> profiles -> sweep
dataset -> fits -> figures and report; ``reduce`` sits below ``run`` because a run reduces
its segments as it goes. Imports are read from the source (``ast``), so a function-local
import is seen too, and refused: granflow imports only at module level.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "granflow"
#: bottom to top; cli is the top
LAYERS = ["core", "model", "engine", "reduce", "run", "analysis", "studies", "present", "cli"]


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py")


def _layer(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _granflow_imports(tree: ast.Module) -> list[tuple[ast.stmt, str]]:
    """(statement, imported granflow module path without the 'granflow.' prefix)."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "granflow":
                out += [(node, a.name) for a in node.names]
            elif node.module.startswith("granflow."):
                out.append((node, node.module.removeprefix("granflow.")))
        elif isinstance(node, ast.Import):
            out += [(node, a.name.removeprefix("granflow."))
                    for a in node.names if a.name.startswith("granflow.")]
    return out


def test_every_module_sits_in_a_known_layer():
    assert _modules(), "no modules found"
    unknown = {str(p.relative_to(PACKAGE)) for p in _modules() if _layer(p) not in LAYERS}
    assert not unknown, f"modules outside the layers {LAYERS}: {sorted(unknown)}"


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_point_down(path: Path):
    tree = ast.parse(path.read_text())
    own = LAYERS.index(_layer(path))
    wrong = []
    for node, target in _granflow_imports(tree):
        top = target.split(".")[0]
        if top == "__version__":
            continue
        if top not in LAYERS:
            wrong.append(f"line {node.lineno}: granflow.{target} is in no layer")
        elif LAYERS.index(top) > own:
            wrong.append(f"line {node.lineno}: imports granflow.{target} (layer {top}, above "
                         f"{LAYERS[own]})")
    assert not wrong, "\n".join(wrong)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_function_local_granflow_imports(path: Path):
    tree = ast.parse(path.read_text())
    top_level = {id(n) for n in tree.body}
    local = [f"line {n.lineno}: granflow.{t}" for n, t in _granflow_imports(tree)
             if id(n) not in top_level]
    assert not local, "function-local imports:\n" + "\n".join(local)


def test_the_checker_sees_an_upward_import(tmp_path: Path):
    """Known answer: a model module importing the analysis layer is caught."""
    tree = ast.parse("from granflow.analysis import fits\n\ndef f():\n    import granflow.run.hstop\n")
    found = [t for _n, t in _granflow_imports(tree)]
    assert found == ["analysis", "run.hstop"]


def _module_name(path: Path) -> str:
    return ".".join(path.relative_to(PACKAGE).with_suffix("").parts)


def _import_graph() -> dict[str, set[str]]:
    """{module: the granflow modules it imports}, e.g. 'model.config' -> {'model.sweep', ...}."""
    names = {_module_name(p) for p in _modules()}
    graph: dict[str, set[str]] = {}
    for path in _modules():
        tree = ast.parse(path.read_text())
        targets = set()
        for node, target in _granflow_imports(tree):
            if target in names:
                targets.add(target)
            elif isinstance(node, ast.ImportFrom):  # from granflow.model import sweep, scene
                targets |= {f"{target}.{a.name}" for a in node.names
                            if f"{target}.{a.name}" in names}
        graph[_module_name(path)] = targets
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle of ``graph`` (a list of modules, first = last), or [] when none."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str]:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        state[node] = 2
        path.pop()
        return []

    for start in sorted(graph):
        if start not in state and (found := visit(start)):
            return found
    return []


def test_no_import_cycle_between_modules():
    """Also inside one layer (e.g. model.config and model.sweep): the graph is acyclic."""
    graph = _import_graph()
    assert graph["model.config"] >= {"model.sweep"}  # the graph sees intra-layer imports
    assert _cycle(graph) == [], " -> ".join(_cycle(graph))


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) == []
