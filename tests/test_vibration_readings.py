"""Issue 35: the two readings' law table, the fit choices of ξ and Eq. 9 on synthetic
profiles of known ξ, and Eq. 12's γ normalisations on a synthetic wave of known amplitude."""

import math
import re

import numpy as np
import pytest
import xarray as xr

from granflow.analysis import fits
from granflow.analysis import vibration_readings as vr
from granflow.analysis.fit_store import combine_realizations, fits_dataset
from granflow.core.paper_values import Condition
from granflow.engine import liggghts_input as li
from granflow.model import config as gconfig
from granflow.model import sweep

GAMMAS = (2.13, 4.26, 6.40)
H = 20.0
Z = np.arange(0.25, 26.0, 0.5)
FREQ = 40.816326530612244
D = 0.006


def _exp_profile(z, xi, h, v0=0.0, vs=1.0):
    g = -np.expm1(-z / xi) / -np.expm1(-h / xi)
    return v0 + (vs - v0) * g


def _profiles(xi_of=lambda g: 8.0 / g, v0=0.0, shift=0.0, amp=0.3, kappa=0.11,
              alpha=1.33, beta=2.0 / 3.0, seeds=(1, 2, 3)):
    """A reduced-profiles Dataset of both readings: Eq. 7 velocity (ξ = xi_of(Γ), slip v0,
    origin ``shift`` d below the bed top), T = e^{-z/5} with γ̇ = α T^β, and a v_y wave of
    amplitude amp e^{-κ z} sampled at 4 phases."""
    scenes = [(r, s, g) for r in vr.READINGS for s in seeds for g in GAMMAS]
    n = len(scenes)
    inside = Z <= H
    vx = np.full((n, Z.size), np.nan)
    t = np.full((n, Z.size), np.nan)
    vy = np.full((n, 4, Z.size), np.nan)
    for k, (_, s, g) in enumerate(scenes):
        vx[k, inside] = _exp_profile(Z[inside] + shift, xi_of(g), H + shift, v0)
        t[k, inside] = (0.1 * g) * np.exp(-Z[inside] / 5.0)
        phase = np.arange(4)[:, None] * math.pi / 2 + 0.4 + 0.1 * s
        vy[k][:, inside] = amp * np.exp(-kappa * Z[inside]) * np.cos(phase)
    ds = xr.Dataset(
        {"vx": (("scene", "z"), vx), "T": (("scene", "z"), t),
         "T_incoherent": (("scene", "z"), 0.5 * t),
         "shear_rate": (("scene", "z"), alpha * t ** beta),
         "vy_phase": (("scene", "phase", "z"), vy),
         "h_over_d": ("scene", np.full(n, H)), "steady": ("scene", np.ones(n, np.int8))},
        coords={"z_over_d": ("z", Z), "gamma": ("scene", [g for *_, g in scenes]),
                "seed": ("scene", [s for _, s, _ in scenes]),
                "n_paper": ("scene", np.full(n, 62500)),
                "reading": ("scene", [r for r, *_ in scenes])},
        attrs={"d": D, "lambda_over_d": 3.0, "frequency": FREQ})
    return ds


@pytest.mark.parametrize("window", [(0.0, 1.0, 0.0), (0.0, 0.5, 0.0), (1.0, 1.0, 0.0),
                                    (0.0, 1.0, 2.0)])
def test_every_window_recovers_a_known_xi_exponent(window):
    p = vr.xi_exponent_per_seed(_profiles(), "moving", window=window)
    assert sorted(p) == [1, 2, 3]
    assert all(v == pytest.approx(-1.0, abs=1e-4) for v in p.values())


def test_slip_fit_recovers_xi_that_the_no_slip_fit_misses():
    prof = _profiles(v0=0.3)
    slip = vr.xi_exponent_per_seed(prof, "still", slip=True)
    noslip = vr.xi_exponent_per_seed(prof, "still", slip=False)
    assert all(v == pytest.approx(-1.0, abs=1e-3) for v in slip.values())
    assert not any(math.isclose(v, -1.0, abs_tol=0.05) for v in noslip.values())


def test_origin_at_the_floor_recovers_a_profile_that_starts_there():
    prof = _profiles(shift=3.0)  # v = 0 at the floor, λ = 3d below the bed top
    at_floor = vr.xi_exponent_per_seed(prof, "moving", origin_shift=1.0)
    at_top = vr.xi_exponent_per_seed(prof, "moving", origin_shift=0.0)
    assert all(v == pytest.approx(-1.0, abs=1e-3) for v in at_floor.values())
    # from the bed top the no-slip fit fails (NaN) or misses; the slip fit absorbs the shift
    assert not any(math.isclose(v, -1.0, abs_tol=0.02) for v in at_top.values())
    slip = vr.xi_exponent_per_seed(prof, "moving", origin_shift=0.0, slip=True)
    assert all(v == pytest.approx(-1.0, abs=1e-3) for v in slip.values())


@pytest.mark.parametrize("band", [(1.0, 1.0, 2.0), (0.0, 1.0, 0.0), (-0.5, 1.0, 2.0),
                                  (2.0, 1.0, 2.0)])
def test_eq9_choices_recover_known_alpha_beta(band):
    ab = vr.eq9_per_seed(_profiles(alpha=1.33, beta=0.7), "moving", band=band)
    assert all(a == pytest.approx(1.33, rel=1e-6) and b == pytest.approx(0.7, rel=1e-6)
               for a, b in ab.values())


def test_fit_choice_table_and_its_error():
    prof = _profiles(v0=0.2)
    rows = vr.fit_choice_rows(prof)
    knobs = {(r["law"], r["knob"]) for r in rows}
    assert ("ξ exponent", "bed top") in knobs and ("Eq. 9 β", "near bed") in knobs
    base = next(r for r in rows if r["parameter"] == "xi_exponent" and r["baseline"])
    assert base["paper"] == ""  # the window is not given by the paper's text
    c = vr.choice_error(rows, "xi_exponent", "moving")
    assert c["mean"] == pytest.approx(base["moving"][0])
    # systematic: half the range of window and bed-top options (velocity is the paper's)
    win = [r["moving"][0] for r in rows if r["knob"] == "window"]
    top = [r["moving"][0] for r in rows if r["knob"] == "bed top"]
    want = math.hypot((max(win) - min(win)) / 2, (max(top) - min(top)) / 2)
    assert c["systematic"] == pytest.approx(want) and want > 0
    assert c["error"] == pytest.approx(want)  # identical beds: no spread over seeds
    beta = vr.choice_error(rows, "beta", "moving")
    assert beta["verdict"] == "in band" and beta["sigma_out"] == 0.0


def test_wave_amplitude_of_a_known_wave():
    a, kappa = 0.27, 0.12
    phase = np.arange(4)[:, None] * math.pi / 2 + 1.1
    vy = a * np.exp(-kappa * Z) * np.cos(phase)
    assert vr.wave_amplitude(vy, Z, 0.5) == pytest.approx(a * math.exp(-kappa * 0.5),
                                                          rel=1e-3)
    assert math.isnan(vr.wave_amplitude(vy, Z, -1.0))


def test_gamma_normalisations_on_a_known_wave():
    prof = _profiles(amp=0.3, kappa=0.11)
    rows = {r["candidate"].split(",")[0].split(" (")[0]: r
            for r in vr.gamma_candidates(prof, "moving", 2.13)}
    peak = 2.13 * 9.81 / (2 * math.pi * FREQ) / math.sqrt(9.81 * D)
    assert peak == pytest.approx(0.3358, abs=1e-4)
    assert rows["peak A ω/√(gd)"]["value"][0] == pytest.approx(peak)
    assert rows["rms"]["value"][0] == pytest.approx(peak / math.sqrt(2))
    mean = rows["per-period mean of the magnitude of v_y"]["value"][0]
    assert mean == pytest.approx(2 * peak / math.pi)
    first = rows["measured amplitude at the first bead layer"]["value"]
    assert first[0] == pytest.approx(0.3 * math.exp(-0.11 * 0.5), rel=1e-3) and first[2] == 3
    fitted = rows["measured γ of Eq. 12"]["value"]
    assert fitted[0] == pytest.approx(0.3, rel=1e-3)
    assert rows["peak A ω/√(gd)"]["verdict"] == "out of band"  # 0.336 against 0.115 ± 25 %
    assert rows["rms"]["paper"] == pytest.approx(0.115)


def _seed_pairs(p, fail=False):
    g = np.array(GAMMAS)
    f = fits.fit_xi_power_law(g, 8.0 * g ** p) if not fail else \
        fits.fit_xi_power_law(g[:1], [1.0])
    f.extra["key"] = "xi_power"
    return [(Condition(theta=20.0), f)]


def test_law_table_means_errors_and_failures():
    records = []
    for reading, ps in (("moving", (-0.4, -0.5, -0.6)), ("still", (-0.9, -1.0, None))):
        per = {s + 1: _seed_pairs(p if p is not None else 0.0, fail=p is None)
               for s, p in enumerate(ps)}
        pairs, real = combine_realizations(per)
        records += vr.per_seed_records(fits_dataset(pairs, {}, realizations=real), reading)
    xi = [r for r in records if r["label"].startswith("ξ exponent")]
    assert len(xi) == 6 and sum(int(r["converged"]) for r in xi) == 5
    (s,) = vr.law_summaries(records)
    assert s.stats["moving"][0] == pytest.approx(-0.5)
    assert s.stats["moving"][1] == pytest.approx(0.1 / math.sqrt(3))
    assert s.stats["still"][:1] == pytest.approx((-0.95,)) and s.stats["still"][2] == 2
    assert s.verdicts == {"moving": "out of band", "still": "in band"}
    d, e = s.difference
    assert d == pytest.approx(-0.45)
    assert e == pytest.approx(math.hypot(0.1 / math.sqrt(3), 0.05))
    assert "seed 3" in s.failures["still"] and not s.failures["moving"]


def test_reduce_sweep_keeps_vibrated_scenes_scaled():
    sw = xr.Dataset(
        {name: (("scene", "z"), np.ones((2, 3))) for name in
         ("vx", "T", "T_incoherent", "shear_rate")} |
        {"vy_phase": (("scene", "phase", "z"), np.ones((2, 4, 3))),
         "h_over_d": ("scene", [5.0, 6.0]), "steady": ("scene", [1, 0])},
        coords={"scene": ["a", "b"], "z_over_d": ("z", [0.25, 0.75, 1.25]),
                "gamma": ("scene", [0.0, 2.13]), "seed": ("scene", [1, 1]),
                "n_paper": ("scene", [62500, 62500])},
        attrs={"d": D})
    red = vr.reduce_sweep(sw, "still", FREQ)
    assert red.attrs["frequency"] == FREQ
    assert red.sizes["scene"] == 1 and str(red["reading"].values[0]) == "still"
    assert float(red["vx"].values[0, 0]) == pytest.approx(1 / math.sqrt(9.81 * D), rel=1e-3)
    with pytest.raises(ValueError, match="reading"):
        vr.reduce_sweep(sw, "wobbly", FREQ)


@pytest.mark.parametrize("reading", vr.READINGS)
def test_each_reading_study_makes_the_deck_it_says(root, reading):
    """The study's config runs the vibration rows only, on 3 beds, no h_stop chain; its
    vibrated decks wiggle the bed spheres by A = Γ g/ω² along y, and the floor mesh by the
    same A, period and phase (moving) or leave the primitive floor plane still."""
    cfg = gconfig.load(root / "reference" / "vibration" / f"study-{reading}.yaml")
    pts = sweep.points(cfg)
    assert sorted(p.gamma for p in pts) == [0.0, 2.13, 4.26, 6.4]
    assert {p.theta for p in pts} == {20.0} and sweep.hstop_cases(cfg) == []
    assert sweep.seeds(cfg) == [1, 2, 3] and cfg["vibration"]["floor"] == reading
    scene = sweep.scene(cfg, next(p for p in pts if p.gamma == 2.13))
    assert scene.vibration.floor == reading
    deck = li.segment_input(scene, segment=1, restart_in="in.restart",
                            restart_out="out.restart", atom_dump="a.dump",
                            contact_dump="c.contacts", segment_steps=scene.steps_per_period)
    bed = re.search(r"fix\s+vibrate bed move wiggle 0.0 (\S+) 0.0 (\S+)", deck)
    assert bed and float(bed.group(1)) == pytest.approx(
        2.13 * 9.81 / (2 * math.pi * cfg["vibration"]["frequency"]) ** 2, rel=1e-6)
    floor = re.search(r"move/mesh mesh floormesh wiggle amplitude 0.0 (\S+) 0.0 period (\S+)",
                      deck)
    if reading == "moving":
        assert floor and floor.groups() == bed.groups() and "zplane" not in deck
    else:
        assert floor is None and "primitive type 2 zplane 0.0" in deck


def test_profile_figure_draws_both_readings(tmp_path):
    from granflow.present.figures import readings

    path = readings.readings_figure(_profiles(), tmp_path)
    assert path.name == "vibration-profiles.png" and path.stat().st_size > 10_000


def _study(root, reading, ps):
    """A study's results directory: fits/fits.nc of per-seed ξ fits, sweep/sweep.nc."""
    from granflow.core.provenance import write_dataset
    from granflow.reduce.scaling import shear_rate_scale, temperature_scale, velocity_scale

    per = {s + 1: _seed_pairs(p) for s, p in enumerate(ps)}
    pairs, real = combine_realizations(per)
    (root / "fits").mkdir(parents=True)
    (root / "sweep").mkdir()
    write_dataset(fits_dataset(pairs, {}, realizations=real), str(root / "fits" / "fits.nc"))
    prof = _profiles().isel(scene=slice(0, 9))  # one reading's scenes
    v, t, s = velocity_scale(D), temperature_scale(D), shear_rate_scale(D)
    sw = xr.Dataset({"vx": prof["vx"] * v, "T": prof["T"] * t,
                     "T_incoherent": prof["T_incoherent"] * t,
                     "shear_rate": prof["shear_rate"] * s, "vy_phase": prof["vy_phase"] * v,
                     "h_over_d": prof["h_over_d"], "steady": prof["steady"]},
                    coords={k: prof[k] for k in ("z_over_d", "gamma", "seed", "n_paper")},
                    attrs={"d": D})
    sw = sw.assign_coords(lambda_over_d=("scene", np.full(9, 3.0)))
    sw = sw.assign_coords(scene=[f"s{k}" for k in range(9)])
    sw.to_netcdf(root / "sweep" / "sweep.nc")
    return root


def test_store_then_page_prints_every_table_from_the_stored_files(root, tmp_path, capsys):
    from granflow import cli
    from granflow.present import vibration_page as vp

    studies = {"moving": _study(tmp_path / "m", "moving", (-0.4, -0.5, -0.6)),
               "still": _study(tmp_path / "s", "still", (-0.9, -1.0, -1.1))}
    out = tmp_path / "ref"
    files = vp.store(studies, out, {r: root / "reference" / "vibration" / f"study-{r}.yaml"
                                    for r in vr.READINGS})
    assert sum(f.stat().st_size for f in files) < 300_000
    assert cli.main(["vibration", "page", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| ξ exponent (Fig. 10) | -0.5 ± 0.058 (n = 3) | out of band | -1 ± 0.058 (n = 3) " \
           "| in band | -1 | -0.5 ± 0.082 (6.1σ) |" in text
    assert "### What the fits depend on" in text and "bed-sphere centres" in text
    assert "peak A ω/√(gd) | 0.336 (from Γ, f) | out of band" in text


def test_the_page_quotes_the_tables_printed_from_the_stored_data(root, monkeypatch):
    from granflow.present import vibration_page as vp

    page = (root / "docs" / "explanation" / "vibration.md").read_text()
    block = page.split("<!-- vibration:begin -->\n")[1].split("<!-- vibration:end -->")[0]
    monkeypatch.chdir(root)
    assert block == vp.page("reference/vibration")
