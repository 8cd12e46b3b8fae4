"""The hardening cases of the first, second and third pass, run against a granflow tree: good / ok / bad each.

``good``: refused with a message naming the key (or file, or option), or -- for the workflow
cases -- the right thing done (a damaged run redone, a cosmetic edit rerunning nothing);
``ok``: refused, but the message does not name it or takes more than one line; ``bad``:
accepted, a Python traceback, a hang, or the wrong jobs planned. The run-level cases of
the first pass (full disk, stale verdict, orphaned job, second writer) and the real damaged runs
of the second pass need LIGGGHTS and are tests (tests/test_run_integrity.py); the workflow cases here
run Snakemake on a finished run made by ``snakemake --touch -F`` (no LIGGGHTS) of
tests/data/tiny_config.yaml. The third pass's class 2 (issue 37: refusals that came late,
named the wrong thing or never came) has a block of its own, each case also a test. Before and
after::

    git archive 5184cd1 src config workflow profiles tests/data Snakefile | tar -x -C /tmp/before
    .venv/bin/python benchmarks/hardening_cases.py /tmp/before   # before the second pass
    .venv/bin/python benchmarks/hardening_cases.py .             # this tree

Takes several minutes on a loaded machine (one Python process per CLI case, one Snakemake
per workflow case); ``--no-workflow`` leaves the workflow cases out.
"""
import itertools
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(sys.argv[1]).resolve()
WORKFLOW = "--no-workflow" not in sys.argv
#: --only TEXT: run only the cases whose name holds TEXT
ONLY = sys.argv[sys.argv.index("--only") + 1] if "--only" in sys.argv else ""
sys.path.insert(0, str(ROOT / "src"))
import yaml

from granflow.core.errors import ConfigError
from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.model.material import SceneError

user = yaml.safe_load((ROOT / "config/config.yaml").read_text())
presets = ROOT / "config/presets"
smk = (ROOT / "workflow/rules/common.smk").read_text()

def resolve_scenes(cfg):
    c = gconfig.resolve(cfg, presets)
    for p in sweep.points(c):
        sweep.scene(c, p)
    sweep.hstop_cases(c)
    return c

def cfg_case(over, key):
    def run():
        try:
            resolve_scenes(gconfig.deep_merge(user, over))
        except (ConfigError, SceneError) as e:
            return "good" if key in str(e) else "ok"
        except Exception:  # noqa: BLE001 -- any other error is the case's failure
            return "bad"
        return "bad"
    return run

R = lambda id_, **kw: {"id": id_, "regime": "gravity", "lambda_over_d": 3, "theta": 24, "N": [62500], "gamma": [0], **kw}
cases = {}
for key, path in [("material.friction_pp", ("material","friction_pp")), ("material.d", ("material","d")),
                  ("material.youngs_modulus", ("material","youngs_modulus")),
                  ("timing.settle_time", ("timing","settle_time")), ("timing.segment_time", ("timing","segment_time")),
                  ("timing.launch_time", ("timing","launch_time")), ("timing.average_time", ("timing","average_time")),
                  ("timing.max_time", ("timing","max_time")),
                  ("steady.window", ("steady","window")), ("steady.drift_tolerance", ("steady","drift_tolerance")),
                  ("profiles.bin_width_over_d", ("profiles","bin_width_over_d")),
                  ("parallel.neighbor_skin_over_d", ("parallel","neighbor_skin_over_d")),
                  ("hstop.probe_time", ("hstop","probe_time")), ("hstop.h_max_over_d", ("hstop","h_max_over_d")),
                  ("box.lx_over_d", ("box","lx_over_d"))]:
    for v in (math.nan, math.inf):
        over = {}
        node = over
        for k in path[:-1]: node = node.setdefault(k, {})
        node[path[-1]] = v
        cases[f"{key} = {v}"] = cfg_case(over, key)
cases["segment_time 1e-12"] = cfg_case({"timing": {"segment_time": 1e-12}}, "segment_time")
cases["frequency 1e-9"] = cfg_case({"vibration": {"frequency": 1e-9}}, "frequency")
cases["lambda 0.01"] = cfg_case({"grid": [R("x", lambda_over_d=0.01)], "rows": "all"}, "lambda_over_d")
cases["lambda 1e-6"] = cfg_case({"grid": [R("x", lambda_over_d=1e-6)], "rows": "all"}, "lambda_over_d")
cases["samples_per_period 1e6"] = cfg_case({"timing": {"samples_per_period": 1000000}}, "samples_per_period")
cases["max_time < 2 windows"] = cfg_case({"timing": {"max_time": 0.98}, "steady": {"window": 0.5}}, "max_time")
cases["dump volume"] = cfg_case({"timing": {"samples_per_period": 200}, "box": {"lx_over_d": 300, "ly_over_d": 300}}, "GB")
cases["N = 0"] = cfg_case({"grid": [R("x", lambda_over_d=1, N=[1])], "rows": "all"}, "n_beads")
# (lambda/d = 1: a bed sphere smaller than a bead, the first pass's 0.2, is refused first now)
cases["base < bead"] = cfg_case({"box": {"lx_over_d": 0.5, "ly_over_d": 0.5}, "grid": [R("x", lambda_over_d=1)], "rows": "all"}, "lx_over_d")
cases["hstop.rows typo"] = cfg_case({"hstop": {"rows": {"flowrul": {}}}}, "flowrul")
cases["hstop.rows theta 2.8"] = cfg_case({"hstop": {"rows": {"flowrule": {"theta": [2.8]}}}}, "theta")
cases["collision regime"] = cfg_case({"grid": [R("a"), R("b", regime="vibration")], "rows": "all"}, "'b'")
cases["collision boxes"] = cfg_case({"grid": [R("a"), R("b")], "boxes": {"b": {"ly_over_d": 20}}, "rows": "all"}, "'b'")
cases["collision theta"] = cfg_case({"grid": [R("a"), R("b", theta=24.0000001)], "rows": "all"}, "'b'")
cases["collision lambda"] = cfg_case({"grid": [R("a"), R("b", lambda_over_d=3.0004)], "rows": "all"}, "'b'")

def name_case(theta, gamma):
    def run():
        c = gconfig.resolve({**user, "grid": [R("x", theta=theta, gamma=[gamma])], "rows": "all"}, presets)
        named = {"sweep.NUMBER_RE", "_N"}  # common.smk's names of sweep.NUMBER_RE
        g = re.search(r'gamma=(r"[^"]*"|sweep.NUMBER_RE|_N)', smk).group(1)
        rx = sweep.NUMBER_RE if g in named else g[2:-1]
        t = re.search(r'theta=(r"[^"]*"|sweep.NUMBER_RE|_N)', smk).group(1)
        rt = sweep.NUMBER_RE if t in named else t[2:-1]
        p = sweep.points(c)[0]
        return "good" if re.fullmatch(rx, p.wildcards["gamma"]) and re.fullmatch(rt, p.wildcards["theta"]) else "bad"
    return run
cases["name gamma 1e-5"] = name_case(24, 1e-5)
cases["name theta -0.0"] = name_case(-0.0, 0)

def yaml_case(text, want):
    def run():
        d = Path(tempfile.mkdtemp()); f = d / "c.yaml"; f.write_text(text)
        try:
            gconfig.load(f, presets_dir=presets)
        except ConfigError as e:
            return "good" if want in str(e) else "ok"
        except Exception:  # noqa: BLE001 -- any other error is the case's failure
            return "bad"
        return "bad"
    return run
cases["duplicate top-level key"] = yaml_case("fidelity: smoke\ntiming: {dt: 1.0e-4}\ntiming: {max_time: 9}\n", "twice")

def _limit_memory():
    """A case's process gets at most 4 GB of address space: an alias bomb on a tree that
    expands it fails there, not by starving the machine."""
    import resource
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

def cli_case(args, want, files=None, forbid_out=None, limit=False):
    def run():
        d = Path(tempfile.mkdtemp())
        for name, text in (files or {}).items():
            (d / name).parent.mkdir(parents=True, exist_ok=True)
            if isinstance(text, bytes):
                (d / name).write_bytes(text)
            else:
                (d / name).write_text(text)
        r = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(ROOT / 'src')!r}); from granflow import cli; sys.exit(cli.main(sys.argv[1:]))", *[a.format(d=d, root=ROOT) for a in args]],
                           capture_output=True, text=True, cwd=d, timeout=60, check=False,
                           preexec_fn=_limit_memory if limit else None)
        if "Traceback" in r.stderr or r.returncode == 0:
            return "bad"
        if forbid_out and (d / forbid_out).exists() and forbid_out.endswith(".part"):
            return "bad"
        return "good" if want in r.stderr and len(r.stderr.strip().splitlines()) == 1 else "ok"
    return run

sys.path.insert(0, str(ROOT / "src"))
import numpy as np

from granflow.engine.dump import format_snapshot

BOX = [[0, 0.048], [0, 0.048], [-0.006, 0.072]]
rng = np.random.default_rng(1)
def atoms(n=20, drop=None, **ch):
    c = {"type": np.ones(n), "x": rng.random(n)*0.04, "y": rng.random(n)*0.04, "z": 0.01+rng.random(n)*0.02,
         "vx": rng.random(n), "vy": rng.random(n), "vz": rng.random(n), "radius": np.full(n, 0.003)}
    for k, v in ch.items(): c[k] = c[k].copy(); c[k][3] = v
    if drop: del c[drop]
    return format_snapshot(0, c, BOX)
good = atoms()
cases["reduce X -o X"] = cli_case(["reduce", "a.dump", "-o", "a.dump"], "a.dump", {"a.dump": good})
cases["reduce empty"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump", {"a.dump": ""})
cases["reduce whitespace"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump", {"a.dump": "  \n"})
for col in ("radius", "vx", "type"):
    cases[f"reduce missing {col}"] = cli_case(["reduce", "a.dump", "-o", "p.nc", "--bed-type", "2"], col, {"a.dump": atoms(drop=col)})
cases["reduce zero atoms"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump", {"a.dump": good.replace("ATOMS\n20\n", "ATOMS\n0\n")})
cases["reduce negative atoms"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump", {"a.dump": good.replace("ATOMS\n20\n", "ATOMS\n-2\n")})
for opt, v in (("--width", "nan"), ("--z0", "nan"), ("--z0", "inf"), ("--width", "1e-12"), ("--density", "-2500")):
    cases[f"reduce {opt} {v}"] = cli_case(["reduce", "a.dump", "-o", "p.nc", opt, v], opt if opt != "--width" or v == "nan" else "bins", {"a.dump": good})
for k, v in (("z", 1e9), ("z", np.nan), ("radius", np.nan), ("vx", np.inf), ("radius", 0.0), ("radius", -0.003)):
    cases[f"reduce {k} = {v}"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump" if k != "z" or v != 1e9 else "bins", {"a.dump": atoms(**{k: v})})
cases["reduce last line cut"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump", {"a.dump": good[:-4]})
cases["reduce -o dir"] = cli_case(["reduce", "a.dump", "-o", "{d}"], "directory", {"a.dump": good}, forbid_out="p.nc.part")
cases["estimate yaml syntax"] = cli_case(["estimate", "c.yaml"], "c.yaml", {"c.yaml": "fidelity: smoke\ntiming: {dt: 1\n"})
cases["estimate top-level list"] = cli_case(["estimate", "c.yaml"], "c.yaml", {"c.yaml": "- a\n"})
cases["estimate inf time"] = cli_case(["estimate", "{root}/config/config.yaml", "--config-override", "timing.max_time=.inf"], "max_time")

# ---- second pass -------------------------------------------------------------------------------
#: (title, index of its first case) of each pass, in order: the tally counts them apart
PASSES = [("first pass", 0), ("second pass", len(cases))]
def accepted_case(over, check):
    """good when the config resolves and ``check(resolved)`` holds; bad otherwise."""
    def run():
        try:
            c = resolve_scenes(gconfig.deep_merge(user, over))
        except Exception:  # noqa: BLE001 -- any other error is the case's failure
            return "bad"
        return "good" if check(c) else "bad"
    return run

OWN = [R("x")]
cases["ablation id '..'"] = cfg_case({"ablation": {"variants": [{"id": "..", "dt": 5.0e-5}]}}, "ablation.variants[0].id")
cases["ablation id 'default'"] = cfg_case({"ablation": {"variants": [{"id": "default", "dt": 5.0e-5}]}}, "ablation.variants[0].id")
cases["ablation.rows typo v2O"] = cfg_case({"ablation": {"rows": {"v2O": {"N": [62500]}}}}, "ablation.rows.v2O")
cases["ablation.gravity_rows typo"] = cfg_case({"ablation": {"gravity_rows": {"g24": {}}}}, "ablation.gravity_rows.g24")
cases["ablation.flowrule.row typo"] = cfg_case({"ablation": {"flowrule": {"row": "flowrul"}}}, "ablation.flowrule.row")
cases["ablation.rows gamma not in row"] = cfg_case({"ablation": {"rows": {"v20": {"gamma": [9.9]}}}}, "ablation.rows.v20.gamma")
cases["partial convergence.timing merged"] = accepted_case(
    {"convergence": {"timing": {"average_time": 0.5}}},
    lambda c: c["convergence"]["timing"].get("settle_time") == 0.3 and c["convergence"]["timing"]["average_time"] == 0.5)
cases["partial convergence.hstop merged"] = accepted_case(
    {"convergence": {"hstop": {"theta": 24}}}, lambda c: c["convergence"]["hstop"].get("h_max_over_d") == 8)
cases["convergence.hstop h_min > h_max"] = cfg_case({"convergence": {"hstop": {"h_min_over_d": 9}}}, "convergence.hstop.h_max_over_d")
cases["convergence.timing typo key"] = cfg_case({"convergence": {"timing": {"averge_time": 1}}}, "averge_time")
cases["steady.window 1e-6"] = cfg_case({"steady": {"window": 1e-6}}, "steady.window")
cases["gamma 1e6 amplitude"] = cfg_case({"grid": [R("x", regime="vibration", gamma=[1e6])], "rows": "all"}, "149 m")
cases["rows {} with own grid"] = cfg_case({"grid": OWN, "rows": {}}, "'rows'")
cases["contact dumps counted (paper, 1000 per period)"] = cfg_case(
    {"fidelity": "paper", "timing": {"contact_samples_per_period": 1000}}, "contact")

def bomb_text():
    """About 330 bytes: ten levels of eight aliases, 8**10 (a billion) values expanded."""
    names = "abcdefghij"
    lines = ["fidelity: smoke", "a: &a [x,x,x,x,x,x,x,x]"]
    lines += [f"{n}: &{n} [{','.join([f'*{p}'] * 8)}]" for p, n in itertools.pairwise(names)]
    return "\n".join(lines) + "\n"

def safe(fn):
    def run():
        try:
            return fn()
        except subprocess.TimeoutExpired:
            return "bad"
    return run

cases["alias bomb: estimate"] = safe(cli_case(["estimate", "b.yaml"], "b.yaml", {"b.yaml": bomb_text()}, limit=True))
cases["non-UTF-8 config: estimate"] = cli_case(["estimate", "c.yaml"], "c.yaml", {"c.yaml": "fidelity: smoke\n# r\xe9sum\xe9\n".encode("latin-1")})
import os as _os


def reduce_fifo():
    d = Path(tempfile.mkdtemp()); (d / "a.dump").write_text(good); _os.mkfifo(d / "p.nc")
    r = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(ROOT / 'src')!r}); from granflow import cli; sys.exit(cli.main(sys.argv[1:]))", "reduce", "a.dump", "-o", "p.nc"],
                       capture_output=True, text=True, cwd=d, timeout=60, check=False)
    if r.returncode == 0 or "Traceback" in r.stderr or not (d / "p.nc").is_fifo():
        return "bad"
    return "good" if "p.nc" in r.stderr and len(r.stderr.strip().splitlines()) == 1 else "ok"
cases["reduce -o a non-regular file (a named pipe)"] = reduce_fifo
def boxed(box, **ch):
    c = {"type": np.ones(20), "x": rng.random(20)*0.04, "y": rng.random(20)*0.04, "z": 0.01+rng.random(20)*0.02,
         "vx": rng.random(20), "vy": rng.random(20), "vz": rng.random(20), "radius": np.full(20, 0.003)}
    return format_snapshot(0, c, box)
cases["reduce box 0 nan"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump", {"a.dump": boxed([[0, float("nan")], [0, 0.048], [-0.006, 0.072]])})
cases["reduce box reversed"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "a.dump", {"a.dump": boxed([[0, 0.048], [0.048, 0], [-0.006, 0.072]])})
from granflow.engine.dump import CONTACT_COLUMNS


def contacts(box=BOX, **ch):
    c = {n: rng.random(6) for n in CONTACT_COLUMNS}
    c["id1"], c["id2"], c["periodic"] = np.arange(6) + 1, np.arange(6) + 7, np.zeros(6)
    for k, (row, v) in ch.items(): c[k][row] = v
    return format_snapshot(0, {f"c_cpl[{i + 1}]": c[n] for i, n in enumerate(CONTACT_COLUMNS)}, box, local=True)
cases["reduce contact id 0"] = cli_case(["reduce", "a.dump", "-o", "p.nc", "--contacts", "c.contacts"], "c.contacts", {"a.dump": good, "c.contacts": contacts(id1=(2, 0))})
cases["reduce contacts nan box"] = cli_case(["reduce", "a.dump", "-o", "p.nc", "--contacts", "c.contacts"], "c.contacts", {"a.dump": good, "c.contacts": contacts(box=[[0, float("nan")], [0, 0.048], [-0.006, 0.072]])})
cases["reduce contacts with bed ids, no --bed-diameter"] = cli_case(["reduce", "a.dump", "-o", "p.nc", "--contacts", "c.contacts", "--n-bed", "5"], "--bed-diameter", {"a.dump": good, "c.contacts": contacts()})

def py_case(code, want, expect_rc=None):
    """A Python snippet run against the tree: good if it ends in one line naming ``want``."""
    def run():
        d = Path(tempfile.mkdtemp())
        r = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(ROOT / 'src')!r})\n" + code.format(d=d)],
                           capture_output=True, text=True, cwd=d, timeout=120, check=False)
        text = (r.stderr + (d / "job.log").read_text() if (d / "job.log").exists() else r.stderr).strip()
        if "Traceback" in text or r.returncode == 0:
            return "bad"
        return "good" if want in text and len(r.stderr.strip().splitlines()) == 1 else "ok"
    return run

cases["Ctrl-C in granflow estimate"] = py_case(
    "from granflow import cli\ndef boom(a): raise KeyboardInterrupt\ncli._cmd_estimate = boom\n"
    "sys.exit(cli.main(['estimate', 'x.yaml']))", "interrupted")
cases["transient full disk in a job (IncompleteOutputError)"] = py_case(
    "from granflow.core import joblog\nfrom granflow.engine.verify import IncompleteOutputError\n"
    "joblog.start('{d}/job.log')\nraise IncompleteOutputError('seg0003.bin: 2 snapshot(s), expected 5 (a full disk?)')",
    "seg0003.bin")
cases["disk full OSError in a job"] = py_case(
    "from granflow.core import joblog\njoblog.start('{d}/job.log')\n"
    "raise OSError(28, 'No space left on device', 'seg0003.bin')", "seg0003.bin")
cases["Ctrl-C in a job"] = py_case(
    "from granflow.core import joblog\njoblog.start('{d}/job.log')\nraise KeyboardInterrupt", "interrupted")
cases["reversed README markers"] = py_case(
    "from pathlib import Path\nfrom granflow import cli\np = Path('README.md')\n"
    "p.write_text('a\\n' + cli.HEADLINE_END + '\\nx\\n' + cli.HEADLINE_BEGIN + '\\n')\n"
    "try:\n    cli.set_headline(p, 'new')\nexcept ValueError as e:\n    print(e, file=sys.stderr); sys.exit(2)\n",
    "README.md")
cases["corrupt netCDF: granflow plot"] = py_case(
    "from pathlib import Path\nfrom granflow import cli\n"
    "nc = Path('scenes/theta~24/N~12500/gamma~0/dl~0.333/profiles.nc'); nc.parent.mkdir(parents=True)\n"
    "nc.write_bytes(b'CDF garbage' * 9)\n"
    "sys.exit(cli.main(['plot', 'theta~24/N~12500/gamma~0/dl~0.333', '--results', '.']))", "profiles.nc")

# ---- second pass, the workflow: a finished run (snakemake --touch -F) of the tiny config --------
import shutil

SMK = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]
ENV = {**_os.environ, "PYTHONPATH": str(ROOT / "src")}
SCENE = "theta~24/N~12500/gamma~0/dl~0.333"

def scene_run(d):
    """The directory (under results/scenes) of SCENE's run in the tiny study ``d``: the point's
    name, its tag of inputs unlike the reproduction's, its seed."""
    return next((d / "results/scenes" / SCENE).glob("**/run")).parent.relative_to(d / "results/scenes")

def run_smk(d, *args, timeout=600, limit=False):
    return subprocess.run(SMK + ["-d", str(d), *args], capture_output=True, text=True, env=ENV,
                          check=False,
                          timeout=timeout, preexec_fn=_limit_memory if limit else None)

def planned(d, *targets):
    r = run_smk(d, "-n", "--cores", "1", "--quiet", "rules", *targets)
    if r.returncode != 0:
        return None
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", r.stdout + r.stderr, re.MULTILINE) if m.group(1) != "total"}

_TOUCHED = []
def touched():
    """A copy of a finished tiny run (every job recorded by --touch -F)."""
    if not _TOUCHED:
        d = Path(tempfile.mkdtemp()) / "w"
        (d / "config").mkdir(parents=True)
        shutil.copy(ROOT / "tests/data/tiny_config.yaml", d / "config/config.yaml")
        made = [line.split("\t")[0] for line in run_smk(d, "--summary", "--cores", "1").stdout.splitlines()[1:]]
        # and the benchmark files, which --summary does not list: a job missing one is rerun
        made += re.findall(r"^    benchmark: (\S+)$", run_smk(d, "-n", "-F", "--cores", "1").stdout, re.MULTILINE)
        for name in made:
            f = d / name; f.parent.mkdir(parents=True, exist_ok=True); f.touch()
        run_smk(d, "--touch", "-F", "--cores", "1")
        _TOUCHED.append(d)
    copy = Path(tempfile.mkdtemp()) / "w"
    shutil.copytree(_TOUCHED[0], copy, symlinks=True)
    return copy

def edit_config(d, fn):
    cfg = yaml.safe_load((d / "config/config.yaml").read_text()); fn(cfg)
    (d / "config/config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))

def cosmetic_case(fn, what="simulate"):
    def run():
        d = touched(); edit_config(d, fn); p = planned(d)
        return "bad" if p is None or what in p else "good"
    return run

def setin(path, value):
    def fn(cfg):
        node = cfg
        for k in path[:-1]: node = node.setdefault(k, {})
        node[path[-1]] = value
    return fn

def rename_row(cfg): cfg["grid"][0]["id"] = "t24renamed"
def as_float(cfg): cfg["grid"][0]["theta"] = 24.0; cfg["timing"]["dt"] = 0.0001; cfg["material"] = {"density": 2500}
if WORKFLOW:
    cases["workflow: timing.thermo_every 1000 -> 500 reruns no simulate"] = cosmetic_case(setin(("timing", "thermo_every"), 500))
    cases["workflow: limits.max_dump_gb reruns no reduce"] = cosmetic_case(setin(("limits", "max_dump_gb"), 50), "reduce_profiles")
    cases["workflow: parallel.beads_per_rank reruns no reduce"] = cosmetic_case(setin(("parallel", "beads_per_rank"), 2000), "reduce_profiles")
    cases["workflow: parallel.neighbor_skin_over_d reruns no simulate"] = cosmetic_case(setin(("parallel", "neighbor_skin_over_d"), 0.7))
    cases["workflow: renamed row id reruns no reduce"] = cosmetic_case(rename_row, "reduce_profiles")
    cases["workflow: 24.0 for 24, 2500 for 2500.0 rerun no reduce"] = cosmetic_case(as_float, "reduce_profiles")
    def control():
        d = touched(); edit_config(d, setin(("material", "friction_pp"), 0.45)); p = planned(d)
        return "good" if p and p.get("simulate") == 2 else "bad"
    cases["workflow: a result key (friction) still reruns both simulations"] = control
    def sweep_deleted():
        d = touched(); (d / "results/sweep/sweep.nc").unlink(); p = planned(d)
        return "good" if p and p.get("collect_sweep") == 1 else "bad"
    cases["workflow: deleted sweep.nc is redone"] = sweep_deleted
    def hostile_ablation():
        d = touched(); run = d / "results/scenes" / SCENE
        before = {q: q.stat().st_mtime_ns for q in run.rglob("*")}
        edit_config(d, setin(("ablation",), {"rows": {"t24": {}}, "gravity_rows": {}, "flowrule": {"theta": []},
                                             "variants": [{"id": "..", "dt": 5.0e-5}]}))
        r = run_smk(d, "-n", "--cores", "1", "ablation")
        if r.returncode == 0:
            return "bad"  # accepted: its jobs write through results/ablation/../scenes
        unchanged = {q: q.stat().st_mtime_ns for q in run.rglob("*")} == before
        return "good" if unchanged and "ablation.variants[0].id" in r.stdout + r.stderr else "ok"
    cases["workflow: ablation id '..' refused before anything runs"] = hostile_ablation
    # the second pass's damaged kept dumps and garbage profiles.nc now heal: the third pass
    # runs them on a real finished study (third_pass_heal_cases)
    def bomb_dry_run():
        d = touched(); (d / "b.yaml").write_text(bomb_text())
        try:
            r = run_smk(d, "-n", "--cores", "1", "--configfile", str(d / "b.yaml"), timeout=120,
                        limit=True)
        except subprocess.TimeoutExpired:
            return "bad"
        out = r.stdout + r.stderr
        if r.returncode == 0 or "MemoryError" in out:
            return "bad"
        return "good" if "b.yaml: " in out else "ok"  # the file named by the message
    cases["workflow: alias bomb in snakemake -n"] = bomb_dry_run


# ---- third pass, classes 1 and 3 (issue 37): every damaged file heals in one run; an
# interrupted run, a full disk, a killed LIGGGHTS and a malformed override say what they are;
# no command writes before it has checked all its outputs. The healing, interrupt and
# full-disk cases run LIGGGHTS on tiny studies (tests/data/heal_config.yaml once, about a
# minute, then one Snakemake run per case); --no-workflow leaves them out.
PASSES.append(("third pass, classes 1 and 3", len(cases)))
import json as _json
import signal as _signal
import time


def third_pass_heal_cases():
    """Classes 1 and 3 of the third pass, added to ``cases``."""
    cases["override: malformed timing={dt: 1e-4 names the key and shows the text"] = cli_case(
        ["estimate", "{root}/config/config.yaml", "--config-override", "timing={{dt: 1e-4"],
        "--config-override 'timing={dt: 1e-4': the value of config key 'timing'")

    def headline_tree(d):
        from matplotlib import image

        from granflow.analysis.fit_table import COLUMNS
        (d / "results/figures").mkdir(parents=True); (d / "results/tables").mkdir()
        image.imsave(d / "results/figures/fig03.png", np.zeros((10, 20, 3)))
        (d / "results/tables/fits.csv").write_text(",".join(COLUMNS) + "\n")
        (d / "docs").mkdir(); (d / "docs/fig03.png").write_bytes(b"old")
        (d / "docs/headline.md").write_text("old\n")

    def writes_first(args, want, prepare):
        """good: refused in one line naming ``want``, and no file of ``d/docs`` changed."""
        def run():
            d = Path(tempfile.mkdtemp()); prepare(d)
            before = {p: p.read_bytes() for p in d.rglob("*") if p.is_file()}
            r = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(ROOT / 'src')!r}); from granflow import cli; sys.exit(cli.main(sys.argv[1:]))", *[a.format(d=d) for a in args]],
                               capture_output=True, text=True, cwd=d, timeout=120, check=False)
            after = {p: p.read_bytes() for p in d.rglob("*") if p.is_file()}
            if r.returncode == 0 or "Traceback" in r.stderr or after != before:
                return "bad"
            return "good" if want.format(d=d) in r.stderr and len(r.stderr.strip().splitlines()) == 1 else "ok"
        return run

    def readme(mode):
        def prepare(d):
            headline_tree(d)
            if mode != "missing":
                (d / "README.md").write_text("<!-- headline:begin -->\nx\n<!-- headline:end -->\n")
                (d / "README.md").chmod(0o444)
        return prepare
    for mode in ("missing", "read-only"):
        cases[f"headline --readme {mode}: nothing written"] = writes_first(
            ["headline", "--results", "{d}/results", "--out", "{d}/docs", "--readme", "{d}/README.md"],
            "{d}/README.md", readme(mode))

    def page_read_only(d):
        headline_tree(d); (d / "docs/headline.md").chmod(0o444)
    cases["headline read-only headline.md: no thumbnail written"] = writes_first(
        ["headline", "--results", "{d}/results", "--out", "{d}/docs"], "{d}/docs/headline.md", page_read_only)

    def provenance_read_only(d):
        (d / "docs").mkdir(); (d / "docs/fits_per_seed.csv").write_text("old\n")
        (d / "docs/provenance.json").write_text("{}\n"); (d / "docs/provenance.json").chmod(0o444)
    cases["vibration store read-only provenance.json: no file written"] = writes_first(
        ["vibration", "store", "{d}/docs", "--moving", "{d}/m", "--still", "{d}/s"],
        "{d}/docs/provenance.json", provenance_read_only)

    def figure_read_only(d):
        (d / "docs").mkdir(); (d / "docs/vibration-profiles.png").write_bytes(b"old")
        (d / "docs/vibration-profiles.png").chmod(0o444)
    cases["vibration figure read-only png: refused before drawing"] = writes_first(
        ["vibration", "figure", "{d}/none", "--out", "{d}/docs"], "{d}/docs/vibration-profiles.png",
        figure_read_only)

    killed = ("import os, struct\nfrom pathlib import Path\n"
              "from granflow.engine import liggghts_run, verify\n"
              "exe = Path('fake'); exe.write_text('#!/bin/sh\\nkill -9 $$\\n'); exe.chmod(0o755)\n"
              "os.environ['GRANFLOW_LIGGGHTS'] = str(exe.resolve())\n"
              "v = b'Version LIGGGHTS-PUBLIC 3.8.0'\n"
              "Path('seg0002.restart').write_bytes(b'\\0' * 4 + struct.pack('<i', len(v)) + v + b'\\0' * 64)\n"
              "try:\n    verify.check_restart_readable('seg0002.restart')\n"
              "except Exception as e:\n    print(f'{{type(e).__name__}}: {{e}}', file=sys.stderr); sys.exit(2)\n")
    cases["killed LIGGGHTS reading a restart back: said killed"] = py_case(killed, "killed by SIGKILL")

    def full_disk():
        """A tiny scene settled on a 3 MiB tmpfs with 48 kB left (root only)."""
        d = Path(tempfile.mkdtemp()); mnt = d / "mnt"; mnt.mkdir()
        if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mnt)],
                          capture_output=True, check=False).returncode != 0:
            print("      (full disk: no tmpfs can be mounted here, not root: untested)")
            return "ok"
        code = ("import os, sys\nsys.path.insert(0, sys.argv[2])\nfrom pathlib import Path\n"
                "from helpers import tiny_scene\nfrom granflow.model.scene import Timing\n"
                "from granflow.run.simulate import FixedController, simulate\n"
                "mnt = Path(sys.argv[1]); st = os.statvfs(mnt)\n"
                "(mnt / 'filler').write_bytes(b'\\0' * (st.f_bavail * st.f_frsize - 48_000))\n"
                "scene = tiny_scene(n_particles=200, timing=Timing(dt=1e-4, settle_time=0.1, tilt_time=0.05,"
                " segment_time=0.049, max_time=0.098, average_time=0.049))\n"
                "try:\n    simulate(scene, mnt / 'run', controller=FixedController(transient_time=0.098), log=lambda _: None)\n"
                "except Exception as e:\n    print(f'{type(e).__name__}: {e}', file=sys.stderr); sys.exit(2)\n")
        try:
            r = subprocess.run([sys.executable, "-c", code, str(mnt), str(ROOT / "tests")], env=ENV,
                               capture_output=True, text=True, timeout=300, check=False)
        finally:
            subprocess.run(["umount", "-l", str(mnt)], check=False)
        if r.returncode == 0 or "Traceback" in r.stderr:
            return "bad"
        return "good" if re.search(r"the disk holding \S+ is full \(.* free of .*\)", r.stderr) else "ok"
    cases["full disk while settling: the disk named, with its free space"] = full_disk

    if not WORKFLOW:
        return

    def interrupted(how):
        """A tiny study's first run, stopped once its first simulation has started."""
        def run():
            d = Path(tempfile.mkdtemp()) / "w"; (d / "config").mkdir(parents=True)
            shutil.copy(ROOT / "tests/data/tiny_config.yaml", d / "config/config.yaml")
            err = d / "smk.err"
            with open(err, "w") as fh:
                # as from a terminal: SIGINT not inherited ignored (a handler here is not inherited)
                before = _signal.signal(_signal.SIGINT, _signal.default_int_handler)
                proc = subprocess.Popen(SMK + ["-d", str(d), "--cores", "2"], env=ENV, stdout=subprocess.DEVNULL,
                                        stderr=fh, start_new_session=True)
                _signal.signal(_signal.SIGINT, before)
            try:
                deadline = time.monotonic() + 300
                while not list((d / "results/scenes").glob("**/run/settle.in")):
                    if proc.poll() is not None or time.monotonic() > deadline:
                        return "bad"
                    time.sleep(0.2)
                if how == "SIGTERM":
                    proc.send_signal(_signal.SIGTERM)
                else:
                    _os.killpg(proc.pid, _signal.SIGINT)
                code = proc.wait(timeout=300)
            finally:
                if proc.poll() is None:
                    _os.killpg(proc.pid, _signal.SIGKILL)
            text = err.read_text()
            end = text[text.rfind("granflow summary: "):]  # a job cut in its imports may print
            if code == 0 or "Traceback" in end:           # a traceback of its own above
                return "bad"
            said = "granflow: interrupted by " in end
            misleads = "did not complete successfully" in text
            return "good" if said and not misleads else "ok" if said else "bad"
        return run
    cases["workflow: SIGTERM says the run was interrupted"] = interrupted("SIGTERM")
    cases["workflow: Ctrl-C says the run was interrupted"] = interrupted("Ctrl-C")

    _FINISHED = []
    def finished_heal_study():
        """A copy of a finished tiny study with every kind of file (LIGGGHTS, once)."""
        if not _FINISHED:
            d = Path(tempfile.mkdtemp()) / "w"; (d / "config").mkdir(parents=True)
            shutil.copy(ROOT / "tests/data/heal_config.yaml", d / "config/config.yaml")
            r = run_smk(d, "--cores", "2", "all", "phase", timeout=1800)
            if r.returncode != 0:
                raise RuntimeError(f"the tiny study did not finish: {(r.stdout + r.stderr)[-300:]}")
            _FINISHED.append(d)
        copy = Path(tempfile.mkdtemp()) / "w"
        shutil.copytree(_FINISHED[0], copy, symlinks=True)
        return copy

    def damage(path, how):
        data = path.read_bytes()
        if how == "garbage":
            path.write_bytes(b"not what it should be\n" * 20)
        elif how == "delete":
            path.unlink()
        else:
            path.write_bytes(data[: {"cut": 100, "cut10": 10, "half": len(data) // 2}[how]])

    def healed(pattern, how, dumps=None, rebuilt=1):
        """good: one run finishes the study again (rc 0), naming the damaged file in one
        line and counting it rebuilt, and nothing is left to do; ok: it finishes only
        in a second run; bad: it fails twice."""
        def run():
            d = finished_heal_study()
            (path,) = sorted((d / "results").glob(pattern))
            if dumps:  # the run's kept dumps: cut or deleted (the lost run: every one gone)
                run_dir = path.parent / "run" if path.name == "profiles.nc" else path.parent
                reduced = _json.loads((run_dir / "manifest.json").read_text())["reduced_segments"]
                kept = [run_dir / f"seg{k:04d}.bin" for k in reduced]
                for dump in (sorted(run_dir.glob("seg*.bin")) if dumps == "all" else kept[-1:]):
                    damage(dump, "delete" if dumps in ("all", "delete") else "half")
            if how:
                damage(path, how)
            r = run_smk(d, "--cores", "2", "all", "phase", timeout=1800)
            out = r.stdout + r.stderr
            if r.returncode != 0:
                again = run_smk(d, "--cores", "2", "all", "phase", timeout=1800)
                return "ok" if again.returncode == 0 else "bad"
            lines = [ln for ln in out.splitlines() if ln.startswith("granflow heal: ")]
            named = how == "delete" or (len(lines) == rebuilt and f"{rebuilt} rebuilt damaged files" in out)
            dry = run_smk(d, "-n", "--cores", "1", "all", "phase")
            done = "Nothing to be done" in dry.stdout + dry.stderr
            return "good" if named and done and "Traceback" not in out else "ok"
        return run

    SCENE24 = "scenes/theta~24/*/*/*/*/seed~1"
    for name, pattern, how in (
            ("garbage scene profiles.nc", f"{SCENE24}/profiles.nc", "garbage"),
            ("truncated scene profiles.nc", f"{SCENE24}/profiles.nc", "cut"),
            ("cut sweep.nc", "sweep/sweep.nc", "cut"),
            ("hstop.json cut to 10 bytes", "hstop/*/*/*/*/seed~1/hstop.json", "cut10"),
            ("hstop.json deleted", "hstop/*/*/*/*/seed~1/hstop.json", "delete"),
            ("h_stop chain step cut", "hstop/*/*/*/*/seed~1/step~0.json", "cut10"),
            ("cut hstop.nc", "hstop/hstop.nc", "cut"),
            ("phase.nc cut to 100 bytes", "phase/phase.nc", "cut"),
            ("phase chain summary cut", "phase/*/*/*/*/phase.json", "cut10"),
            ("garbage fits.nc", "fits/fits.nc", "garbage"),
            ("cut fits.csv", "tables/fits.csv", "cut"),
            ("cut report page", "report/fits.html", "cut"),
            ("cut headline page", "report/headline.md", "cut"),
            ("cut figure", "figures/fig04.png", "cut")):
        cases[f"heal: {name} heals in one run"] = healed(pattern, how)
    cases["heal: a cut kept dump redoes its run in one run"] = healed(f"{SCENE24}/run/manifest.json", None, "half")
    cases["heal: a deleted kept dump redoes its run in one run"] = healed(f"{SCENE24}/run/manifest.json", None, "delete")
    cases["heal: a lost run (profiles.nc garbage, dumps gone) is run again"] = healed(
        f"{SCENE24}/profiles.nc", "garbage", "all", rebuilt=2)


third_pass_heal_cases()


# ---- third pass (issue 37, class 2): refusals that came late, named the wrong thing, or never
# came. Each case is also a test (tests/test_refusals_*.py, test_schema_bounds.py). -----------
PASSES.append(("third pass, class 2 (refusals)", len(cases)))
cases["seeds: [99999999999999999999]"] = cfg_case({"seeds": [99999999999999999999]}, "seeds[0]")
cases["estimate: seeds: [99999999999999999999]"] = cli_case(
    ["estimate", "c.yaml"], "seeds[0]", {"c.yaml": "seeds: [99999999999999999999]\n"})
cases["study: reproduction with a grid of your own"] = cfg_case(
    {"study": "reproduction", "grid": [R("x")], "rows": "all"}, "'study'")
cases["own grid: ablation.flowrule.row written with its default is the same config"] = accepted_case(
    {"grid": OWN, "rows": "all", "ablation": {"flowrule": {"row": "flowrule"}}},
    lambda c: c == resolve_scenes(gconfig.deep_merge(user, {"grid": OWN, "rows": "all"})))
cases["phase angles, no h_over_d, at smoke: the default said so"] = cfg_case(
    {"fidelity": "smoke", "phase": {"protocols": {"rest": [15.0]}}}, "is its default")


def estimate_fifo():
    d = Path(tempfile.mkdtemp()); _os.mkfifo(d / "c.yaml")
    try:
        r = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(ROOT / 'src')!r}); from granflow import cli; sys.exit(cli.main(sys.argv[1:]))", "estimate", "c.yaml"],
                           capture_output=True, text=True, cwd=d, timeout=60, check=False)
    except subprocess.TimeoutExpired:
        return "bad"  # blocked on the pipe
    if r.returncode == 0 or "Traceback" in r.stderr:
        return "bad"
    return "good" if "c.yaml" in r.stderr and len(r.stderr.strip().splitlines()) == 1 else "ok"
cases["estimate on a named pipe"] = estimate_fifo


def z_twice():
    head, _, rows = good.partition("ITEM: ATOMS type x y z vx vy vz radius\n")
    return head + "ITEM: ATOMS type x y z vx vy vz radius z\n" + "".join(
        f"{line} 1.0\n" for line in rows.splitlines())
cases["reduce: z twice in the ATOMS header"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "z named twice", {"a.dump": z_twice()})
def with_ids(ids):
    n = len(ids)
    c = {"id": np.asarray(ids, float), "type": np.ones(n), "x": rng.random(n)*0.04, "y": rng.random(n)*0.04,
         "z": 0.01+rng.random(n)*0.02, "vx": rng.random(n), "vy": rng.random(n), "vz": rng.random(n), "radius": np.full(n, 0.003)}
    return format_snapshot(0, c, BOX)
cases["reduce: one atom id twice"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "atom id 3 appears 2 times", {"a.dump": with_ids([1, 2, 3, 3, 5])})
cases["reduce: atom id 0"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "id = 0.0", {"a.dump": with_ids([1, 2, 0, 4, 5])})
cases["reduce: ITEM: ENTRIES after NUMBER OF ATOMS"] = cli_case(["reduce", "a.dump", "-o", "p.nc"], "'ITEM: ATOMS ...'", {"a.dump": good.replace("ITEM: ATOMS", "ITEM: ENTRIES")})
cases["headline: fits.csv with the wrong columns"] = cli_case(
    ["headline", "--results", "results", "--out", "docs"], "fits.csv: no column(s)",
    {"results/tables/fits.csv": "law,parameter,verdict\nx,y,z\n"})


def ladder_nested_study():
    """A `study:` in the user's config file: the ladder's nested study builds the targets the
    ladder asks of it (it died with "No rule to produce results/fits/fits.nc")."""
    import inspect

    from granflow.studies import ladder
    d = Path(tempfile.mkdtemp())
    cfg = d / "mine.yaml"
    cfg.write_text((ROOT / "tests/data/tiny_config.yaml").read_text() + "study: mine\n")
    kw = {"study": "mine"} if "study" in inspect.signature(ladder.study_command).parameters else {}
    cmd = ladder.study_command(ladder.rung("quick"), 1, snakemake=SMK[:3], snakefile=ROOT / "Snakefile",
                               configfiles=[cfg], workdir=d / "results/study~mine/ladder/quick/seed~1",
                               cores=1, **kw)
    r = subprocess.run(cmd[:3] + ["-n"] + cmd[3:], capture_output=True, text=True, env=ENV,
                       check=False, timeout=600)
    if r.returncode == 0:
        return "good"
    return "bad" if "No rule to produce" in r.stdout + r.stderr else "ok"
cases["ladder: a study in the config file, passed to the nested study"] = ladder_nested_study
if WORKFLOW:
    def smk_refusal(args, want):
        def run():
            r = run_smk(touched(), "-n", "--cores", "1", *args)
            out = r.stdout + r.stderr
            if r.returncode == 0 or "Traceback (most recent" in out:
                return "bad"
            return "good" if want in out and "PeriodicWildcardError" not in out else "ok"
        return run
    cases["workflow: seeds: [99999999999999999999] in snakemake -n"] = smk_refusal(
        ["--config", "seeds=[99999999999999999999]"], "config key 'seeds[0]'")
    cases["workflow: study=reproduction in snakemake -n"] = smk_refusal(
        ["--config", "study=reproduction"], "config key 'study'")
    def ladder_under_study():
        r = run_smk(touched(), "-n", "--cores", "1", "--config", "study=mine",
                    "ladder={rungs: [quick], seeds: [1]}", "--", "ladder")
        out = r.stdout + r.stderr
        if r.returncode != 0:
            return "bad"
        inside = "results/study~mine/ladder/quick/seed~1/fits.nc" in out
        return "good" if inside and not re.search(r"(^|[\s,])results/ladder/", out) else "bad"
    cases["workflow: the ladder of a study lives under its study directory"] = ladder_under_study
    def rerun_nothing(fn):
        def run():
            d = touched(); edit_config(d, fn); p = planned(d)
            return "bad" if p is None or {"simulate", "reduce_profiles", "collect_sweep"} & set(p) else "good"
        return run
    cases["workflow: bed.coverage_reading: area written out reruns nothing"] = rerun_nothing(
        setin(("bed", "coverage_reading"), "area"))
    def every_value_written(cfg):
        full = gconfig.load(ROOT / "tests/data/tiny_config.yaml", presets_dir=ROOT / "config/presets")
        for sec in ("material", "bed", "vibration", "timing", "steady", "profiles", "parallel",
                    "limits", "analysis", "hstop"):
            cfg[sec] = full[sec]
        cfg["bed"]["coverage_reading"] = "area"
    cases["workflow: every scene key written with the value it has when left out reruns nothing"] = rerun_nothing(every_value_written)


counts = {"good": 0, "ok": 0, "bad": 0}
out = {}
for name, fn in cases.items():
    if ONLY not in name:
        continue
    shown = name
    try:
        r = fn()
    except Exception as e:  # noqa: BLE001 -- a case that raises is a bad case
        r = "bad"
        shown = f"{name} ({type(e).__name__}: {str(e)[:80]})"
    out[name] = r
    counts[r] += 1
    print(f"{r:5s} {shown}", flush=True)
names = list(cases)
for i, (title, start) in enumerate(PASSES):
    end = PASSES[i + 1][1] if i + 1 < len(PASSES) else len(names)
    part = [out[n] for n in names[start:end] if n in out]
    if part:
        c = {k: part.count(k) for k in counts}
        print(f"{title}: {len(part)} cases: {c['good']} good, {c['ok']} ok, {c['bad']} bad")
print(f"{sum(counts.values())} cases: {counts['good']} good, {counts['ok']} ok, {counts['bad']} bad")
