"""h_stop bisection (paper Sec. 3.1) against a synthetic Pouliquen-law oracle, Eq. (1)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from granflow.model.scene import G
from granflow.run import chain_run, hstop, hstop_search

D = 0.006  # m
SQRT_GD = math.sqrt(G * D)
BEADS_PER_D = 500  # beads per unit of h/d on the synthetic base
N_MIN, N_MAX = 2 * BEADS_PER_D, 40 * BEADS_PER_D
THETA1, THETA2, L = 20.92, 33.56, 4.73  # the paper's Gamma = 0 fit


def h_stop_oracle(theta_deg):
    """Eq. (1) solved for h_stop/d; inf below theta_1, <= 0 above theta_2."""
    t1, t2, t = (math.tan(math.radians(a)) for a in (THETA1, THETA2, theta_deg))
    if t <= t1:
        return math.inf
    return L * math.log((t2 - t1) / (t - t1))


def run_search(h_true, tol, dilation=1.0, bracket=None):
    """Drive the state machine with an oracle: flowing iff the deposit height exceeds h_true."""
    b = bracket or hstop_search.start(N_MAX, N_MIN)
    while hstop_search.status(b, tol) == "probing":
        n = hstop_search.next_probe_n(b)
        h_deposit = n / BEADS_PER_D
        flowing = h_deposit > h_true
        b = hstop_search.update(b, n, h_deposit * (dilation if flowing else 1.0), flowing)
    return b


@pytest.mark.parametrize("theta", [21.0, 22.0, 24.0, 26.0, 28.0])
@pytest.mark.parametrize("tol", [0.5, 0.1])
def test_bisection_converges_to_oracle(theta, tol):
    h_true = h_stop_oracle(theta)
    assert 2 < h_true < 40
    b = run_search(h_true, tol)
    res = hstop_search.result(b)
    assert hstop_search.status(b, tol) == "converged" and res.kind == "value"
    assert res.half_width <= tol
    assert abs(res.h_stop - h_true) <= res.half_width + 1e-12
    # n_max, n_min, then bisections until the N interval is <= 2 tol beads-per-d wide
    bisections = math.ceil(math.log2((N_MAX - N_MIN) / (2 * tol * BEADS_PER_D)))
    assert 2 + bisections - 1 <= res.n_probes <= 2 + bisections + 1
    assert [p.n for p in b.history[:2]] == [N_MAX, N_MIN]


def test_dilated_flowing_heights_still_bracket_h_stop():
    h_true = h_stop_oracle(24.0)
    res = hstop_search.result(run_search(h_true, 0.25, dilation=1.05))
    assert res.kind == "value" and abs(res.h_stop - h_true) <= res.half_width


def test_h_stop_above_range_is_a_lower_bound():
    b = run_search(h_stop_oracle(20.0), 0.25)  # theta < theta_1: never flows
    assert hstop_search.status(b, 0.5) == "above_range"
    res = hstop_search.result(b)
    assert res.kind == "lower_bound" and res.h_stop == pytest.approx(40.0)
    assert res.n_probes == 1
    with pytest.raises(hstop_search.BracketError, match="above the range"):
        hstop_search.next_probe_n(b)


def test_h_stop_below_range_is_an_upper_bound():
    b = run_search(h_stop_oracle(35.0), 0.25)  # theta > theta_2: h_stop <= 0
    assert hstop_search.status(b, 0.5) == "below_range"
    res = hstop_search.result(b)
    assert res.kind == "upper_bound" and res.h_stop == pytest.approx(2.0)
    assert res.n_probes == 2
    with pytest.raises(hstop_search.BracketError, match="below the range"):
        hstop_search.next_probe_n(b)


def test_adjacent_n_stop_the_search():
    b = hstop_search.Bracket(h_flow=10.2, n_flow=101, h_arrest=9.0, n_arrest=100)
    assert hstop_search.converged(b, tol_over_d=0.01)
    with pytest.raises(hstop_search.BracketError, match="adjacent"):
        hstop_search.next_probe_n(b)


def test_contradictory_probes_are_refused():
    b = hstop_search.Bracket(h_flow=10.0, n_flow=5000, h_arrest=4.0, n_arrest=2000)
    assert hstop_search.next_probe_n(b) == 3500
    with pytest.raises(hstop_search.BracketError, match="outside"):
        hstop_search.update(b, 1500, 3.0, flowing=True)
    with pytest.raises(hstop_search.BracketError, match="n_arrest"):
        hstop_search.Bracket(h_flow=4.0, n_flow=2000, h_arrest=10.0, n_arrest=5000,
                      n_min=1000, n_max=9000)
    with pytest.raises(hstop_search.BracketError, match="n_min"):
        hstop_search.Bracket(h_flow=4.0, n_flow=2000)


def test_a_stored_bracket_reads_back():
    """A step file of a finished chain (format tag as written since the first chains)."""
    text = ('{"format": "granflow.hstop.bracket/1", "h_arrest": 2.5, "h_flow": 4.5, '
            '"n_arrest": 1500, "n_flow": 2500, "n_min": 1000, "n_max": 20000, "history": '
            '[{"n": 20000, "h": 40.0, "flowing": true}, {"n": 1000, "h": 2.0, '
            '"flowing": false}, {"n": 2500, "h": 4.5, "flowing": true, "decided": true}, '
            '{"n": 1500, "h": 2.5, "flowing": false}]}')
    b = hstop_search.from_json(text)
    assert (b.n_flow, b.n_arrest, len(b.history)) == (2500, 1500, 4)
    res = hstop_search.result(b)
    assert res.kind == "value" and res.h_stop == 3.5 and res.half_width == 1.0
    assert json.loads(hstop_search.to_json(b))["format"] == "granflow.hstop.bracket/1"


def test_read_step_gives_the_record_and_its_bracket(tmp_path):
    """A step file as hstop_step writes it: the record comes back whole (its bracket keeps
    the format tag), the bracket equals the one written."""
    bracket = hstop_search.update(hstop_search.start(N_MAX, N_MIN), N_MAX, 40.0, True)
    probes = [{"n": N_MAX, "h_over_d": 40.0, "flowing": True}]
    path = tmp_path / "step_1.json"
    path.write_text(json.dumps({"bracket": json.loads(hstop_search.to_json(bracket)),
                                "probes": probes, "status": "pending"}))
    record, got = hstop.read_step(path)
    assert got == bracket and record["probes"] == probes
    assert record["bracket"]["format"] == "granflow.hstop.bracket/1"
    path.write_text(json.dumps({"bracket": {**record["bracket"], "format": "other/1"}}))
    with pytest.raises(hstop_search.BracketError, match="other/1"):
        hstop.read_step(path)


def test_json_round_trip():
    b = run_search(h_stop_oracle(24.0), 0.5)
    half = hstop_search.Bracket(n_min=N_MIN, n_max=N_MAX, h_flow=40.1, n_flow=N_MAX,
                         history=(hstop_search.Probe(N_MAX, 40.1, True),))
    for bracket in (b, half, hstop_search.start(N_MAX, N_MIN)):
        assert hstop_search.from_json(hstop_search.to_json(bracket)) == bracket
    assert json.loads(hstop_search.to_json(b))["format"] == hstop_search.JSON_FORMAT
    # a search resumed from its JSON continues where it stopped
    partial = hstop_search.from_json(hstop_search.to_json(hstop_search.Bracket(**{
        **{k: getattr(b, k) for k in ("n_min", "n_max")}, "history": b.history[:3],
        "n_flow": N_MAX, "h_flow": 40.0, "n_arrest": N_MIN, "h_arrest": 2.0})))
    assert hstop_search.result(run_search(h_stop_oracle(24.0), 0.5, bracket=partial)).kind == "value"


# ---- probe classification -----------------------------------------------------------------
def probe_ts(mean_vx, t_max=3.0, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, t_max + 0.005, 0.01)
    v = mean_vx(t) + noise * rng.standard_normal(t.size)
    return xr.Dataset({"mean_vx": ("time", v), "surface_vx": ("time", 1.5 * v)},
                      coords={"time": t})


def test_flow_decaying_to_rest_is_arrested():
    ts = probe_ts(lambda t: 0.5 * SQRT_GD * np.exp(-t / 0.2), noise=1e-5)
    verdict = hstop_search.classify_probe(ts, d=D, threshold=0.01, window=0.5)
    assert verdict.decided and not verdict.flowing and verdict.reason.startswith("arrested")
    assert abs(verdict.mean_vx_over_sqrt_gd) < 0.01
    early = hstop_search.classify_probe(ts.sel(time=slice(None, 1.0)), d=D, threshold=0.01,
                                 window=0.5)
    assert early.flowing and not early.decided and early.reason.startswith("decelerating")


def test_steady_flow_is_flowing():
    ts = probe_ts(lambda t: 0.8 * SQRT_GD + 0 * t, noise=0.02 * SQRT_GD)
    verdict = hstop_search.classify_probe(ts, d=D, threshold=0.01, window=0.5)
    assert verdict.flowing and verdict.decided
    assert verdict.mean_vx_over_sqrt_gd == pytest.approx(0.8, rel=0.01)


def test_slow_but_growing_is_flowing():
    ts = probe_ts(lambda t: 0.002 * SQRT_GD * t, noise=1e-6)
    verdict = hstop_search.classify_probe(ts, d=D, threshold=0.01, window=0.5)
    assert verdict.flowing and verdict.decided and "growing" in verdict.reason


def test_probe_too_short():
    verdict = hstop_search.classify_probe(probe_ts(lambda t: 0 * t, t_max=0.6), d=D, threshold=0.01,
                                   window=0.5)
    assert not verdict.decided and verdict.reason == "too short"


def test_cut_height_keeps_the_n_lowest_flowing_beads(tmp_path):
    """The height a thinned probe is cut at: midway between the n-th and the (n+1)-th lowest
    flowing bead of the last snapshot; bed beads do not count."""
    from granflow.engine.dump import ATOM_COLUMNS, binary_snapshot
    from granflow.engine.liggghts_input import BED_TYPE

    z_flow = np.array([0.05, 0.01, 0.03, 0.02, 0.04])
    z = np.r_[[0.0, 0.1], z_flow]
    given = {"type": np.r_[np.full(2, BED_TYPE), np.ones(5)], "z": z,
             "id": np.arange(1.0, 8.0), "radius": np.full(7, D / 2)}
    cols = {name: given.get(name, np.zeros(7)) for name in ATOM_COLUMNS}
    box = [(0.0, 1.0), (0.0, 1.0), (0.0, 1.0)]
    path = tmp_path / "seg0001.bin"
    path.write_bytes(binary_snapshot(0, {**cols, "z": z + 1.0}, box)
                     + binary_snapshot(100, cols, box))
    assert chain_run.cut_height(path, 2) == pytest.approx(0.025)  # the last snapshot's z
    assert chain_run.cut_height(path, 4) == pytest.approx(0.045)
    with pytest.raises(ValueError, match="cannot keep 5 of the 5 beads"):
        chain_run.cut_height(path, 5)


# ---- undecided probes and the lowest probe ------------------------------------------------
def run_search_undecided(h_true, tol, undecided_band):
    """Oracle search where probes within ``undecided_band`` (h/d) of h_true stay undecided."""
    b = hstop_search.start(N_MAX, N_MIN)
    while hstop_search.status(b, tol) == "probing":
        n = hstop_search.next_probe_n(b)
        h = n / BEADS_PER_D
        decided = abs(h - h_true) > undecided_band
        b = hstop_search.update(b, n, h, h > h_true, decided=decided)
    return b


def test_undecided_probe_moves_no_end_of_the_bracket():
    b = hstop_search.Bracket(h_flow=10.0, n_flow=5000, h_arrest=4.0, n_arrest=2000, n_min=1000,
                      n_max=20000)
    after = hstop_search.update(b, 3500, 7.0, flowing=True, decided=False)
    assert (after.n_flow, after.h_flow, after.n_arrest, after.h_arrest) == (5000, 10.0, 2000, 4.0)
    assert after.undecided == (3500,) and not after.history[-1].flowing
    # the next probe bisects the wider of the two gaps around the undecided count
    assert hstop_search.next_probe_n(after) in ((2000 + 3500) // 2, (3500 + 5000) // 2)
    with pytest.raises(hstop_search.BracketError, match="repeats"):
        hstop_search.update(after, 3500, 7.0, flowing=False)
    assert hstop_search.from_json(hstop_search.to_json(after)) == after


def test_search_with_undecided_band_still_brackets_h_stop():
    h_true = h_stop_oracle(24.0)
    b = run_search_undecided(h_true, 0.25, undecided_band=0.6)
    res = hstop_search.result(b)
    assert hstop_search.status(b, 0.25) in ("converged", "stalled")
    assert res.kind == "value" and res.n_undecided >= 1
    # the bracket never closes across the undecided band: h_stop lies inside it
    assert b.h_arrest <= h_true <= b.h_flow
    assert res.half_width >= 0.6 - 1.0 / BEADS_PER_D
    assert all(not (p.decided and abs(p.h - h_true) <= 0.6) for p in b.history)


def test_undecided_everywhere_below_the_start_is_only_an_upper_bound():
    # the old rule (undecided = flowing) would report h_stop below the range here; a narrow
    # range of bead counts, as every one of them gets probed before the chain stalls
    n_max, n_min = 2 * BEADS_PER_D, 2 * BEADS_PER_D - 40
    b = hstop_search.start(n_max, n_min)
    b = hstop_search.update(b, n_max, 40.0, True)
    while hstop_search.status(b, 0.5) == "probing":
        n = hstop_search.next_probe_n(b)
        b = hstop_search.update(b, n, n / BEADS_PER_D, False, decided=False)
    assert hstop_search.status(b, 0.5) == "stalled"
    res = hstop_search.result(b)
    assert res.kind == "upper_bound" and res.h_stop == pytest.approx(40.0)
    assert res.n_undecided == len(b.history) - 1 >= 2


def test_undecided_start_ends_the_chain():
    b = hstop_search.update(hstop_search.start(N_MAX, N_MIN), N_MAX, 40.0, True, decided=False)
    assert hstop_search.status(b, 0.5) == "undecided" and hstop_search.result(b).kind == "undecided"
    with pytest.raises(hstop_search.BracketError, match="undecided"):
        hstop_search.next_probe_n(b)


def test_old_json_without_decided_reads_as_decided():
    text = hstop_search.to_json(hstop_search.update(hstop_search.start(N_MAX, N_MIN), N_MAX, 40.0, True))
    data = json.loads(text)
    for p in data["history"]:
        p.pop("decided")
    b = hstop_search.from_json(json.dumps(data))
    assert b.history[0].decided and b.n_flow == N_MAX


def test_gap_fill_height_known_answer():
    # no bed: nothing to fill; a bed of touching-free spheres of diameter 3d at coverage 0.45
    # leaves 3d (1 - 0.3) = 2.1d of free height below its top
    assert hstop.gap_fill_height_over_d(3.0, 0.0) == pytest.approx(3.0)
    assert hstop.gap_fill_height_over_d(3.0, 0.45) == pytest.approx(2.1)
    # the quick preset's 10d x 10d bed: 6 spheres of 3d, coverage 6 pi 9/4 / 100 = 0.424
    cov = 6 * math.pi * 9 / 4 / 100
    fill = hstop.gap_fill_height_over_d(3.0, cov)
    assert fill == pytest.approx(3.0 * (1 - 2 * cov / 3))
    assert 2.1 < fill < 2.2  # above the old lowest probe, 1.5d nominal
    per_d = 1.25 * 100  # beads per unit h/d on 10d x 10d
    n = hstop.min_probe_n(1.5, 3.0, cov, per_d)
    assert n == math.ceil(per_d * (fill + 1.5))
    assert n / per_d > fill + 1.5 - 1e-9
    with pytest.raises(ValueError, match="coverage"):
        hstop.gap_fill_height_over_d(3.0, 1.2)


def test_probe_controller_reports_undecided_at_the_cap(monkeypatch, tmp_path):
    """A probe still decelerating at probe_time is 'done' but undecided, not flowing."""
    from types import SimpleNamespace

    ts = probe_ts(lambda t: 0.5 * SQRT_GD * np.exp(-t / 0.8), t_max=1.2, noise=1e-6)
    monkeypatch.setattr(hstop, "run_time_series", lambda scene, run_dir, state: ts)
    scene = SimpleNamespace(d=D, dt=1e-3, timing=SimpleNamespace(segment_time=0.5),
                            steps=lambda t: int(round(t / 1e-3)))
    ctl = hstop.ProbeController(threshold=0.01, window=0.5, probe_time=3.0)
    early = SimpleNamespace(segments=[1], t_settled=0.0, t_now=1.2, verdict=None)
    assert ctl.after_segment(scene, tmp_path, early) == "continue"
    assert not early.verdict["decided"]
    capped = SimpleNamespace(segments=[1], t_settled=0.0, t_now=2.8, verdict=None)
    assert ctl.after_segment(scene, tmp_path, capped) == "done"
    assert not capped.verdict["decided"] and not capped.verdict["flowing"]
    assert "undecided at the probe time limit" in capped.verdict["reason"]


def _fake_chain(root, probes):
    """A chain directory with one step file recording ``probes`` [(n, flowing, decided)]."""
    root.mkdir(parents=True)
    recs = []
    for n, flowing, decided in probes:
        (root / f"probe~{n}").mkdir()
        (root / f"probe~{n}" / "state.json").write_text("{}")
        recs.append({"n": n, "flowing": flowing, "decided": decided, "simulated_time": 1.0,
                     "wall_seconds": 1.0})
    b = hstop_search.Bracket(n_min=100, n_max=3000)
    (root / "step~0.json").write_text(json.dumps(
        {"bracket": json.loads(hstop_search.to_json(b)), "probes": recs, "status": "probing"}))
    return str(root)


def test_find_source_prefers_the_same_theta_then_the_smallest_flowing_probe(tmp_path):
    nb = [{"theta": 24.0, "gamma": 0.0,
           "root": _fake_chain(tmp_path / "a", [(2500, True, True), (900, True, True),
                                                (700, False, True)])},
          {"theta": 23.0, "gamma": 0.21,
           "root": _fake_chain(tmp_path / "b", [(2500, True, True), (800, True, True)])},
          {"theta": 27.0, "gamma": 0.21,
           "root": _fake_chain(tmp_path / "c", [(750, True, True)])}]
    assert hstop.find_source(24.0, 0.21, 750, nb) == Path(nb[0]["root"]) / "probe~900"
    assert hstop.find_source(24.0, 0.21, 1000, nb) == Path(nb[0]["root"]) / "probe~2500"
    assert hstop.find_source(23.0, 0.0, 780, nb) == Path(nb[1]["root"]) / "probe~800"
    assert hstop.find_source(23.0, 0.0, 2600, nb) is None
    # another theta never serves (hstop.SOURCE_THETA_RANGE = 0): its flow is not this one's
    assert hstop.find_source(22.0, 0.21, 700, nb) is None


def test_a_neighbour_counts_once_its_chain_is_over(tmp_path):
    root = _fake_chain(tmp_path / "a", [(2500, True, True)])
    assert hstop._neighbour({"theta": 24.0, "gamma": 0.0, "root": root}) is None
    step = json.loads((Path(root) / "step~0.json").read_text())
    step["status"] = "converged"
    step["bracket"] = json.loads(hstop_search.to_json(hstop_search.Bracket(
        n_min=100, n_max=3000, n_flow=900, h_flow=6.0, n_arrest=800, h_arrest=5.4)))
    (Path(root) / "step~1.json").write_text(json.dumps(step))
    assert hstop._neighbour({"theta": 24.0, "gamma": 0.0, "root": root}) == hstop_search.Neighbour(
        24.0, 0.0, "value", 6.0, 5.4)
