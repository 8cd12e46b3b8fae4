"""The chain machine (granflow.run.chain) against the searches it replaces, on stand-ins.

Each stand-in verdict is replayed through the old search and through the machine's plan:
the probed points, their sources, the end status and the result must be the same.
"""

from __future__ import annotations

import math

import pytest

from granflow.run import chain, phase_search, stepdown

TOL = 0.25


def gamma_verdict(gamma_a, undecided=None):
    def verdict(g):
        if undecided and undecided[0] <= g <= undecided[1]:
            return True, False
        return g >= gamma_a, True
    return verdict


GAMMA_CASES = [(start, gamma_a, und, lo, hi, tol, cap)
               for start in ("rest", "flow")
               for gamma_a, und in [(0.0, None), (0.01, None), (0.063, None), (0.31, None),
                                    (0.9, (0.5, 0.6)), (1.7, None), (5.9, None), (9.0, None),
                                    (10.0, None), (0.9, (0.051, 6.0)), (0.4, (0.0, 7.0))]
               for lo, hi, tol, cap in [(0.05, 6.4, TOL, 12), (0.03, 1.6, 0.25, 8),
                                        (0.05, 6.4, 0.1, 5)]]


def old_gamma(start, verdict, lo, hi, tol, cap):
    b = phase_search.search(verdict, start, lo, hi, tol, cap)
    sources, seen = [], phase_search.start(start, lo, hi)
    for p in b.history:
        sources.append(phase_search.source_gamma(seen))
        seen = phase_search.update(seen, p.gamma, p.flowing, p.decided)
    res = phase_search.result(b, tol)
    return ([p.gamma for p in b.history], sources, phase_search.status(b, tol),
            (res.kind, res.gamma, res.half_width, res.gamma_lo, res.gamma_hi, res.n_probes,
             res.n_undecided))


def new_gamma(start, verdict, lo, hi, tol, cap):
    plan = chain.GammaPlan(start, lo, hi, tol, cap)

    def run(nxt, probes):
        flowing, decided = verdict(nxt.x)
        word = ("flowing" if flowing else "arrested") if decided else "undecided"
        return chain.Probe(x=nxt.x, verdict=word, source=nxt.source)

    probes = chain.replay(plan, run)
    b = plan.bracket(probes)
    g, hw = b.estimate(lambda p: p.x)
    g_lo = 0.0 if b.kind == "zero" else (b.arrested.x if b.arrested else math.nan)
    g_hi = 0.0 if b.kind == "zero" else (b.flowing.x if b.flowing else math.nan)
    sources = [None if p.source is None else probes[p.source].x for p in probes]
    status = plan.status(probes)
    return ([p.x for p in probes], sources, "probing" if status == "max_probes" else status,
            (b.kind, g, hw, g_lo, g_hi, b.n_probes, b.n_undecided))


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


@pytest.mark.parametrize("start, gamma_a, und, lo, hi, tol, cap", GAMMA_CASES)
def test_gamma_chain_probes_and_results_are_unchanged(start, gamma_a, und, lo, hi, tol, cap):
    verdict = gamma_verdict(gamma_a, und)
    old = old_gamma(start, verdict, lo, hi, tol, cap)
    new = new_gamma(start, verdict, lo, hi, tol, cap)
    assert new[0] == old[0]  # the probed Gammas, in order
    assert new[1] == old[1]  # each probe's source state
    assert new[2] == old[2]
    assert all(_same(a, b) for a, b in zip(new[3], old[3])), (new[3], old[3])


# ---- step-down along N: a stand-in pile that arrests below N_TRUE ---------------------------
STEP_CASES = [(n_true, h_start, n_entry, coarse)
              for n_true in (180, 420, 640, 990, 2000)
              for h_start in (0, 500)
              for n_entry in (150, 600)
              for coarse in (0.0, 0.25)]


def _step_verdict(n, source, n_true, h_start):
    if source is None and n < h_start:
        return "arrested"
    return "flowing" if n >= n_true else "arrested"


@pytest.mark.parametrize("n_true, h_start, n_entry, coarse", STEP_CASES)
def test_step_down_probes_and_results_are_unchanged(n_true, h_start, n_entry, coarse):
    kw = dict(n_entry=n_entry, n_min=150, n_max=1000, step_n=25, tolerance_over_d=0.125,
              coarse_fraction=coarse, max_probes=12)
    old_plan, plan = stepdown.StepPlan(**kw), chain.StepPlan(**kw)
    old = []
    while (nxt := stepdown.next_probe(old, old_plan)) is not None:
        old.append(stepdown.StepProbe(n=nxt.n, h_over_d=nxt.n / 100 - 0.9,
                                      h_nominal_over_d=nxt.n / 100,
                                      verdict=_step_verdict(nxt.n, nxt.source, n_true,
                                                            h_start),
                                      source=nxt.source))

    def run(nxt, probes):
        return chain.Probe(x=nxt.x, verdict=_step_verdict(nxt.x, nxt.source, n_true, h_start),
                           source=nxt.source, h_over_d=nxt.x / 100 - 0.9,
                           h_nominal_over_d=nxt.x / 100)

    new = chain.replay(plan, run)
    assert [(p.x, p.source) for p in new] == [(p.n, p.source) for p in old]
    assert plan.status(new) == stepdown.status(old, old_plan)
    r, b = stepdown.result(old, old_plan), plan.bracket(new)
    assert b.kind == r.kind
    for got, want in zip((*b.estimate(lambda p: p.h_over_d),
                          *b.estimate(lambda p: p.h_nominal_over_d)),
                         (r.h_stop_over_d, r.half_width_over_d, r.h_stop_nominal_over_d,
                          r.half_width_nominal_over_d)):
        assert _same(got, want), (got, want)
