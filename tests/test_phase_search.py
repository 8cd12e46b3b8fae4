"""The Gamma bisection (granflow.run.phase_search) with stand-in verdicts of known boundary."""

from __future__ import annotations

import math

import pytest

from granflow.run import phase_search as ps

TOL = 0.25


def boundary(gamma_a: float, undecided: tuple[float, float] | None = None):
    """A verdict that flows iff Gamma >= gamma_a (undecided inside the given interval)."""
    def verdict(g: float) -> tuple[bool, bool]:
        if undecided and undecided[0] <= g <= undecided[1]:
            return True, False
        return g >= gamma_a, True
    return verdict


@pytest.mark.parametrize("protocol", ["rest", "flow"])
@pytest.mark.parametrize("gamma_a", [0.063, 0.31, 1.7, 5.9])
def test_recovers_a_known_boundary_from_both_sides(protocol, gamma_a):
    b = ps.search(boundary(gamma_a), protocol, 0.05, 6.4, TOL, max_probes=12)
    assert ps.status(b, TOL) == "converged"
    res = ps.result(b, TOL)
    assert res.kind == "value"
    assert res.gamma_lo < gamma_a <= res.gamma_hi
    assert 2 * res.half_width <= TOL * res.gamma * (1 + 1e-9)
    # the start, then log bisection: no more probes than the estimate and its two range ends
    assert res.n_probes <= ps.expected_probes(0.05, 6.4, TOL) + 2
    assert b.history[0].gamma == (0.0 if protocol == "rest" else 6.4)


def test_expected_probes_counts_the_start_and_the_bisections():
    # log(6.4/0.05) = 4.85; the tolerance ratio 1.125/0.875 gives log 0.251: 5 halvings
    assert ps.expected_probes(0.05, 6.4, TOL) == 6
    for g in (0.2, 0.7, 2.2):
        b = ps.search(boundary(g), "flow", 0.05, 6.4, TOL, max_probes=12)
        assert len(b.history) == 6


def test_rest_start_that_flows_is_gravity_driven():
    b = ps.search(boundary(0.0), "rest", 0.05, 6.4, TOL, max_probes=8)
    assert ps.status(b, TOL) == "zero" and len(b.history) == 1
    assert ps.result(b, TOL).kind == "zero" and ps.result(b, TOL).gamma == 0.0


def test_flow_start_that_arrests_is_a_lower_bound():
    b = ps.search(boundary(10.0), "flow", 0.05, 6.4, TOL, max_probes=8)
    res = ps.result(b, TOL)
    assert ps.status(b, TOL) == "above_range" and res.kind == "lower_bound"
    assert res.gamma == 6.4 and len(b.history) == 1


def test_out_of_range_ends():
    low = ps.search(boundary(0.01), "rest", 0.05, 6.4, TOL, max_probes=12)
    assert ps.status(low, TOL) == "below_range"
    assert ps.result(low, TOL).kind == "upper_bound"
    assert ps.result(low, TOL).gamma_hi == pytest.approx(0.05)
    high = ps.search(boundary(9.0), "rest", 0.05, 6.4, TOL, max_probes=12)
    assert ps.status(high, TOL) == "above_range"
    assert ps.result(high, TOL).gamma_lo == pytest.approx(6.4)


def test_undecided_probes_move_no_end_and_the_search_goes_around_them():
    b = ps.search(boundary(0.9, undecided=(0.5, 0.6)), "flow", 0.05, 6.4, TOL, max_probes=14)
    assert b.undecided  # the first midpoint, 0.566, was undecided
    assert all(0.5 <= g <= 0.6 for g in b.undecided)
    res = ps.result(b, TOL)
    assert ps.status(b, TOL) == "converged" and res.gamma_lo < 0.9 <= res.gamma_hi
    assert res.n_undecided == len(b.undecided)


def test_undecided_everywhere_stalls():
    b = ps.search(boundary(0.9, undecided=(0.051, 6.0)), "flow", 0.05, 6.4, TOL,
                  max_probes=40)
    assert ps.status(b, TOL) == "stalled"
    with pytest.raises(ps.GammaBracketError):
        ps.next_gamma(b, TOL)


def test_undecided_start():
    b = ps.search(lambda g: (True, False), "rest", 0.05, 6.4, TOL, max_probes=5)
    assert ps.status(b, TOL) == "undecided" and ps.result(b, TOL).kind == "undecided"


def test_the_next_probe_continues_from_its_own_side():
    b = ps.start("rest", 0.05, 6.4)
    assert ps.source_gamma(b) is None
    b = ps.update(b, 0.0, flowing=False)
    g1 = ps.next_gamma(b, TOL)
    assert g1 == pytest.approx(math.sqrt(0.05 * 6.4))
    b = ps.update(b, g1, flowing=False)
    assert ps.source_gamma(b) == pytest.approx(g1)  # raised on the arrested pile
    f = ps.update(ps.start("flow", 0.05, 6.4), 6.4, flowing=True)
    f = ps.update(f, ps.next_gamma(f, TOL), flowing=True)
    assert ps.source_gamma(f) == pytest.approx(math.sqrt(0.05 * 6.4))


def test_refusals():
    with pytest.raises(ps.GammaBracketError, match="gamma_min"):
        ps.start("rest", 0.0, 1.0)
    with pytest.raises(ps.GammaBracketError, match="protocol"):
        ps.start("sideways", 0.1, 1.0)
    b = ps.update(ps.start("flow", 0.05, 6.4), 6.4, flowing=True)
    with pytest.raises(ps.GammaBracketError, match="probed already"):
        ps.update(b, 6.4, flowing=True)
    b = ps.update(b, 1.0, flowing=False)
    with pytest.raises(ps.GammaBracketError, match="outside"):
        ps.update(b, 0.5, flowing=False)
    with pytest.raises(ps.GammaBracketError, match="asks for"):
        ps.update(b, 2.0, flowing=False, tolerance=TOL)
    with pytest.raises(ValueError, match="tolerance"):
        ps.converged(b, 0.0)


def test_json_round_trip():
    b = ps.search(boundary(0.9, undecided=(0.5, 0.6)), "rest", 0.05, 6.4, TOL, max_probes=5)
    assert ps.from_json(ps.to_json(b)) == b
    with pytest.raises(ps.GammaBracketError, match="format"):
        ps.from_dict({"format": "x"})
