"""The code's structure: small modules and functions, names imported from where they live,
one definition of the realizations, a seed on every realization dataset, every rule's files
under the study's RESULTS and LOGS, and benchmarks/ clean under ruff.

The source is read as syntax trees (``ast``); the workflow is read from a dry run of a tiny
study, so every job's paths are the ones Snakemake would write.
"""

from __future__ import annotations

import ast
import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers import ROOT, dry_run_jobs, synthetic_hstop, synthetic_profiles, synthetic_sweep

from granflow.analysis import sweep_fits
from granflow.reduce import collect
from granflow.run import phase as run_phase
from granflow.run.hstop import collect_hstop
from granflow.studies import ladder

PACKAGE = ROOT / "src" / "granflow"
MAX_MODULE_LINES = 800
MAX_FUNCTION_LINES = 100
#: Python outside the package that imports it: the workflow's scripts and the benchmarks
CALLERS = [ROOT / "workflow" / "scripts", ROOT / "benchmarks"]


def _package_modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


# ---- 1. sizes --------------------------------------------------------------------------------
def long_functions(tree: ast.AST, limit: int = MAX_FUNCTION_LINES) -> list[tuple[str, int, int]]:
    """(qualified name, first line, lines) of every function of ``tree`` longer than
    ``limit`` lines, from its ``def`` to its last line (nested functions count in their
    parent and on their own)."""
    out = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            name = prefix
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                if not isinstance(child, ast.ClassDef):
                    n = child.end_lineno - child.lineno + 1
                    if n > limit:
                        out.append((name, child.lineno, n))
                name += "."
            visit(child, name)

    visit(tree, "")
    return out


def test_the_size_checker_sees_a_long_function():
    body = "\n".join(f"    x{i} = {i}" for i in range(101))
    code = f"class A:\n    def short(self):\n        pass\n\n\ndef f():\n{body}\n"
    assert long_functions(ast.parse(code)) == [("f", 6, 102)]
    assert long_functions(ast.parse(code), limit=102) == []


def test_no_module_over_800_lines():
    big = [f"{_rel(p)}: {n} lines" for p in _package_modules()
           if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    assert not big, f"modules over {MAX_MODULE_LINES} lines (split them by job):\n" + \
        "\n".join(big)


def test_no_function_over_100_lines():
    long = [f"{_rel(p)}:{line} {name}: {n} lines" for p in _package_modules()
            for name, line, n in long_functions(ast.parse(p.read_text()))]
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines:\n" + "\n".join(long)


# ---- 2. names imported from where they live --------------------------------------------------
_NOQA_UNUSED = re.compile(r"#\s*noqa\s*:[^\n]*\bF401\b")


def test_the_noqa_pattern_sees_a_silenced_unused_import():
    silenced = "# noqa" + ": F401"  # spelled in two parts, so that this file has none
    assert _NOQA_UNUSED.search(f"from a import b  {silenced}  (re-exported)")
    assert _NOQA_UNUSED.search("import c  # noqa: E402, F" + "401")
    assert not _NOQA_UNUSED.search("import matplotlib.pyplot as plt  # noqa: E402")


def test_no_silenced_unused_imports():
    """An import kept only so that others can import the name from here (a re-export) hides
    where the name lives: callers import it from its own module."""
    files = [p for d in ("src", "tests", "benchmarks", "workflow") for p in (ROOT / d).rglob("*")
             if p.suffix in (".py", ".smk")]
    found = [f"{_rel(p)}:{i}" for p in sorted(files)
             for i, line in enumerate(p.read_text().splitlines(), 1) if _NOQA_UNUSED.search(line)]
    assert not found, "unused imports kept with noqa (re-exports):\n" + "\n".join(found)


def _module_file(dotted: str) -> Path | None:
    """The file of the granflow module ``dotted`` (``granflow.analysis.fits``), else None."""
    base = ROOT / "src" / Path(*dotted.split("."))
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def _defined(path: Path) -> set[str]:
    """The names a module defines at its top level (functions, classes, assignments)."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                names |= {n.id for n in ast.walk(t) if isinstance(n, ast.Name)}
    return names


def _lives_in(dotted: str, name: str) -> bool:
    """``name`` is defined in granflow module ``dotted``, or is a submodule of it."""
    path = _module_file(dotted)
    if path is None or name.startswith("__"):
        return True  # not a granflow module, or a module attribute (__file__, __version__)
    return name in _defined(path) or _module_file(f"{dotted}.{name}") is not None


def borrowed_names(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, ``module.name``) of every granflow name ``tree`` takes from a module that does
    not define it (``from granflow.a import name``, ``alias.name`` of an imported module)."""
    out = []
    modules: dict[str, str] = {}  # local alias -> dotted granflow module
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and \
                node.module.split(".")[0] == "granflow":
            for a in node.names:
                if _module_file(f"{node.module}.{a.name}") is not None:
                    modules[a.asname or a.name] = f"{node.module}.{a.name}"
                elif not _lives_in(node.module, a.name):
                    out.append((node.lineno, f"{node.module}.{a.name}"))
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("granflow.") and a.asname:
                    modules[a.asname] = a.name
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
                node.value.id in modules and not _lives_in(modules[node.value.id], node.attr):
            out.append((node.lineno, f"{modules[node.value.id]}.{node.attr}"))
    return sorted(set(out))


def test_the_borrow_checker_sees_a_name_taken_from_an_importer():
    code = ("from granflow.analysis import sweep_fits, fits as F\n"
            "from granflow.analysis.fits import FitResult, fit_flow_rule\n"
            "sweep_fits.write_fits(); F.fit_bagnold(); F.flow_rule_hstop(); F.__file__\n")
    assert borrowed_names(ast.parse(code)) == [
        (2, "granflow.analysis.fits.FitResult"), (3, "granflow.analysis.fits.flow_rule_hstop"),
        (3, "granflow.analysis.sweep_fits.write_fits")]


def test_names_are_imported_from_where_they_live():
    """The package, the workflow's scripts and the benchmarks take every granflow name from
    the module that defines it, never through a module that merely imports it."""
    files = _package_modules() + sorted(p for d in CALLERS for p in d.rglob("*.py"))
    found = [f"{_rel(p)}:{line} {name}" for p in files
             for line, name in borrowed_names(ast.parse(p.read_text()))]
    assert not found, "names taken through a module that only imports them:\n" + \
        "\n".join(found)


# ---- 3. one definition of the realizations ---------------------------------------------------
#: where the config's ``seed`` and ``seeds`` become the list of realizations (and back)
SEED_HOMES = {("model/sweep.py", "seeds"), ("model/sweep.py", "for_seed"),
              ("model/sweep.py", "named_seeds")}
_SEED_KEYS = {"seed", "seeds"}


def _keys_used(fn: ast.AST) -> set[str]:
    """The string keys ``fn`` reads or writes: ``x["k"]``, ``x.get("k")``, ``{"k": ...}``,
    and ``k=...`` of a ``--config`` override text ``"k=..."``."""
    keys = set()
    for n in ast.walk(fn):
        if isinstance(n, ast.Subscript) and isinstance(n.slice, ast.Constant):
            keys.add(n.slice.value)
        elif isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute) and \
                n.func.attr in ("get", "pop", "setdefault") and n.args and \
                isinstance(n.args[0], ast.Constant):
            keys.add(n.args[0].value)
        elif isinstance(n, ast.Dict):
            keys |= {k.value for k in n.keys if isinstance(k, ast.Constant)}
        elif isinstance(n, ast.JoinedStr) and n.values and isinstance(n.values[0], ast.Constant):
            keys.add(str(n.values[0].value).split("=")[0])
    return {k for k in keys if isinstance(k, str)}


def seed_definitions(tree: ast.AST) -> list[tuple[str, int]]:
    """(function, line) of every function that handles both config keys ``seed`` and
    ``seeds``: it combines them into the realizations, or builds one realization's config."""
    return [(n.name, n.lineno) for n in ast.walk(tree)
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and _SEED_KEYS <= _keys_used(n)]


def test_the_seed_checker_sees_a_second_definition():
    again = ("def scene(config, chain):\n"
             "    own = {**config, 'seed': chain.seed, 'seeds': [chain.seed]}\n"
             "def runs(config):\n"
             "    return config.get('seeds') or [config.get('seed', 1)]\n"
             "def command(seed):\n"
             "    return ['--config', f'seeds=[{seed}]', f'seed={seed}']\n"
             "def rows(ph, ds):\n"
             "    return ph['seeds'], ds.coords\n")
    assert [f for f, _ in seed_definitions(ast.parse(again))] == ["scene", "runs", "command"]


def test_the_realizations_are_defined_once():
    """granflow.model.sweep.seeds turns ``seed``/``seeds`` into the realizations and
    for_seed makes one realization's config; nothing else in the package, the workflow's
    scripts or its rules reads the two keys together or reads them off the config."""
    found = set()
    for p in _package_modules() + sorted((ROOT / "workflow" / "scripts").glob("*.py")):
        rel = str(p.relative_to(PACKAGE)) if p.is_relative_to(PACKAGE) else _rel(p)
        found |= {(rel, f) for f, _ in seed_definitions(ast.parse(p.read_text()))}
    assert found == SEED_HOMES, f"seed and seeds combined outside {sorted(SEED_HOMES)}: " \
        f"{sorted(found - SEED_HOMES)}"
    direct = re.compile(r"\bconfig\s*(?:\.get\(|\[)\s*[\"']seeds?[\"']")
    rules = [f"{_rel(p)}:{i}" for p in sorted((ROOT / "workflow").rglob("*.smk"))
             for i, line in enumerate(p.read_text().splitlines(), 1) if direct.search(line)]
    assert not rules, "rules read seed/seeds off the config (use sweep.seeds): " + \
        ", ".join(rules)


# ---- 4. a seed on every realization dataset --------------------------------------------------
def seed_axis(ds) -> str | None:
    """The dimension the dataset's realizations are told apart along: ``seed`` itself, or
    the dimension whose every entry is one realization labelled by a ``seed`` coordinate
    (``scene`` of the sweep, ``case`` of h_stop, ``chain`` of the phase diagram)."""
    if "seed" in ds.dims:
        return "seed"
    if "seed" in ds.coords and ds["seed"].ndim == 1 and \
            np.issubdtype(ds["seed"].dtype, np.integer):
        return ds["seed"].dims[0]
    return None


def _hstop_summary(theta: float, seed: int) -> dict:
    return {"theta": theta, "gamma": 0.0, "lambda_over_d": 3.0, "kind": "value", "seed": seed,
            "h_stop_over_d": 4.0 - 0.3 * (theta - 22), "half_width_over_d": 0.1,
            "n_probes": 7, "n_undecided": 0, "simulated_time": 10.0, "wall_seconds": 100.0}


def _phase_summary(theta: float, seed: int) -> dict:
    return {"h_over_d": 10.0, "theta": theta, "protocol": "rest", "seed": seed,
            "lambda_over_d": 3.0, "status": "converged", "kind": "value", "gamma_a": 0.44,
            "half_width": 0.04, "gamma_lo": 0.4, "gamma_hi": 0.48, "n_probes": 6,
            "n_undecided": 0, "simulated_time": 12.0, "wall_seconds": 100.0,
            "core_seconds": 100.0, "probes": []}


def _two_seed_sweep():
    dss = [synthetic_profiles(24.0, 12500, 0.0, seed=k).assign_attrs(seed=k) for k in (1, 2)]
    return collect.collect(dss, names=["theta~24/seed~1", "theta~24/seed~2"])


def _fits_of_two_seeds():
    sw, hs = synthetic_sweep(), synthetic_hstop()
    sw = sw.assign_coords(seed=("scene", np.ones(sw.sizes["scene"], dtype=np.int64)))
    hs = hs.assign_coords(seed=("case", np.ones(hs.sizes["case"], dtype=np.int64)))
    two = hs.assign_coords(seed=("case", np.full(hs.sizes["case"], 2, dtype=np.int64)))
    return sweep_fits.analysis_dataset(sw, xr.concat([hs, two], dim="case"))


REALIZATION_DATASETS = {
    "sweep.nc": (_two_seed_sweep, "scene"),
    "hstop.nc": (lambda: collect_hstop([_hstop_summary(t, s) for s in (1, 2)
                                        for t in (22, 24, 26)], d=0.006), "case"),
    "phase.nc": (lambda: run_phase.collect([_phase_summary(t, s) for s in (1, 2)
                                            for t in (17, 19)], theta_c=21.5), "chain"),
    "fits.nc": (_fits_of_two_seeds, "seed"),
    "ladder.nc": (lambda: ladder.ladder_dataset(
        {"quick": {"L [gamma=0]": {"parameter": "L", "condition": "gamma=0", "units": "1",
                                   "values": {1: 4.0, 2: 4.2}, "fit_stderr": 0.1,
                                   "paper_value": 4.73, "band_low": 3.5, "band_high": 5.9,
                                   "status": "ok"}}},
        {"quick": {1: {"core_hours": 1.0, "job_hours": 1.0}}}), "seed"),
}


@pytest.mark.parametrize("name", sorted(REALIZATION_DATASETS))
def test_every_realization_dataset_carries_its_seed(name):
    make, axis = REALIZATION_DATASETS[name]
    ds = make()
    assert seed_axis(ds) == axis, f"{name}: realizations along {seed_axis(ds)!r}, not {axis!r}"
    seeds = sorted({int(s) for s in np.atleast_1d(ds["seed"].values)})
    assert seeds == [1, 2], f"{name}: seeds {seeds}"


def test_a_dataset_without_a_seed_is_seen():
    assert seed_axis(xr.Dataset({"h": ("case", [1.0, 2.0])})) is None
    assert seed_axis(xr.Dataset({"h": ("case", [1.0])}, coords={"seed": ("case", [1.5])})) \
        is None
    assert seed_axis(xr.Dataset(coords={"seed": ("seed", [1, 2])})) == "seed"


# ---- 5. every rule's files under RESULTS and LOGS --------------------------------------------
STUDY = "structure"
TARGETS = ("all", "report", "convergence", "ablation", "ladder", "phase")
#: a checkpoint's products are known only once it has run: a dry run shows them so
UNKNOWN_YET = "<TBD>"


def _rule_names() -> set[str]:
    return {m.group(1) for p in (ROOT / "workflow" / "rules").glob("*.smk")
            for m in re.finditer(r"^(?:rule|checkpoint) (\w+):", p.read_text(), re.MULTILINE)}


@pytest.mark.slow
def test_every_rule_path_lives_under_results_or_logs(tmp_path: Path):
    """A dry run of the default config as a study of its own (``study=structure``: RESULTS
    and LOGS are results/study~structure and logs/study~structure) over every target, so
    that every rule of workflow/rules has jobs: each job's input, output, log and benchmark
    lies under one of the two, so no rule writes the reproduction's files, or any outside
    the study's two directories."""
    shutil.copytree(ROOT / "config", tmp_path / "config")
    cmd = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d",
           str(tmp_path), "-n", "--cores", "2", "--config", f"study={STUDY}", "--", *TARGETS]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    jobs = dry_run_jobs(out.stdout)
    missing = _rule_names() - {j["rule"] for j in jobs}
    assert not missing, f"rules the dry run does not reach (add a target): {sorted(missing)}"
    roots = (f"results/study~{STUDY}/", f"logs/study~{STUDY}/")
    outside = set()
    for job in jobs:
        if job["rule"] in TARGETS:
            continue
        for field in ("input", "output", "log", "benchmark"):
            for path in filter(None, job.get(field, "").split(", ")):
                if path != UNKNOWN_YET and not path.startswith(roots):
                    outside.add(f"{job['rule']} {field}: {path}")
    assert not outside, "paths outside RESULTS and LOGS:\n" + "\n".join(sorted(outside))


# ---- 6. ruff over benchmarks/ ----------------------------------------------------------------
def _ruff() -> list[str] | None:
    """The ruff beside this Python (the venv's), else on PATH, else None."""
    exe = shutil.which("ruff", path=str(Path(sys.executable).parent)) or shutil.which("ruff")
    if exe:
        return [exe]
    return [sys.executable, "-m", "ruff"] if importlib.util.find_spec("ruff") else None


def test_benchmarks_are_ruff_clean():
    ruff = _ruff()
    if ruff is None:
        pytest.skip("ruff is not installed (pip install -e '.[test]' brings it)")
    out = subprocess.run([*ruff, "check", "--no-cache", "benchmarks"], cwd=ROOT,
                         capture_output=True, text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
