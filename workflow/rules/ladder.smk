# The fidelity ladder (granflow.studies.ladder): the paper's laws fitted at named rungs, each
# a preset (config/presets/<rung>.yaml) run once per seed of the rung as its own nested study
# in RESULTS/ladder/<rung>/seed~<K>/ (the study's RESULTS), against the rung's measured cost.
# Not part of `all`:
#     snakemake --cores 2 ladder
#     snakemake --cores 2 ladder --config 'ladder={rungs: [quick, quick-dt-half]}'
#     snakemake --cores 2 ladder --config 'ladder={rungs: [quick], seeds: [1]}'
#     snakemake --cores 2 ladder --config 'ladder={rungs: [quick, quick-base20x20], rung_seeds: {quick-base20x20: [1]}}'
from granflow.studies import ladder as granflow_ladder

LADDER_DIR = f"{RESULTS}/ladder"
LADDER_RUNGS = granflow_ladder.selected(
    config["ladder"]["rungs"],
    config["ladder"].get("seeds"),
    config["ladder"].get("rung_seeds"),
)
LADDER_STUDIES = {
    r.name: {
        str(s): {
            "fits": f"{LADDER_DIR}/{r.name}/seed~{s}/fits.nc",
            "cost": f"{LADDER_DIR}/{r.name}/seed~{s}/cost.json",
        }
        for s in r.seeds
    }
    for r in LADDER_RUNGS
}
LADDER_OUTPUTS = [f"{LADDER_DIR}/ladder.{ext}" for ext in ("csv", "nc", "png")]


rule ladder_study:
    output:
        fits=f"{LADDER_DIR}/{{rung}}/seed~{{seed}}/fits.nc",
        cost=f"{LADDER_DIR}/{{rung}}/seed~{{seed}}/cost.json",
    log:
        f"{LOGS}/ladder_study/{{rung}}/seed~{{seed}}.log",
    benchmark:
        benchmark_file("ladder_study", "{rung}/seed~{seed}")
    wildcard_constraints:
        rung="|".join(re.escape(r.name) for r in granflow_ladder.RUNGS),
        seed=r"[0-9]+",
    # the nested study's cores (workflow.cores is undefined under an executor plugin)
    threads: 2
    resources:
        mem_mb=2000,
    params:
        snakefile=workflow.main_snakefile,
        configfiles=[str(Path(f).resolve()) for f in workflow.configfiles],
    script:
        "../scripts/ladder_study.py"


rule ladder_table:
    input:
        [f for seeds in LADDER_STUDIES.values() for s in seeds.values() for f in s.values()],
    output:
        csv=LADDER_OUTPUTS[0],
        nc=LADDER_OUTPUTS[1],
        png=LADDER_OUTPUTS[2],
    log:
        f"{LOGS}/ladder_table.log",
    benchmark:
        benchmark_file("ladder_table")
    localrule: True
    params:
        rungs={r.name: list(r.seeds) for r in LADDER_RUNGS},
        study_files=LADDER_STUDIES,
        configfile=str(Path(workflow.basedir) / "config" / "config.yaml"),
    script:
        "../scripts/ladder_table.py"


rule ladder:
    input:
        LADDER_OUTPUTS,
    localrule: True
