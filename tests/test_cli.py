import pytest
import xarray as xr
from helpers import tiny_scene

from granflow import cli
from granflow.run.simulate import FixedController, simulate


def test_scene_command_writes_inputs(root, tmp_path, capsys):
    out = tmp_path / "s"
    assert cli.main(["scene", str(root / "config/config.yaml"),
                     "theta~24/N~12500/gamma~0/dl~0.333", "-o", str(out)]) == 0
    for name in ("settle.in", "seg0001.in", "initial.data", "scene.json"):
        assert (out / name).exists()
    assert "625 beads" in capsys.readouterr().out


def test_scene_command_unknown_scene(root, capsys):
    assert cli.main(["scene", str(root / "config/config.yaml"), "theta~99"]) == 2
    assert "no scene 'theta~99'" in capsys.readouterr().err


@pytest.mark.liggghts
def test_reduce_command_on_real_dumps(tmp_path):
    scene = tiny_scene()
    m = simulate(scene, tmp_path / "run", controller=FixedController(0.0),
                 log=lambda s: None)
    run = tmp_path / "run"
    dumps = [str(run / s["atom_dump"]) for s in m["segments"]]
    out = tmp_path / "p.nc"
    assert cli.main(["reduce", *dumps, "-o", str(out), "--bed-type", "2",
                     "--z0", str(scene.bed_top)]) == 0
    with xr.open_dataset(out) as ds:
        assert float(ds["phi"].max()) > 0.3 and ds["phi"].attrs["units"] == "1"
