"""Issue 16's listed config and CLI cases, run against a granflow tree: good / ok / bad each.

``good``: refused with a message naming the key (or file, or option); ``ok``: refused, but
the message does not name it or takes more than one line; ``bad``: accepted, or a Python
traceback. The run-level cases (full disk, stale verdict, orphaned job, second writer) need
LIGGGHTS and are tests (tests/test_run_integrity.py). Before and after::

    git archive 40c62e5 src config workflow | tar -x -C /tmp/granflow-before
    .venv/bin/python benchmarks/hardening_cases.py /tmp/granflow-before   # before issue 16
    .venv/bin/python benchmarks/hardening_cases.py .                      # this tree

Takes about a minute (one Python process per CLI case).
"""
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(sys.argv[1]).resolve()
sys.path.insert(0, str(ROOT / "src"))
import yaml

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
        except (gconfig.ConfigError, SceneError) as e:
            return "good" if key in str(e) else "ok"
        except Exception as e:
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
cases["N = 0"] = cfg_case({"grid": [R("x", lambda_over_d=1, N=[1])], "rows": "all"}, "N")
cases["base < bead"] = cfg_case({"box": {"lx_over_d": 0.5, "ly_over_d": 0.5}, "grid": [R("x", lambda_over_d=0.2)], "rows": "all"}, "lx_over_d")
cases["hstop.rows typo"] = cfg_case({"hstop": {"rows": {"flowrul": {}}}}, "flowrul")
cases["hstop.rows theta 2.8"] = cfg_case({"hstop": {"rows": {"flowrule": {"theta": [2.8]}}}}, "theta")
cases["collision regime"] = cfg_case({"grid": [R("a"), R("b", regime="vibration")], "rows": "all"}, "'b'")
cases["collision boxes"] = cfg_case({"grid": [R("a"), R("b", N=[31250])], "boxes": {"b": {"ly_over_d": 20}}, "rows": "all"}, "'b'")
cases["collision theta"] = cfg_case({"grid": [R("a"), R("b", theta=24.0000001)], "rows": "all"}, "'b'")
cases["collision lambda"] = cfg_case({"grid": [R("a"), R("b", lambda_over_d=3.0004)], "rows": "all"}, "'b'")

def name_case(theta, gamma):
    def run():
        c = gconfig.resolve({**user, "grid": [R("x", theta=theta, gamma=[gamma])], "rows": "all"}, presets)
        g = re.search(r'gamma=(r"[^"]*"|sweep.NUMBER_RE)', smk).group(1)
        rx = sweep.NUMBER_RE if g == "sweep.NUMBER_RE" else g[2:-1]
        t = re.search(r'theta=(r"[^"]*"|sweep.NUMBER_RE)', smk).group(1)
        rt = sweep.NUMBER_RE if t == "sweep.NUMBER_RE" else t[2:-1]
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
        except gconfig.ConfigError as e:
            return "good" if want in str(e) else "ok"
        except Exception:
            return "bad"
        return "bad"
    return run
cases["duplicate top-level key"] = yaml_case("fidelity: smoke\ntiming: {dt: 1.0e-4}\ntiming: {max_time: 9}\n", "twice")

def cli_case(args, want, files=None, forbid_out=None):
    def run():
        d = Path(tempfile.mkdtemp())
        for name, text in (files or {}).items():
            (d / name).write_text(text)
        r = subprocess.run([sys.executable, "-c", "import sys; sys.path.insert(0, %r); from granflow import cli; sys.exit(cli.main(sys.argv[1:]))" % str(ROOT / "src"), *[a.format(d=d, root=ROOT) for a in args]],
                           capture_output=True, text=True, cwd=d, timeout=60)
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

counts = {"good": 0, "ok": 0, "bad": 0}
out = {}
for name, fn in cases.items():
    try:
        r = fn()
    except Exception as e:
        r = "bad"
    out[name] = r
    counts[r] += 1
for name, r in out.items():
    print(f"{r:5s} {name}")
print(f"{len(cases)} cases: {counts['good']} good, {counts['ok']} ok, {counts['bad']} bad")
