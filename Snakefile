# granflow: DEM sweeps of granular flows down rough, vibrated inclines
# (Gaudel & Kiesgen de Richter 2019). This file is a table of contents.
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/reduce.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/hstop.smk"
include: "workflow/rules/convergence.smk"
include: "workflow/rules/ablation.smk"
include: "workflow/rules/snapshots.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/phase.smk"


rule all:
    default_target: True
    input:
        get_final_output(),
