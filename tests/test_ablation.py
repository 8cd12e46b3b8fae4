"""The ablation design (granflow.studies.ablation): variants, their configs, and the table rows."""

import math

import pytest
from helpers import ROOT, synthetic_hstop, synthetic_sweep

from granflow.analysis import sweep_fits
from granflow.analysis.fit_store import fits_dataset, select_fits
from granflow.model import config as gconfig
from granflow.present.figures.ablation import ablation_figure
from granflow.studies import ablation


@pytest.fixture(scope="module")
def cfg():
    return gconfig.load(ROOT / "config" / "config.yaml")


def test_default_variant_is_the_sweep_and_others_change_only_their_knobs(cfg):
    vs = {v.id: v for v in ablation.variants(cfg)}
    assert vs["default"].is_baseline and vs["default"].parts == ablation.PARTS
    still = ablation.variant_config(cfg, vs["floor_still"])
    assert still["vibration"]["floor"] == "still" and cfg["vibration"]["floor"] == "moving"
    assert still["material"] == cfg["material"] and still["timing"] == cfg["timing"]
    assert ablation.hstop_cases(cfg, vs["floor_still"]) == []  # floor acts only when vibrated
    torsion = ablation.variant_config(cfg, vs["torsion_on"])
    assert torsion["material"]["torsion_torque"] is True
    cases = ablation.hstop_cases(cfg, vs["torsion_on"])
    assert {c.gamma for c in cases} == {0.0} and [c.theta for c in cases] == [21, 22, 23, 24, 25, 26, 28]
    points = ablation.scene_points(cfg, vs["dt_5e-5"])
    assert [p.gamma for p in points] == [2.13, 4.26, 6.4] and {p.theta for p in points} == {20}
    scene = ablation.sweep.scene(ablation.variant_config(cfg, vs["dt_5e-5"]), points[0])
    assert scene.dt <= 5e-5 and scene.dt > 4.9e-5


def test_a_variant_without_a_knob_or_with_a_bad_part_is_refused(cfg):
    bad = {**cfg, "ablation": {**cfg["ablation"], "variants": [{"id": "x"}]}}
    with pytest.raises(ValueError, match="'ablation.variants' 'x': no knob set"):
        ablation.variants(bad)
    bad["ablation"]["variants"] = [{"id": "y", "dt": 1e-4, "parts": ["wobble"]}]
    with pytest.raises(ValueError, match="parts \\[.wobble.\\]"):
        ablation.variants(bad)


def test_a_variant_whose_bed_the_base_cannot_hold_is_refused_naming_it(cfg):
    """On the smoke preset's 8d x 8d base, bed.coverage 0.5 of 3d spheres rounds to 5 of
    them, an area fraction 0.552 above random sequential adsorption's jamming (RSA, tried,
    fails); 0.35 rounds to 4 (0.442) and passes, as do the shipped variants on quick's base."""
    for v in ablation.variants(cfg):
        ablation.check_variant(cfg, v)
    small = gconfig.load(ROOT / "config" / "config.yaml", overrides={"fidelity": "smoke"})
    vs = {v.id: v for v in ablation.variants(small)}
    ablation.check_variant(small, vs["coverage_0.35"])
    with pytest.raises(ValueError, match=r"'ablation.variants' 'coverage_0.5' \(coverage = 0.5\): "
                       r"h_stop case theta~21/gamma~0/dl~0.333: bed.coverage = 0.5 is not "
                       r"allowed: .* 8d x 8d base .*\(5 spheres of diameter 3d would cover "
                       r"0.552"):
        ablation.check_variant(small, vs["coverage_0.5"])


def test_a_variant_keeps_the_rows_of_its_laws_at_their_coordinates(monkeypatch):
    """variant_rows on a synthetic sweep (9 gravity, 9 vibrated scenes) and h_stop set: every
    law of ablation.LAWS gets its fits.csv rows, tagged with the variant and its knobs, and
    the scenes kept are those the fits' numeric coordinates select: Eq. 12's kappa and
    gamma_vy at theta = 20 deg and Gamma = 2.13 only, Eq. 1's parameters at Gamma = 0 only
    (not at 0.21)."""
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    monkeypatch.setattr(ablation.collect, "collect_files", lambda *args, **kwargs: sweep)
    monkeypatch.setattr(ablation, "collect_hstop", lambda *args, **kwargs: hstop)
    rows = ablation.variant_rows("v", {"dt": 1e-4}, {}, ["profiles.nc"], [{}], d=0.006)
    assert {r["variant"] for r in rows} == {"v"} and {r["dt"] for r in rows} == {1e-4}
    assert {r["parameter"] for r in rows} == {p for p, _ in ablation.LAWS}

    def kept(parameter):
        return sorted(r["condition"] for r in rows if r["parameter"] == parameter)

    fits = fits_dataset(sweep_fits.analyse(sweep, hstop))
    eq12 = select_fits(fits, "eq12", theta=20.0, gamma=2.13)
    assert sorted(eq12["n_paper"].values.tolist()) == [37500, 62500, 112500]
    assert kept("kappa") == kept("gamma_vy") == sorted(eq12["condition"].values.astype(str))
    eq1 = select_fits(fits, "eq1", gamma=0.0, height="measured")
    assert eq1.sizes["fit"] == 1
    assert kept("L") == kept("theta1_deg") == kept("theta2_deg") == [str(
        eq1["condition"].values[0])]


def test_table_and_figure_write_failed_fits_without_numbers(tmp_path):
    knobs = {"floor": "moving", "torsion_torque": False, "dt": 1e-4, "coverage": 0.45}
    base = {"condition": "theta=20", "n_points": 3, "status": "ok"}
    rows = [{"variant": "default", **knobs, **base, "parameter": "xi_exponent", "value": -0.5,
             "std": 0.05, "paper_value": -1.0, "rel_deviation": -0.5},
            {"variant": "floor_still", **knobs, **base, "parameter": "xi_exponent",
             "value": "", "std": "", "paper_value": -1.0, "rel_deviation": "",
             "status": "failed: too few points"}]
    path = ablation.write_csv(rows, tmp_path / "ablation.csv")
    text = path.read_text().splitlines()
    assert text[0].split(",")[:6] == ["variant", "floor", "torsion_torque", "dt", "coverage",
                                      "parameter"]
    assert text[2].startswith("floor_still,") and ",,," in text[2] and "failed" in text[2]
    md = ablation.markdown(rows).splitlines()
    assert md[0] == "| law | condition | default | floor_still | paper |"
    assert md[2] == "| xi_exponent | theta=20 | -0.5 ± 0.05 | failed | -1 |"
    assert "floor_still xi_exponent [theta=20]: failed: too few points" in md[-1]
    png = ablation_figure(rows, tmp_path / "ablation.png")
    assert png.exists() and png.stat().st_size > 1000
    assert not math.isnan(float(text[1].split(",")[7]))


@pytest.mark.parametrize("protocol", ["step_down", "bisection"])
def test_a_variants_chain_is_given_every_setting_its_protocol_reads(cfg, tmp_path, monkeypatch,
                                                                    protocol):
    """What the ablation_hstop rule passes (hstop_settings, hstop_chain_params) builds the
    chain of the configured protocol: run_hstop_chain reaches the chain machine with it."""
    from granflow.run import hstop_chain

    c = {**cfg, "hstop": {**cfg["hstop"], "protocol": protocol}}
    built = []
    monkeypatch.setattr(ablation.chain_run, "run_chain",
                        lambda ch, log=print: built.append(ch) or {"done": True})
    monkeypatch.setattr(ablation.hstop_chain, "summary", lambda last, **kw: kw)
    variants = [v for v in ablation.variants(c) if ablation.hstop_cases(c, v)]
    assert variants
    for v in variants:
        case = ablation.hstop_cases(c, v)[0]
        settings = ablation.hstop_settings(c, v)
        assert settings["protocol"] == protocol
        out = ablation.run_hstop_chain(ablation.hstop_chain_params(c, v, case), case.__dict__,
                                       settings, tmp_path / v.id)
        assert out["theta"] == case.theta
    kind = hstop_chain.StepDownChain if protocol == "step_down" else hstop_chain.BisectionChain
    assert len(built) == len(variants) and all(isinstance(ch, kind) for ch in built)
