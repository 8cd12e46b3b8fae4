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
