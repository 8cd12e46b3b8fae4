import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from granflow.present import report


def test_fits_page_shows_values_and_failures(tmp_path):
    csv = tmp_path / "fits.csv"
    csv.write_text("parameter,condition,value,std,n_points,paper_value,rel_deviation,status\n"
                   "theta1_deg,gamma=0,21.3,0.4,5,20.92,0.018,ok\n"
                   "kappa,theta=20,,,0,0.112,,failed: too few points\n")
    page = report.fits_page(csv)
    assert "21.3" in page and "1.8 %" in page and "20.92" in page
    assert "class='failed'" in page and "failed: too few points" in page
    assert "1 of 2 fits converged" in page


def test_provenance_and_cost_pages(tmp_path):
    ds = xr.Dataset({"phi": ("z", np.zeros(3))})
    ds.attrs.update(scene_name="theta~24/N~12500/gamma~0/dl~0.333", steady=0,
                    steady_reason="not steady at the time limit", simulated_time_s=5.7,
                    scene=json.dumps({"timing": {"dt": 1e-4}}), bed_coverage=0.424, seed=1,
                    liggghts_version="LIGGGHTS-PUBLIC 3.8.0", granflow_version="0.1.0",
                    mpi_ranks=1)
    nc = tmp_path / "profiles.nc"
    ds.to_netcdf(nc)
    page = report.provenance_page([nc])
    assert "theta~24/N~12500" in page and "class='unsteady'" in page and "3.8.0" in page


def _bench(path, wall, cpu):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"s\th:m:s\tmax_rss\tcpu_time\n{wall}\t0:00:12\t100\t{cpu}\n")
    return path


def test_cost_page_sums_per_rule_in_the_one_benchmark_layout(tmp_path):
    """results/benchmarks/<rule>/<job>.tsv: the rule is the directory under benchmarks/,
    whether the job name holds directories (a scene) or not (a one-job rule)."""
    bench = tmp_path / "results" / "benchmarks"
    files = [_bench(bench / "simulate/theta~24/N~12500/gamma~0/dl~0.333.tsv", 12.5, 11.0),
             _bench(bench / "simulate/theta~28/N~12500/gamma~0/dl~0.333.tsv", 7.25, 6.0),
             _bench(bench / "fit_laws/fit_laws.tsv", 1.5, 1.25)]
    page = report.cost_page(files, None)
    rows = {r.split("</td>")[0].split(">")[-1]: r for r in page.split("<tr")[2:]}
    assert set(rows) == {"fit_laws", "simulate", "total"}
    assert "<td>2</td><td>19.75</td><td>17</td>" in rows["simulate"]
    assert "<td>1</td><td>1.5</td><td>1.25</td>" in rows["fit_laws"]
    assert "<td>3</td><td>21.25</td><td>18.25</td>" in rows["total"]
    assert "convergence study has not been run" in page


def test_cost_page_refuses_a_file_outside_the_layout(tmp_path):
    stray = _bench(tmp_path / "simulate.tsv", 1.0, 1.0)
    with pytest.raises(ValueError, match="not a benchmark file"):
        report.cost_page([stray], None)


def test_one_page_embeds_figures_and_the_table(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = tmp_path / "fig03.png"
    plt.figure(figsize=(1, 1)).savefig(fig)
    csv = tmp_path / "fits.csv"
    csv.write_text("parameter,condition,value,std,n_points,paper_value,rel_deviation,status\n"
                   "kappa,theta=20,0.083,0.002,51,0.112,-0.26,ok\n")
    page = report.one_page([fig], csv, "title", links=[("run provenance", "runs.html")])
    assert "data:image/png;base64," in page and "fig03" in page
    assert "0.083" in page and "0.112" in page and "-26 %" in page
    assert "<a href='runs.html'>run provenance</a>" in page
    # Fig. 2 (given last, as the report rule lists it) comes first and, wide, two columns wide
    wide = tmp_path / "fig02.png"
    plt.figure(figsize=(3, 1)).savefig(wide)
    page = report.one_page([fig, wide], csv, "title")
    assert page.index("alt='fig02'") < page.index("alt='fig03'")
    assert "alt='fig02' src='data:image/png;base64," in page
    assert page.count("style='width:700px'") == 1 and page.count("style='width:340px'") == 1


def test_headline_writes_into_its_own_directory_not_docs(tmp_path, monkeypatch):
    """`granflow headline` writes reference/headline/ by default, nothing under docs/."""
    from pathlib import Path

    from granflow import cli

    root = Path(__file__).resolve().parents[1]
    assert report.HEADLINE_DIR.parts[0] != "docs"
    hl = cli.parser().parse_args(["headline"])
    assert Path(hl.out) == report.HEADLINE_DIR
    results = tmp_path / "results"
    (results / "tables").mkdir(parents=True)
    stored = root / "reference" / "ladder-studies" / "quick-base20x20" / "seed~2" / "fits.csv"
    (results / "tables" / "fits.csv").write_text(stored.read_text())
    monkeypatch.chdir(tmp_path)
    text = report.headline(results, commit="abc1234", fidelity="quick")
    assert text.startswith("Made by commit `abc1234` with `fidelity: quick`")
    assert (tmp_path / report.HEADLINE_DIR / "headline.md").read_text() == text
    assert not (tmp_path / "docs").exists()


def test_command_line_names_seeds_only_where_they_differ_from_the_default():
    assert report.command_line([1, 2, 3], [1, 2, 3]) == "snakemake --cores 2"
    assert report.command_line([1], [1, 2, 3]) == "snakemake --cores 2 --config 'seeds=[1]'"
    assert report.command_line([1, 2], None) == "snakemake --cores 2 --config 'seeds=[1, 2]'"
    assert report.command_line([], [1, 2, 3]) == "snakemake --cores 2"


def test_headline_summary_gives_each_headline_row_its_verdict_and_n(tmp_path):
    """The end-of-run summary's laws: one line per headline row, the value with its n and
    the verdict; nothing without a fits.csv."""
    from granflow.analysis import headline

    root = Path(__file__).resolve().parents[1]
    stored = root / "reference" / "ladder-studies" / "quick-base20x20" / "seed~2" / "fits.csv"
    text = report.headline_summary(stored)
    rows = [r for r in headline.markdown_of_csv(stored).splitlines()[2:] if r.startswith("| ")]
    lines = text.splitlines()
    assert lines[0].startswith("granflow headline") and len(lines) == len(rows) + 1
    assert all(("(n = " in line) or ("fit failed" in line) for line in lines[1:])
    assert all(("in band" in line) or ("out of band" in line) or ("fit failed" in line)
               or ("no paper value" in line) for line in lines[1:])
    assert report.headline_summary(tmp_path / "none.csv") == ""
