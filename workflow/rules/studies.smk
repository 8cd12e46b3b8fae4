# The targets of the report, the ablation and the convergence study (functions only; the
# rules are in report.smk, ablation.smk and convergence.smk).
from granflow.studies import ablation as granflow_ablation
from granflow.studies import convergence as granflow_convergence


def report_benchmarks(wildcards):
    """The benchmark files of every job whose results the report shows (the jobs of the
    sweep and fig02): the inputs of its cost table."""
    files = scene_files(benchmark_file("simulate", "{scene}"))
    files += scene_files(benchmark_file("reduce_profiles", "{scene}"))
    files += [benchmark_file("collect_sweep"), benchmark_file("fit_laws")]
    files += [benchmark_file("plot_gravity_figure", fig) for fig in GRAVITY_FIGURES]
    files += [benchmark_file("plot_vibration_figure", fig) for fig in VIBRATION_FIGURES]
    if HSTOP_RUNS:
        for name in HSTOP_RUNS:
            files += [benchmark_file("hstop_step", f"{name}/step~{k}") for k in hstop_chain(name)]
            files.append(benchmark_file("hstop_summary", name))
        files.append(benchmark_file("collect_hstop"))
    if FIG02_SCENE:
        files.append(benchmark_file("fig02"))
    return files


# ---- ablation (workflow/rules/ablation.smk) --------------------------------------------------
ABL_DIR = f"{RESULTS}/ablation"
ABL_VARIANTS = {v.id: v for v in granflow_ablation.variants(config)}
ABL_POINTS = {
    v.id: {p.name: p for p in granflow_ablation.scene_points(config, v)}
    for v in ABL_VARIANTS.values()
}
ABL_CASES = {
    v.id: {c.name: c for c in granflow_ablation.hstop_cases(config, v)}
    for v in ABL_VARIANTS.values()
}
ABL_OUTPUTS = [f"{ABL_DIR}/ablation.csv", f"{ABL_DIR}/ablation.png"]
ABL_SCENE = "theta~{theta}/N~{N}/gamma~{gamma}/dl~{dl}"
ABL_CASE = "theta~{theta}/gamma~{gamma}/dl~{dl}"
_FIRST_SEED = sweep.seeds(config)[0]


wildcard_constraints:
    variant="|".join(re.escape(v) for v in ABL_VARIANTS),


def _main_run(vid, runs, name):
    """The default sweep's run that serves ``name`` of variant ``vid`` (its first seed's), or
    None: only the variant "default" is served by it, and only where the sweep's grid has the
    point or case (a smaller grid, smoke or an own sweep, may not)."""
    if vid != "default":
        return None
    return next(
        (r.name for r in runs.values() if r.name.startswith(f"{name}/") and r.seed == _FIRST_SEED),
        None,
    )


def ablation_files(vid):
    """Profiles and h_stop summaries of one variant. The variant "default" reads the default
    sweep's first seed's where its grid has the point or case, and runs the rest under
    results/ablation/default/ as every other variant runs its own."""
    root = f"{ABL_DIR}/{vid}"
    profiles, hstop = [], []
    for name in ABL_POINTS[vid]:
        run = _main_run(vid, RUNS, name)
        profiles.append(
            f"{RESULTS}/scenes/{run}/profiles.nc" if run else f"{root}/scenes/{name}/profiles.nc"
        )
    for name in ABL_CASES[vid]:
        run = _main_run(vid, HSTOP_RUNS, name)
        hstop.append(
            f"{RESULTS}/hstop/{run}/hstop.json" if run else f"{root}/hstop/{name}/hstop.json"
        )
    return {"profiles": profiles, "hstop": hstop}


def ablation_inputs(wildcards):
    """Every variant's files, once each variant is seen able to make its runs: an impossible
    one is refused while planning the ablation, and only then (an input function), naming
    it (granflow.studies.ablation.check_variant)."""
    for variant in ABL_VARIANTS.values():
        granflow_ablation.check_variant(config, variant)
    return [f for vid in ABL_VARIANTS for part in ablation_files(vid).values() for f in part]


def ablation_points(vid):
    """The variant's scene points as plain data, by the name its profiles.nc carries."""
    return {(_main_run(vid, RUNS, n) or n): p.__dict__ for n, p in ABL_POINTS[vid].items()}


def ablation_point(wildcards):
    name = ABL_SCENE.format(**{k: wildcards[k] for k in ("theta", "N", "gamma", "dl")})
    return ABL_POINTS[wildcards.variant][name]


def ablation_case(wildcards):
    name = ABL_CASE.format(**{k: wildcards[k] for k in ("theta", "gamma", "dl")})
    return ABL_CASES[wildcards.variant][name]


def ablation_config(wildcards):
    return granflow_ablation.variant_config(config, ABL_VARIANTS[wildcards.variant])


# ---- convergence study (workflow/rules/convergence.smk) --------------------------------------
CONV_JOBS = {j.name: j for j in granflow_convergence.jobs(config)}
CONV_DIR = f"{RESULTS}/convergence"
CONV_OUTPUTS = [
    f"{CONV_DIR}/convergence.csv",
    f"{CONV_DIR}/convergence.nc",
    f"{CONV_DIR}/error_vs_cost.png",
]


def convergence_config():
    """The config sections the convergence study reads: a scene's (sweep.SCENE_CONFIG_KEYS),
    h_stop's and its own. Not the grid: a new grid row reruns no convergence job."""
    keys = (*sweep.SCENE_CONFIG_KEYS, "hstop", "convergence")
    return sweep.Digest({k: config[k] for k in keys if k in config})


def convergence_job_input(wildcards):
    """A short run starts from the default gravity run's last restart."""
    if CONV_JOBS[wildcards.cjob].kind == "short":
        default = granflow_convergence.default_job(config, "gravity").name
        return {"default": f"{CONV_DIR}/jobs/{default}/rows.json"}
    return {}
