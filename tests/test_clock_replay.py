"""benchmarks/clock_replay.py on a synthetic tree with a known answer: two scene runs of the
smoke study, side by side on 2 cores, each taking exactly its price, leave the clock right
at every reading (its time left is the price left); a run that takes twice its price makes
the clock say so once it is past it."""

from __future__ import annotations

import os
import sys

import pytest
from helpers import ROOT

from granflow.model import config as gconfig
from granflow.present import plan_price

sys.path.insert(0, str(ROOT / "benchmarks"))
import clock_replay


@pytest.fixture(scope="module")
def cfg():
    return gconfig.load(ROOT / "config" / "config.yaml", overrides={"fidelity": "smoke"})


def _tree(tmp_path, cfg, stretch):
    """Benchmark files of the smoke study's first two scene runs, both started at one time
    and each taking its expected price (one rank) times its ``stretch``."""
    study = clock_replay.study(tmp_path, cfg)
    names = list(study.runs)[:2]
    jobs = [plan_price.PlannedJob("simulate", {"scene": n}) for n in names]
    priced = plan_price.price_plan(jobs, study)
    start = 1.0e9
    for name, p, k in zip(names, priced, stretch):
        seconds = p.wall("expected") * k
        f = tmp_path / "benchmarks" / "simulate" / f"{name}.tsv"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(f"s\th:m:s\n{seconds:.4f}\t0:00:00\n")
        os.utime(f, (start + seconds, start + seconds))
    return [p.wall("expected") for p in priced]


def test_jobs_that_take_their_price_leave_the_clock_right(tmp_path, cfg):
    walls = _tree(tmp_path, cfg, (1.0, 1.0))
    rows = clock_replay.replay(tmp_path, cfg, every=1.0)
    assert len(rows) == pytest.approx(max(walls), abs=1.5)
    for r in rows:  # before the longer job's last tenth, the clock is the truth
        if r["real"] > 0.1 * max(walls) + 1:
            assert r["left"] == pytest.approx(r["real"], abs=1.0)
    ratio, _ = clock_replay.worst(rows, last_s=0.1 * max(walls) + 1)
    assert ratio == pytest.approx(1.0, abs=0.05)


def test_a_job_at_twice_its_price_is_seen_once_it_is_past_it(tmp_path, cfg):
    walls = _tree(tmp_path, cfg, (2.0, 2.0))
    rows = clock_replay.replay(tmp_path, cfg, every=1.0)
    ratio, _ = clock_replay.worst(rows)
    assert ratio > 1.5  # the price alone says half the time
    late = [r for r in rows if r["t"] > 1.2 * max(walls)]
    assert late and all(r["rate"] > 1.0 for r in late)
