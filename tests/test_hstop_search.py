"""The h_stop search against synthetic h_stop(theta, Gamma) with a stand-in probe (no LIGGGHTS).

The stand-in probe of N beads has height h = N / BEADS_PER_D - FILL (in d) and flows iff
h > h_stop(theta, Gamma). The monotone grid is Eq. (1) with theta_1 lowered by Gamma; the
non-monotone one is the quick preset's h_stop table of seed 1 (at 23 deg, Gamma = 0.021 and 0.13
lie above Gamma = 0), so a neighbour's guess there is wrong.
"""

import math

import pytest

from granflow.run import hstop_search as hs

BEADS_PER_D, FILL = 125.0, 0.8
N_MIN, N_MAX = 170, 2600
TOL = 0.5
THETA1, THETA2, L = 20.92, 33.56, 4.73


def eq1(theta, gamma):
    t1, t2, t = (math.tan(math.radians(a)) for a in (THETA1 - 20 * gamma, THETA2, theta))
    return L * math.log((t2 - t1) / (t - t1))


MONOTONE = {(t, g): eq1(t, g) for t in (22, 23, 24, 25, 26) for g in (0, 0.021, 0.13, 0.21)}
TABLE = {(22, 0): 11.87, (22, 0.021): 10.78, (22, 0.13): 8.25, (22, 0.21): 3.65,
         (23, 0): 5.35, (23, 0.021): 5.96, (23, 0.13): 6.50, (23, 0.21): 3.01,
         (24, 0): 4.30, (24, 0.21): 1.86, (25, 0): 3.08}


def height(n):
    return n / BEADS_PER_D - FILL


def search(h_true, plan, max_probes=99):
    """Run the plan with the stand-in probe; the final bracket."""
    b = hs.start(N_MAX, N_MIN)
    for _ in range(max_probes):
        if hs.search_status(b, TOL, plan) != "probing":
            break
        n = hs.next_n(b, plan)
        b = hs.update(b, n, height(n), height(n) > h_true)
    return b


def plan_of(guess):
    return hs.plan_for(guess, n_min=N_MIN, n_max=N_MAX, beads_per_d=BEADS_PER_D,
                       fill_over_d=FILL, step_over_d=1.0)


def run_grid(truth, use_neighbours):
    """Every case of ``truth`` in chain_order, each guessing from those before it."""
    cases = list(truth)
    done, out = [], {}
    for i in hs.chain_order(cases):
        theta, gamma = cases[i]
        guess = hs.guess_from(theta, gamma, done, 0.8 * TOL) if use_neighbours else None
        b = search(truth[cases[i]], plan_of(guess))
        out[cases[i]] = b
        done.append(hs.Neighbour(theta, gamma, hs.result(b).kind, b.h_flow, b.h_arrest))
    return out


@pytest.mark.parametrize("truth", [MONOTONE, TABLE], ids=["monotone", "table"])
def test_every_case_finds_its_h_stop(truth):
    for case, b in run_grid(truth, use_neighbours=True).items():
        res = hs.result(b)
        assert res.kind == "value", case
        assert res.half_width <= TOL, case
        assert abs(res.h_stop - truth[case]) <= res.half_width + 1e-9, case


def test_a_wrong_guess_costs_probes_never_a_wrong_result():
    # 23 deg, Gamma = 0.13 guessed from its nearest Gamma, 0.21 (3.01): the truth 6.50 lies
    # more than twice as high
    truth = TABLE[(23, 0.13)]
    nb = [hs.Neighbour(23, 0.021, "value", 6.1, 5.8), hs.Neighbour(23, 0.21, "value", 3.2, 2.8)]
    guess = hs.guess_from(23, 0.13, nb, 0.4)
    assert guess.h_high < truth
    good = hs.Guess(truth + 0.4, truth - 0.4, "truth")
    wrong_b, good_b = search(truth, plan_of(guess)), search(truth, plan_of(good))
    for b in (wrong_b, good_b):
        res = hs.result(b)
        assert res.kind == "value" and abs(res.h_stop - truth) <= res.half_width <= TOL
    assert len(wrong_b.history) > len(good_b.history) == 2
    # the first probe (the guessed flowing side) arrested: the search left it upwards
    assert not wrong_b.history[0].flowing and wrong_b.history[1].n > wrong_b.history[0].n


def test_a_far_wrong_guess_downwards_still_brackets():
    truth = TABLE[(22, 0.21)]  # 3.65, guessed from Gamma = 0.13 at 8.25
    b = search(truth, plan_of(hs.Guess(8.65, 7.85, "far")))
    res = hs.result(b)
    assert res.kind == "value" and abs(res.h_stop - truth) <= res.half_width <= TOL


def test_plain_plan_is_todays_bisection():
    truth = MONOTONE[(24, 0)]
    new = search(truth, hs.plain_plan(N_MIN, N_MAX))
    old = hs.start(N_MAX, N_MIN)
    while hs.status(old, TOL) == "probing":
        n = hs.next_probe_n(old)
        old = hs.update(old, n, height(n), height(n) > truth)
    assert [p.n for p in new.history] == [p.n for p in old.history]


def test_fewer_probes_than_todays_search_on_a_monotone_grid():
    new = run_grid(MONOTONE, use_neighbours=True)
    old = run_grid(MONOTONE, use_neighbours=False)
    n_new = sum(len(b.history) for b in new.values())
    n_old = sum(len(b.history) for b in old.values())
    print(f"\nmonotone grid of {len(MONOTONE)} cases: {n_old} probes today, {n_new} with "
          "neighbours' guesses")
    assert n_new < n_old


def test_guess_order_interpolates_then_same_theta_then_same_gamma():
    nb = [hs.Neighbour(22, 0, "value", 12.0, 11.0), hs.Neighbour(24, 0, "value", 5.0, 4.0),
          hs.Neighbour(23, 0.13, "value", 7.0, 6.0)]
    assert hs.guess_from(23, 0, nb, 0.4).h_high == pytest.approx((11.5 + 4.5) / 2 + 0.4)
    assert hs.guess_from(23, 0.21, nb, 0.4).h_high == pytest.approx(6.9)
    assert hs.guess_from(25, 0, nb, 0.4).h_low == pytest.approx(4.1)
    assert hs.guess_from(25, 0.5, nb, 0.4) is None
    bound = [hs.Neighbour(25, 0, "upper_bound", 1.6, None)]
    assert hs.guess_from(26, 0, bound, 0.4) == hs.Guess(1.6, None, bound_source(bound[0]))
    assert hs.guess_from(24, 0, bound, 0.4) is None  # h_stop rises as theta falls
    undecided = [hs.Neighbour(21, 0, "undecided"), hs.Neighbour(22, 0.21, "value", 3.8, 3.5)]
    assert hs.guess_from(21, 0.21, undecided, 0.4) is None


def bound_source(n):
    return f"upper bound at theta {n.theta:g} deg, Gamma {n.gamma:g}"


def test_undecided_before_anything_flowed_goes_to_n_max():
    plan = plan_of(hs.Guess(12.3, 11.5, "x"))
    b = hs.update(hs.start(N_MAX, N_MIN), plan.first, 12.3, False, decided=False)
    assert hs.next_n(b, plan) == N_MAX
    b = hs.update(b, N_MAX, 20.0, False, decided=False)
    assert hs.search_status(b, TOL, plan) == "undecided"
    assert hs.result(b).kind == "undecided"


def test_chain_order_smallest_gamma_steepest_first():
    cases = [(21, 0), (28, 0), (22, 0.21), (22, 0), (28, 0.21), (22, 0.021)]
    assert [cases[i] for i in hs.chain_order(cases)] == [
        (28, 0), (22, 0), (21, 0), (22, 0.021), (28, 0.21), (22, 0.21)]
