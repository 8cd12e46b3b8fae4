"""The chain machine's plans (granflow.run.chain) on recorded stand-in chains.

``tests/data/chain_replay.json`` holds, for stand-in verdicts of known boundary (Gamma_a for
the Gamma bisection, the arrest height for the step-down search), each chain's probes (point
and source), end status and result. Each stand-in is replayed through the plan here: the
same probes, status and numbers.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from granflow.run import chain

RECORDED = json.loads((Path(__file__).parent / "data" / "chain_replay.json").read_text())


def gamma_verdict(gamma_a, undecided=None):
    def verdict(g):
        if undecided and undecided[0] <= g <= undecided[1]:
            return "undecided"
        return "flowing" if g >= gamma_a else "arrested"
    return verdict


def _same(got, want):
    if want is None:
        return got is None or (isinstance(got, float) and math.isnan(got))
    return got == want


@pytest.mark.parametrize("row", RECORDED["gamma"], ids=lambda r: str(r["case"]))
def test_gamma_chain_probes_and_results_are_unchanged(row):
    start, gamma_a, und, lo, hi, tol, cap = row["case"]
    plan = chain.GammaPlan(start, lo, hi, tol, cap)
    verdict = gamma_verdict(gamma_a, und)
    probes = chain.replay(plan, lambda nxt, _: chain.Probe(x=nxt.x, verdict=verdict(nxt.x),
                                                           source=nxt.source))
    assert [p.x for p in probes] == row["gammas"]  # the probed Gammas, in order
    assert [None if p.source is None else probes[p.source].x for p in probes] == \
        row["sources"]  # the state each probe continued from
    status = plan.status(probes)
    # the record names a chain stopped by its cap "probing"
    assert (status if status != "max_probes" else "probing") == row["status"]
    b = plan.bracket(probes)
    gamma, half_width = b.estimate(lambda p: p.x)
    lo_end = 0.0 if b.kind == "zero" else (b.arrested.x if b.arrested else math.nan)
    hi_end = 0.0 if b.kind == "zero" else (b.flowing.x if b.flowing else math.nan)
    got = (b.kind, gamma, half_width, lo_end, hi_end, b.n_probes, b.n_undecided)
    assert all(_same(g, w) for g, w in zip(got, row["result"])), (got, row["result"])


def _step_verdict(n, source, n_true, h_start):
    if source is None and n < h_start:
        return "arrested"  # a launched pile below h_start does not start
    return "flowing" if n >= n_true else "arrested"


@pytest.mark.parametrize("row", RECORDED["step_down"], ids=lambda r: str(r["case"]))
def test_step_down_probes_and_results_are_unchanged(row):
    n_true, h_start, n_entry, coarse = row["case"]
    plan = chain.StepPlan(n_entry=n_entry, n_min=150, n_max=1000, step_n=25,
                          tolerance_over_d=0.125, coarse_fraction=coarse, max_probes=12)

    def run(nxt, probes):
        return chain.Probe(x=nxt.x, verdict=_step_verdict(nxt.x, nxt.source, n_true, h_start),
                           source=nxt.source, h_over_d=nxt.x / 100 - 0.9,
                           h_nominal_over_d=nxt.x / 100)

    probes = chain.replay(plan, run)
    assert [[p.x, p.source] for p in probes] == row["probes"]
    assert plan.status(probes) == row["status"]
    b = plan.bracket(probes)
    got = (b.kind, *b.estimate(lambda p: p.h_over_d),
           *b.estimate(lambda p: p.h_nominal_over_d))
    assert all(_same(g, w) for g, w in zip(got, row["result"])), (got, row["result"])


def test_the_record_covers_every_end():
    ends = {r["status"] for r in RECORDED["gamma"]} | {r["status"] for r in
                                                        RECORDED["step_down"]}
    assert {"converged", "zero", "below_range", "above_range", "undecided", "stalled",
            "probing", "no_entry", "max_probes"} <= ends
