# granflow: DEM sweeps of granular flows down rough, vibrated inclines
# (Gaudel & Kiesgen de Richter 2019). This file is a table of contents.
import os

from snakemake.utils import min_version

min_version("9.0")


# the project's config/config.yaml: the working directory's when it has one (`-d DIR` with a
# config/ of its own), else the one beside this Snakefile (as are the presets, always)
CONFIGFILE = "config/config.yaml"
if not os.path.exists(CONFIGFILE):
    CONFIGFILE = os.path.join(workflow.basedir, CONFIGFILE)


configfile: CONFIGFILE


include: "workflow/rules/common.smk"
include: "workflow/rules/params.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/reduce.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/hstop.smk"
include: "workflow/rules/convergence.smk"
include: "workflow/rules/ablation.smk"
include: "workflow/rules/ladder.smk"
include: "workflow/rules/snapshots.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/phase.smk"


rule all:
    default_target: True
    input:
        get_final_output(),


rule scenes:  # a scenes-only study: the sweep dataset, no h_stop chain, fit or figure
    input:
        scene_files(f"{RESULTS}/scenes/{{scene}}/run/manifest.json"),
        scene_files(f"{RESULTS}/scenes/{{scene}}/profiles.nc"),
        f"{RESULTS}/sweep/sweep.nc",


rule hstop:  # an h_stop-only study: every chain and hstop.nc, no scene
    input:
        hstop_files(f"{RESULTS}/hstop/{{case}}/hstop.json"),
        HSTOP_TARGET,
