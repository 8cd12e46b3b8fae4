"""One home per formula: steps per vibration period and sqrt(g d) are each written once, and
one function names a segment's files.

The package's source is read as syntax trees (``ast``), so a second definition is found
however it is spelled (``math.sqrt(G * d)``, ``np.sqrt(g * scene.d)``, ``(G * d) ** 0.5``,
``ceil(period / (k * t["dt"]))``), and refused outside its home.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from granflow.run.rundir import segment_file

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "granflow"
#: formula -> (module, function) where it lives
HOMES = {"sqrt(g d)": ("reduce/scaling.py", "velocity_scale"),
         "steps per period": ("model/scene.py", "steps_in_period")}


def _words(node: ast.AST) -> set[str]:
    """Names, attribute names and string constants inside ``node``."""
    out = set()
    for n in ast.walk(node):
        if isinstance(n, ast.Name):
            out.add(n.id)
        elif isinstance(n, ast.Attribute):
            out.add(n.attr)
        elif isinstance(n, ast.Constant) and isinstance(n.value, str):
            out.add(n.value)
    return out


def _is_g(node: ast.AST) -> bool:
    return (isinstance(node, ast.Name) and node.id in ("G", "g")) or \
        (isinstance(node, ast.Attribute) and node.attr == "G")


def _is_d(node: ast.AST) -> bool:
    return (isinstance(node, ast.Name) and node.id == "d") or \
        (isinstance(node, ast.Attribute) and node.attr == "d")


def _g_times_d(node: ast.AST) -> bool:
    return (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult)
            and ((_is_g(node.left) and _is_d(node.right))
                 or (_is_d(node.left) and _is_g(node.right))))


def _formula(node: ast.AST) -> str | None:
    """Which of :data:`HOMES` the expression ``node`` computes, if any."""
    if isinstance(node, ast.Call) and len(node.args) == 1:
        name = getattr(node.func, "attr", getattr(node.func, "id", ""))
        if name == "sqrt" and _g_times_d(node.args[0]):
            return "sqrt(g d)"
        if name == "ceil":
            for n in ast.walk(node.args[0]):
                if isinstance(n, ast.BinOp) and isinstance(n.op, ast.Div) and \
                        any("period" in w for w in _words(n.left)) and \
                        "dt" in _words(n.right):
                    return "steps per period"
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow) and \
            _g_times_d(node.left) and isinstance(node.right, ast.Constant) and \
            node.right.value == 0.5:
        return "sqrt(g d)"
    return None


def definitions(tree: ast.AST) -> list[tuple[str, str, int]]:
    """(formula, enclosing function, line) of every formula of :data:`HOMES` in ``tree``."""
    found = []

    def visit(node: ast.AST, function: str) -> None:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            function = node.name
        what = _formula(node)
        if what is not None:
            found.append((what, function, node.lineno))
        for child in ast.iter_child_nodes(node):
            visit(child, function)

    visit(tree, "")
    return found


@pytest.mark.parametrize("code, formula", [
    ("v / math.sqrt(G * d)", "sqrt(g d)"),
    ("x = np.sqrt(scene.d * g)", "sqrt(g d)"),
    ("(G * d) ** 0.5", "sqrt(g d)"),
    ("k * max(1, math.ceil(period / (k * t['dt']) - 1e-9))", "steps per period"),
    ("math.ceil(self.vibration.period / (k * self.timing.dt))", "steps per period"),
])
def test_a_second_definition_is_seen(code, formula):
    assert [f for f, _, _ in definitions(ast.parse(code))] == [formula]


@pytest.mark.parametrize("code", ["math.sqrt(G * h)", "math.sqrt(g / d)",
                                  "math.ceil(seconds / period)"])
def test_other_formulas_are_not_taken_for_them(code):
    assert definitions(ast.parse(code)) == []


def test_each_formula_has_one_home():
    where: dict[str, list[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = str(path.relative_to(PACKAGE))
        for formula, function, line in definitions(ast.parse(path.read_text())):
            where.setdefault(formula, []).append(f"{rel}:{line} ({function or 'module'})")
    for formula, (module, function) in HOMES.items():
        assert where.get(formula) == [where[formula][0]] and \
            where[formula][0].startswith(f"{module}:") and \
            where[formula][0].endswith(f"({function})"), \
            f"{formula} is computed at {where.get(formula)}; its one home is " \
            f"{module}:{function}"


def _segment_names(tree: ast.AST) -> list[int]:
    """Lines of f-strings that build a segment's file name, ``f"seg{k:04d}..."``."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.JoinedStr) and len(node.values) >= 2:
            head, value = node.values[0], node.values[1]
            if isinstance(head, ast.Constant) and str(head.value).endswith("seg") and \
                    isinstance(value, ast.FormattedValue) and value.format_spec is not None:
                out.append(node.lineno)
    return out


def test_segment_file_names_come_from_one_function():
    assert _segment_names(ast.parse('p = run_dir / f"seg{k - 1:04d}.restart"')) == [1]
    where = [f"{path.relative_to(PACKAGE)}:{line}" for path in sorted(PACKAGE.rglob("*.py"))
             for line in _segment_names(ast.parse(path.read_text()))]
    assert where == [], \
        f"segment file names built at {where}; granflow.run.rundir.segment_file names them"
    assert segment_file(3, "bin") == "seg0003.bin"
    assert segment_file(12, "ts.nc") == "seg0012.ts.nc"
    assert segment_file(0, "restart") == "settled.restart"  # what segment 1 starts from
