"""A user's own sweep, the first time: the README's recipe, nested --config
strings and presets resolved from anywhere."""

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from granflow.model import config as gconfig
from granflow.model import sweep

SNAKEMAKE = [sys.executable, "-m", "snakemake"]


def recipe(root: Path) -> tuple[str, list[str]]:
    """The README's own-sweep YAML and its commands."""
    text = (root / "README.md").read_text()
    block = text.split("<!-- own-sweep:begin -->")[1].split("<!-- own-sweep:end -->")[0]
    yaml_text = re.search(r"```yaml\n(.*?)```", block, re.S).group(1)
    commands = re.search(r"```sh\n(.*?)```", block, re.S).group(1)
    lines = [line.split("#")[0].strip() for line in commands.splitlines()]
    return yaml_text, [line for line in lines if line]


@pytest.fixture
def user_dir(tmp_path, root):
    """A user's project: the default config/config.yaml and their file beside it."""
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text((root / "config" / "config.yaml")
                                                     .read_text())
    yaml_text, _ = recipe(root)
    (tmp_path / "my_sweep.yaml").write_text(yaml_text)
    return tmp_path


def test_own_grid_runs_every_row_and_no_default_hstop(root, tmp_path):
    yaml_text, _ = recipe(root)
    path = tmp_path / "elsewhere" / "my_sweep.yaml"
    path.parent.mkdir()
    path.write_text(yaml_text)
    cfg = gconfig.load(path)  # presets and the base config from the project
    own = yaml.safe_load(yaml_text)["grid"]
    names = [p.name for p in sweep.points(cfg)]
    assert len(names) == sum(len(r["N"]) * len(r["gamma"]) for r in own) == 2
    assert cfg["rows"] == "all" and sweep.hstop_cases(cfg) == []
    assert cfg["material"]["d"] == 0.006 and cfg["fidelity"] == "smoke"


def test_default_design_keeps_the_preset_rows(root):
    cfg = gconfig.load(root / "config" / "config.yaml")
    preset = yaml.safe_load((root / "config" / "presets" / "quick.yaml").read_text())
    assert cfg["rows"] == preset["rows"] and cfg["hstop"]["rows"] == preset["hstop"]["rows"]
    chosen = preset["hstop"]["rows"]
    assert len(sweep.hstop_cases(cfg)) == sum(len(r["theta"]) * len(r["gamma"])
                                              for r in chosen.values())


def test_hstop_asked_for_explicitly(root, tmp_path):
    yaml_text, _ = recipe(root)
    path = tmp_path / "my_sweep.yaml"
    path.write_text(yaml_text)
    own = {"hstop": {"grid": [{"id": "h", "lambda_over_d": 3, "theta": [25, 27],
                               "gamma": [0]}]}}
    cases = sweep.hstop_cases(gconfig.load(path, overrides=own))
    assert [(c.theta, c.gamma) for c in cases] == [(25.0, 0.0), (27.0, 0.0)]
    every = sweep.hstop_cases(gconfig.load(path, overrides={"hstop": {"rows": "all"}}))
    default = yaml.safe_load((root / "config" / "config.yaml").read_text())["hstop"]["grid"]
    assert len(every) == sum(len(r["theta"]) * len(r["gamma"]) for r in default)  # every case
    rows = {"rows": {"mine": {"gamma": [0.1]}}}  # an explicit rows of the user's grid
    assert [p.gamma for p in sweep.points(gconfig.load(path, overrides=rows))] == [0.1]


@pytest.mark.parametrize("override, key, value", [
    ({"timing": "{dt: 5.0e-5}"}, ("timing", "dt"), 5.0e-5),
    ({"material": "{youngs_modulus: 5.0e6}"}, ("material", "youngs_modulus"), 5.0e6),
    ({"material": {"youngs_modulus": "5.0e6"}}, ("material", "youngs_modulus"), 5.0e6),
    ({"material": "{torsion_torque: true}"}, ("material", "torsion_torque"), True),
    ({"parallel": "{max_ranks: 1}"}, ("parallel", "max_ranks"), 1),
])
def test_nested_config_strings_read_as_yaml(root, override, key, value):
    cfg = gconfig.load(root / "config" / "config.yaml", overrides=override)
    assert cfg[key[0]][key[1]] == value and type(cfg[key[0]][key[1]]) is type(value)
    assert cfg["timing"]["max_time"] > 0  # the rest of the section from the preset


def test_nested_strings_keep_their_strings_and_refuse_non_numbers(root):
    cfg = gconfig.load(root / "config" / "config.yaml",
                       overrides={"vibration": "{floor: still}"})
    assert cfg["vibration"]["floor"] == "still"
    with pytest.raises(gconfig.ConfigError, match="'timing.dt' = 'fast': must be of type"):
        gconfig.load(root / "config" / "config.yaml", overrides={"timing": "{dt: fast}"})
    grid = ("[{id: '24', regime: gravity, lambda_over_d: 3, theta: 24, N: [12500], "
            "gamma: [0]}]")
    cfg = gconfig.load(root / "config" / "config.yaml", overrides={"grid": grid})
    assert cfg["grid"][0]["id"] == "24" and cfg["grid"][0]["N"] == [12500]


def test_estimate_outside_config_uses_project_presets(root, tmp_path, capsys):
    from granflow.cli import main

    yaml_text, _ = recipe(root)
    path = tmp_path / "my_sweep.yaml"
    path.write_text(yaml_text)
    assert not (tmp_path / "presets").exists()
    assert main(["estimate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "fidelity smoke, 2 scenes, 0 h_stop cases" in out


def smk(root, workdir, *args):
    cmd = SNAKEMAKE + ["-s", str(root / "Snakefile"), "-d", str(workdir), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=workdir)


def test_readme_recipe_dry_run_plans_the_own_grid(root, user_dir):
    _, commands = recipe(root)
    dry = [c for c in commands if "snakemake" in c and " -n" in c]
    assert dry, commands
    args = dry[0].split()[1:]  # `.venv/bin/snakemake ...`
    out = smk(root, user_dir, *args, "--quiet", "rules",
              "--config", "timing={dt: 5.0e-5}")
    text = " ".join((out.stdout + out.stderr).split())
    assert out.returncode == 0, text[-3000:]
    assert "simulate 2" in text and "hstop" not in text


@pytest.mark.liggghts
def test_readme_recipe_runs_one_tiny_scene(root, user_dir):
    tiny = ("timing={dt: 1.0e-4, settle_time: 0.1, tilt_time: 0.05, segment_time: 0.098, "
            "max_time: 0.196, average_time: 0.098, launch_time: 0.05}")
    overrides = {"timing": yaml.safe_load(tiny.split("=", 1)[1]), "steady": {"window": 0.098}}
    cfg = gconfig.load(user_dir / "my_sweep.yaml", overrides=overrides)
    results, _ = sweep.study_root(cfg)
    run = next(r for r in sweep.scene_runs(cfg, gconfig.load(root / "config" / "config.yaml"))
               if r.point.name == "theta~25/N~12500/gamma~0/dl~0.333")
    target = f"{results}/scenes/{run.name}/profiles.nc"
    out = smk(root, user_dir, "--cores", "1", "--configfile", "my_sweep.yaml",
              "--config", tiny, "steady={window: 0.098}", "--", target)
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]
    import xarray as xr

    with xr.open_dataset(user_dir / target) as ds:
        assert float(ds["phi"].max()) > 0.3 and ds.attrs["theta_deg"] == 25
        # the real dataset follows the conventions and carries its config subset
        assert ds.attrs["Conventions"] == "CF-1.10" and "10.1016/j.powtec.2019.01.080" in \
            ds.attrs["references"] and ds.attrs["source"].startswith("LIGGGHTS")
        assert "snakemake rule reduce_profiles" in ds.attrs["history"]
        assert ds["z"].attrs["positive"] == "up" and ds["z"].attrs["axis"] == "Z"
        sub = yaml.safe_load(ds.attrs["config"])
        # the result part only: the row's id changes no result, so it is not recorded
        assert "id" not in sub["grid_row"] and sub["grid_row"]["theta"] == 25
        assert sub["timing"]["max_time"] == 0.196


def test_own_hstop_grid_with_the_default_grid(root):
    """The preset's hstop.rows select the default hstop.grid only, as rows the grid."""
    own = {"hstop": {"grid": [{"id": "h", "lambda_over_d": 3, "theta": [25], "gamma": [0]}]}}
    cfg = gconfig.load(root / "config" / "config.yaml", overrides=own)
    assert [(c.theta, c.row) for c in sweep.hstop_cases(cfg)] == [(25.0, "h")]
    preset = yaml.safe_load((root / "config" / "presets" / "quick.yaml").read_text())
    assert cfg["rows"] == preset["rows"]  # the default grid keeps the preset's selection
