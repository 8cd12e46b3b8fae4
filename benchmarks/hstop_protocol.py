"""h_stop by the step-down protocol against its knobs, each branch from one entry state.

For each (theta, seed): one entry probe (a pile launched at theta at ``--entry-over-d``,
checked flowing for the longest T_obs asked) is run once; every value of ``--t-obs``
(and of ``--step-over-d``) then runs its own chain from that same flowing state
(granflow.run.hstop_chain.run_chain). Prints one row per chain and writes it as JSON
lines to ``ROOT/rows.jsonl``; rerunning resumes every chain where it stopped. ``--collect
OUT ROOT...`` writes what the tables of docs/explanation/hstop.md are printed from
(``granflow hstop-tables``): OUT/rows.jsonl and OUT/probes.jsonl.

    .venv/bin/python benchmarks/hstop_protocol.py ROOT --theta 23 24 25 --seeds 1 2 \\
        --t-obs 2.45 4.9 9.8 19.6
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from granflow.cli import parse_overrides
from granflow.model import config as granflow_config
from granflow.model import sweep
from granflow.model.scene import n_for_height
from granflow.run import chain, chain_run, hstop_chain

PROJECT = Path(__file__).resolve().parents[1]


def chain_settings(config: dict, t_obs: float, step: float) -> dict:
    """The chain's settings: the config's, with this T_obs and step, converged within half a
    step (the protocol's resolution)."""
    hs = {**config["hstop"], "observation_time": t_obs, "step_over_d": step,
          "tolerance_over_d": step / 2}
    return {k: hs[k] for k in hstop_chain.SETTINGS_KEYS}


def entry(root: Path, params: dict, n_range: tuple[int, int], settings: dict,
          n_entry: int) -> Path:
    """The shared entry: the first steps of a chain entering at ``n_entry`` beads (galloping
    up while its launched piles arrest) up to its first flowing probe; that step file."""
    root.mkdir(parents=True, exist_ok=True)
    previous = None
    entering = hstop_chain.StepDownChain.of(root, scene_params=params, n_min=n_range[0],
                                            n_max=n_range[1], settings=settings,
                                            n_entry=n_entry)
    for k in range(int(settings["max_probes"])):
        step = chain_run.step_path(root, k)
        if not step.exists():
            entering.step(previous, step, print)
        previous = step
        rec = json.loads(step.read_text())
        if rec["probes"][-1]["verdict"] == "flowing" or rec["status"] != "probing":
            break
    return previous


def entry_cost(entry_step: Path) -> float:
    """Bead-seconds of the entry's probes (every branch of the case shares them)."""
    return float(sum(p["bead_seconds"] for p in json.loads(entry_step.read_text())["probes"]))


def branch(entry_root: Path, entry_step: Path, root: Path, settings: dict) -> Path:
    """A chain in ``root`` that starts from the entry's probes, under its own settings."""
    root.mkdir(parents=True, exist_ok=True)
    rec = json.loads(entry_step.read_text())
    k = len(rec["probes"]) - 1
    first = root / f"step~{k}.json"
    if not first.exists():
        for j in range(k + 1):
            src, dst = chain_run.probe_dir(entry_root, j), chain_run.probe_dir(root, j)
            if not dst.exists():
                shutil.copytree(src, dst, symlinks=True)
        for j in range(k):
            shutil.copyfile(entry_root / f"step~{j}.json", root / f"step~{j}.json")
        rec["settings"] = settings
        per_d = rec["plan"]["step_n"] / float(json.loads(
            (entry_root / "step~0.json").read_text())["settings"]["step_over_d"])
        rec["plan"] = {**rec["plan"], "max_probes": int(settings["max_probes"]),
                       "step_n": max(1, round(float(settings["step_over_d"]) * per_d)),
                       "tolerance_over_d": float(settings["tolerance_over_d"])}
        plan = chain.StepPlan(**rec["plan"])
        rec["status"] = plan.status([chain.Probe.from_dict(p, plan.axis)
                                     for p in rec["probes"]])
        first.write_text(json.dumps(rec, indent=1))
    return first


#: the entries the preparation study compares (issue 31, item 5)
PREPARATIONS = ("cut", "tilt", "launch")


def collect(roots: list[Path], out: Path) -> None:
    """The rows of the chains under ``roots`` (each with its entry's cost) into
    ``out/rows.jsonl`` and every probe of theirs into ``out/probes.jsonl``; a root run as a
    ``--variant`` says so in its ``variant.json``."""
    rows, probes = [], []
    for root in roots:
        tag = root / "variant.json"
        variant = json.loads(tag.read_text())["variant"] if tag.exists() else "default"
        steps = [*root.glob("theta~*/gamma~*/seed~*/tobs~*/step~*/step~*.json"),
                 *root.glob("theta~*/gamma~*/seed~*/prep~*/tobs~*/step~*/step~*.json")]
        for step in sorted(steps):
            chain_dir = step.parent
            if step != max(chain_dir.glob("step~*.json"), key=lambda p: int(p.stem[5:])):
                continue
            rec = json.loads(step.read_text())
            if rec["status"] == "probing":
                continue
            case = chain_dir.parents[1]
            prep = "cut"
            if case.name.startswith("prep~"):
                prep, case = case.name.split("~")[1], case.parent
            theta = float(case.parents[1].name.split("~")[1])
            gamma = float(case.parent.name.split("~")[1])
            seed = int(case.name.split("~")[1])
            base = case if prep == "cut" else case / f"prep~{prep}"
            entry = max((base / "entry").glob("step~*.json"), key=lambda p: int(p.stem[5:]))
            summary = hstop_chain.summary(step, theta=theta, gamma=gamma, lambda_over_d=3.0,
                                          tolerance_over_d=rec["settings"]["tolerance_over_d"])
            rows.append({"theta": theta, "gamma": gamma, "seed": seed, "prep": prep,
                         "variant": variant,
                         **{k: v for k, v in summary.items() if k != "probes"},
                         "entry_bead_seconds": entry_cost(entry)})
            keep = ("n", "h_over_d", "h_nominal_over_d", "verdict", "source", "t_arrest",
                    "simulated_time")
            probes += [{"theta": theta, "gamma": gamma, "seed": seed, "prep": prep,
                        "variant": variant,
                        "observation_time": summary["observation_time"],
                        "step_over_d": summary["step_over_d"], "k": k,
                        **{key: p.get(key) for key in keep}}
                       for k, p in enumerate(rec["probes"])]
    out.mkdir(parents=True, exist_ok=True)
    (out / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (out / "probes.jsonl").write_text("".join(json.dumps(p) + "\n" for p in probes))
    print(f"{len(rows)} chains, {len(probes)} probes -> {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", type=Path, nargs="+",
                    help="the chains' directory (with --collect: several)")
    ap.add_argument("--collect", type=Path, metavar="OUT",
                    help="write the finished chains under ROOT to OUT/rows.jsonl and "
                         "OUT/probes.jsonl, run nothing")
    ap.add_argument("--theta", type=float, nargs="+")
    ap.add_argument("--gamma", type=float, default=0.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--t-obs", type=float, nargs="+")
    ap.add_argument("--step-over-d", type=float, nargs="+", default=[0.5])
    ap.add_argument("--entry-over-d", type=float, nargs="+",
                    help="the entry height (N-based, d) per theta")
    ap.add_argument("--fidelity", default="quick")
    ap.add_argument("--prep", choices=PREPARATIONS, default="cut",
                    help="the entry: cut (a thick flow launched at theta, cut down), tilt "
                         "(a thick flow at theta + 1 deg for --tilt-time s, tilted down to "
                         "theta), launch (a pile launched at theta at --entry-over-d)")
    ap.add_argument("--variant", default="default",
                    help="a name for a set of --config-override keys (rows carry it)")
    ap.add_argument("--config-override", action="append", metavar="KEY=VALUE",
                    help="a config key of the variant, e.g. material.torsion_torque=true")
    ap.add_argument("--tilt-time", type=float, default=2.45,
                    help="s of flow at theta + 1 deg before the tilt (prep tilt)")
    args = ap.parse_args()
    if args.collect:
        collect(args.root, args.collect)
        return
    if len(args.root) != 1 or not (args.theta and args.t_obs and args.entry_over_d):
        ap.error("a run needs one ROOT, --theta, --t-obs and --entry-over-d")
    args.root = args.root[0]
    config = granflow_config.load(PROJECT / "config/config.yaml", overrides=parse_overrides(
        args.config_override, {"fidelity": args.fidelity}))
    if args.variant != "default" and not args.config_override:
        ap.error(f"--variant {args.variant}: give its --config-override keys")
    args.root.mkdir(parents=True, exist_ok=True)
    tag = args.root / "variant.json"
    if tag.exists() and json.loads(tag.read_text())["variant"] != args.variant:
        ap.error(f"{args.root} holds the chains of variant "
                 f"{json.loads(tag.read_text())['variant']!r}, not {args.variant!r}")
    tag.write_text(json.dumps({"variant": args.variant,
                               "config_override": args.config_override or []}))
    n_range = sweep.hstop_range(config)
    per_d = n_for_height(1.0, sweep.box(config))
    rows = args.root / "rows.jsonl"
    for seed in args.seeds:
        for theta, h_entry in zip(args.theta, args.entry_over_d):
            case = sweep.HStopCase(theta=theta, gamma=args.gamma, lambda_over_d=3.0)
            params = dict(sweep.hstop_scene_params(sweep.for_seed(config, seed), case))
            base = args.root / f"theta~{theta:g}/gamma~{args.gamma:g}/seed~{seed}"
            if args.prep != "cut":
                base = base / f"prep~{args.prep}"
            if args.prep == "tilt":  # the entry flows at theta + 1 deg first
                params["timing"] = {**params["timing"], "launch_theta": theta + 1.0,
                                    "launch_time": args.tilt_time}
            top = chain_settings(config, max(args.t_obs), min(args.step_over_d))
            e = entry(base / "entry", params, n_range, top, round(h_entry * per_d))
            for t_obs in args.t_obs:
                for step in args.step_over_d:
                    s = chain_settings(config, t_obs, step)
                    root = base / f"tobs~{t_obs:g}/step~{step:g}"
                    branch(base / "entry", e, root, s)
                    last = chain_run.run_chain(hstop_chain.chain_of(
                        "step_down", root, scene_params=params, n_min=n_range[0],
                        n_max=n_range[1], settings=s), log=print)
                    row = {"theta": theta, "gamma": args.gamma, "seed": seed,
                           "prep": args.prep, "variant": args.variant,
                           **{k: v for k, v in hstop_chain.summary(
                               last, theta=theta, gamma=args.gamma, lambda_over_d=3.0,
                               tolerance_over_d=s["tolerance_over_d"]).items()
                              if k != "probes"},
                           "entry_bead_seconds": entry_cost(e)}
                    with rows.open("a") as f:
                        f.write(json.dumps(row) + "\n")
                    print(json.dumps(row))


if __name__ == "__main__":
    main()
