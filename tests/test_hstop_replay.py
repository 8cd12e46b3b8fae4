"""Replay stored h_stop probes of a default run: the sequential verdict agrees with the probe rule.

``tests/data/hstop_probes.nc`` holds the bulk velocity series of every probe of a default run
(quick preset, seed 1; written by ``benchmarks/hstop_replay.py --extract``). Each probe is
judged after each of its segments, as the probe controller judged it.
"""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from granflow.run.hstop_search import (classify_probe, sequential_verdict,
                                       verdict_after_segments)

DATA = Path(__file__).parent / "data" / "hstop_probes.nc"


def probes():
    with xr.open_dataset(DATA) as ds:
        ds = ds.load()
    out = []
    for i in range(ds.sizes["probe"]):
        p = ds.isel(probe=i)
        keep = np.isfinite(p["time"].values)
        ts = xr.Dataset({"mean_vx": ("time", p["mean_vx"].values[keep].astype(float))},
                        coords={"time": p["time"].values[keep].astype(float)})
        ends = p["segment_end"].values[np.isfinite(p["segment_end"].values)]
        out.append((str(p["probe"].values), ts, ends, str(p["stored_verdict"].values),
                    dict(d=ds.attrs["d"], threshold=ds.attrs["threshold"],
                         window=ds.attrs["window"])))
    return out


def test_the_extract_covers_a_whole_run():
    names = [p[0] for p in probes()]
    assert len(names) >= 50 and len({n.rsplit("/", 1)[0] for n in names}) == 18


#: replayed from its stored series, the probe rule calls this probe flowing after its third
#: segment (the deceleration -0.01250 against an allowance of 0.01280, 2 % inside), where the
#: run's controller went on and found it arrested two segments later
REPLAY_MISMATCH = {"theta~25/gamma~0/dl~0.333/probe~502": ("arrested", "flowing")}


def test_the_probe_rule_gives_the_stored_verdicts():
    wrong = {name: (stored, v) for name, ts, ends, stored, kw in probes()
             for v, _ in [verdict_after_segments(ts, ends, classify_probe, **kw)]
             if v != stored}
    assert wrong == REPLAY_MISMATCH, "\n".join(
        f"{name}: stored {a}, probe rule {b}" for name, (a, b) in wrong.items())


def test_the_sequential_verdict_agrees_and_is_never_an_earlier_flow():
    bad = []
    for name, ts, ends, _, kw in probes():
        old, t_old = verdict_after_segments(ts, ends, classify_probe, **kw)
        new, t_new = verdict_after_segments(ts, ends, sequential_verdict, **kw)
        if new != old or (new == "flowing" and t_new != t_old) or t_new > t_old:
            bad.append(f"{name}: probe rule {old} at {t_old:.2f} s, sequential {new} at "
                       f"{t_new:.2f} s")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("speed", [0.0, 1e-4])
def test_a_pile_at_rest_is_arrested_after_half_a_window(speed):
    t = np.arange(0.0, 0.49, 0.006125)
    ts = xr.Dataset({"mean_vx": ("time", np.full(t.size, speed))}, coords={"time": t})
    v = sequential_verdict(ts, d=0.006, threshold=0.01, window=0.49)
    assert v.decided and not v.flowing
    assert not classify_probe(ts, d=0.006, threshold=0.01, window=0.49).decided
