"""The chain machine's Gamma bisection (granflow.run.chain.GammaPlan) with stand-in verdicts
of known boundary, and the status vocabulary every chain shares."""

from __future__ import annotations

import math
import subprocess
import sys
import typing

import pytest

from granflow.run import chain

TOL = 0.25


def boundary(gamma_a: float, undecided: tuple[float, float] | None = None):
    """A probe that flows iff Gamma >= gamma_a (undecided inside the given interval)."""
    def run(nxt, probes):
        if undecided and undecided[0] <= nxt.x <= undecided[1]:
            word = "undecided"
        else:
            word = "flowing" if nxt.x >= gamma_a else "arrested"
        return chain.Probe(x=nxt.x, verdict=word, source=nxt.source)
    return run


def search(gamma_a, start, max_probes=12, undecided=None, lo=0.05, hi=6.4):
    plan = chain.GammaPlan(start, lo, hi, TOL, max_probes)
    return plan, chain.replay(plan, boundary(gamma_a, undecided))


def ends(plan, probes):
    b = plan.bracket(probes)
    gamma, half_width = b.estimate(lambda p: p.x)
    return b, gamma, half_width


@pytest.mark.parametrize("start", ["rest", "flow"])
@pytest.mark.parametrize("gamma_a", [0.063, 0.31, 1.7, 5.9])
def test_recovers_a_known_boundary_from_both_sides(start, gamma_a):
    plan, probes = search(gamma_a, start)
    assert plan.status(probes) == "converged"
    b, gamma, half_width = ends(plan, probes)
    assert b.kind == "value"
    assert b.arrested.x < gamma_a <= b.flowing.x
    assert 2 * half_width <= TOL * gamma * (1 + 1e-9)
    # the start, then log bisection: no more probes than the estimate and its two range ends
    assert b.n_probes <= plan.expected_probes() + 2
    assert probes[0].x == (0.0 if start == "rest" else 6.4)


def test_expected_probes_counts_the_start_and_the_bisections():
    # log(6.4/0.05) = 4.85; the tolerance ratio 1.125/0.875 gives log 0.251: 5 halvings
    assert chain.GammaPlan("flow", 0.05, 6.4, TOL).expected_probes() == 6
    for g in (0.2, 0.7, 2.2):
        assert len(search(g, "flow")[1]) == 6


def test_rest_start_that_flows_is_gravity_driven():
    plan, probes = search(0.0, "rest", max_probes=8)
    assert plan.status(probes) == "zero" and len(probes) == 1
    b, gamma, _ = ends(plan, probes)
    assert b.kind == "zero" and gamma == 0.0


def test_flow_start_that_arrests_is_a_lower_bound():
    plan, probes = search(10.0, "flow", max_probes=8)
    b, gamma, _ = ends(plan, probes)
    assert plan.status(probes) == "above_range" and b.kind == "lower_bound"
    assert gamma == 6.4 and len(probes) == 1


def test_out_of_range_ends():
    plan, low = search(0.01, "rest")
    assert plan.status(low) == "below_range"
    b, gamma, _ = ends(plan, low)
    assert b.kind == "upper_bound" and b.flowing.x == pytest.approx(0.05) == gamma
    plan, high = search(9.0, "rest")
    assert plan.status(high) == "above_range"
    assert plan.bracket(high).arrested.x == pytest.approx(6.4)


def test_undecided_probes_move_no_end_and_the_search_goes_around_them():
    plan, probes = search(0.9, "flow", max_probes=14, undecided=(0.5, 0.6))
    und = [p.x for p in probes if not p.decided]
    assert und and all(0.5 <= g <= 0.6 for g in und)  # the first midpoint, 0.566
    b = plan.bracket(probes)
    assert plan.status(probes) == "converged" and b.arrested.x < 0.9 <= b.flowing.x
    assert b.n_undecided == len(set(und))


def test_undecided_everywhere_stalls():
    plan, probes = search(0.9, "flow", max_probes=40, undecided=(0.051, 6.0))
    assert plan.status(probes) == "stalled" and plan.next_probe(probes) is None


def test_undecided_start():
    plan = chain.GammaPlan("rest", 0.05, 6.4, TOL, 5)
    probes = chain.replay(plan, lambda nxt, _: chain.Probe(x=nxt.x, verdict="undecided"))
    assert plan.status(probes) == "undecided" and plan.bracket(probes).kind == "undecided"


def test_the_cap_ends_a_chain_with_its_bracket_pending():
    plan, probes = search(0.31, "rest", max_probes=3)
    assert len(probes) == 3 and plan.status(probes) == "max_probes"
    assert plan.bracket(probes).kind == "pending"


def test_the_next_probe_continues_from_its_own_side():
    plan = chain.GammaPlan("rest", 0.05, 6.4, TOL)
    assert plan.next_probe([]) == chain.NextProbe(0.0, None)  # a fresh pile
    probes = [chain.Probe(0.0, "arrested")]
    nxt = plan.next_probe(probes)
    assert nxt.x == pytest.approx(math.sqrt(0.05 * 6.4)) and nxt.source == 0
    probes.append(chain.Probe(nxt.x, "arrested", source=0))
    assert plan.next_probe(probes).source == 1  # raised on the arrested pile
    flow = chain.GammaPlan("flow", 0.05, 6.4, TOL)
    probes = [chain.Probe(6.4, "flowing")]
    probes.append(chain.Probe(flow.next_probe(probes).x, "flowing", source=0))
    assert flow.next_probe(probes).source == 1  # lowered on the flowing pile


def test_refusals():
    with pytest.raises(chain.ChainError, match="gamma_min"):
        chain.GammaPlan("rest", 0.0, 1.0, TOL)
    with pytest.raises(chain.ChainError, match="start"):
        chain.GammaPlan("sideways", 0.1, 1.0, TOL)
    with pytest.raises(chain.ChainError, match="tolerance"):
        chain.GammaPlan("rest", 0.1, 1.0, 0.0)
    with pytest.raises(chain.ChainError, match="protocol"):
        chain.plan_of("guess", {})


def test_a_plan_and_its_probes_round_trip_through_a_step_record():
    plan, probes = search(0.9, "rest", max_probes=6, undecided=(0.5, 0.6))
    assert chain.plan_of(plan.PROTOCOL, plan.to_dict()) == plan
    assert [chain.Probe.from_dict(p.to_dict(plan.axis), plan.axis) for p in probes] == \
        [chain.Probe(p.x, p.verdict, p.source, p.h_over_d, p.h_nominal_over_d, p.t_arrest)
         for p in probes]
    n = chain.Probe(x=500, verdict="flowing").to_dict(chain.N_AXIS)
    assert n["n"] == 500 and isinstance(n["n"], int)


def test_one_status_vocabulary_for_every_chain():
    assert set(typing.get_args(chain.Status)) == set(chain.STATUSES)
    assert set(typing.get_args(chain.Kind)) == set(chain.KINDS)


def test_the_pure_module_knows_nothing_about_liggghts():
    """Importing granflow.run.chain loads no other granflow module (no runs, no files)."""
    code = ("import sys, granflow.run.chain; "
            "print(sorted(m for m in sys.modules if m.startswith('granflow')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "['granflow', 'granflow.run', 'granflow.run.chain']"
