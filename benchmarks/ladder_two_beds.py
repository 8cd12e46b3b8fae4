"""20d x 20d over two beds, judged against quick's three with the ladder's own rule.

Seed 2's study is read from its fits.nc (reference/ladder-studies/quick-base20x20/seed~2/).
The studies of 20d x 20d seed 1 and of quick seeds 1-3 ran on 2026-12-18 on a machine that did
not survive, before studies were archived: their numbers below are copied from
docs/explanation/ladder.md's tables of that day (quick: the per-seed values where the table has them,
else mean and standard error over three seeds; seed 1: value and the fit's own error).
Combined with granflow.studies.ladder.combine, judged with granflow.studies.ladder.verdicts.

    PYTHONPATH=src .venv/bin/python benchmarks/ladder_two_beds.py \
        results/ladder/quick-base20x20/seed~2/fits.nc
"""

import argparse
import math

import numpy as np
import xarray as xr

from granflow.studies import ladder

G0, G21 = "gamma=0, lambda_over_d=3", "gamma=0.21, lambda_over_d=3"
V = "theta=20, N=62500, gamma={}, lambda_over_d=3"
DELTA = "quantity=delta_over_beta_d, T=total"
# law key: (quick: its three per-seed values, or (mean, s.e.) over them, or None;
#           20d x 20d seed 1: (value, the fit's own s.e.))
RECORDED: dict[str, tuple] = {
    f"theta1_deg [{G0}]": ([21.96, 21.83, 21.53], (17.81, 4.10)),
    f"theta2_deg [{G0}]": ([36.2, 28.8, 29.7], (27.63, 0.41)),
    f"L [{G0}]": ([1.99, 3.18, 4.09], (9.76, 5.91)),
    f"theta1_deg [eq1=censored, {G21}]": (None, (math.nan, math.nan)),
    "c3D [regime=gravity, lambda_over_d=3]": ((0.009558, 0.00035), (0.00529, 0.0001)),
    "beta_tilde [regime=gravity, hstop_eff=nv]": ([0.216, 0.042, 0.109], (0.318, 0.015)),
    f"kappa [{V.format(2.13)}]": ([0.134, 0.160, 0.123], (0.127, 0.0024)),
    f"kappa [{V.format(4.26)}]": ((0.238, 0.0092), (0.225, 0.005)),
    f"kappa [{V.format(6.4)}]": ((0.3058, 0.0065), (0.310, 0.007)),
    "alpha [theta=20, T=total]": ((1.012, 0.29), (0.98, 0.14)),
    "beta [theta=20, T=total]": ((1.031, 0.089), (0.95, 0.031)),
    "alpha [theta=20, T=incoherent]": ((0.702, 0.23), (0.95, 0.20)),
    "beta [theta=20, T=incoherent]": ([0.94, 0.98, 0.63], (0.86, 0.042)),
    "xi_exponent [theta=20]": ([-0.55, -0.09, -0.76], (-0.50, 0.17)),
    f"xi_exponent [theta=20, {DELTA}]": ([-0.76, -0.50, -0.87], (-0.81, 0.009)),
    "phi_bulk [theta=20]": ((0.5931, 0.0002), (0.5930, 0.0006)),
    f"ell_over_d [{V.format(2.13)}, T=incoherent]": ((14.4, 2.6), (8.0, 0.4)),
    f"ell_over_d [{V.format(6.4)}, T=incoherent]": ((13.3, 1.7), (6.0, 0.5)),
    f"vs_over_sqrt_gd [{V.format(2.13)}]": ((0.319, 0.024), (0.367, 0.001)),
}
N_QUICK = 3


def quick_mean_sd(q: list[float] | tuple[float, float] | None) -> tuple[float, float]:
    """Quick's mean and standard deviation over its seeds, from the values or (mean, s.e.)."""
    if q is None:
        return math.nan, math.nan
    if isinstance(q, list):
        mean, sd, _, _ = ladder.combine(q)
        return mean, sd
    mean, se = q
    return mean, se * math.sqrt(N_QUICK)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fits", help="seed 2's fits.nc")
    seed2 = ladder.read_fits(xr.open_dataset(ap.parse_args().fits).load(), seed=2)
    keys = list(RECORDED)
    val, spread, fit_se = (np.full((2, len(keys)), np.nan) for _ in range(3))
    rows = []
    for b, key in enumerate(keys):
        quick, (v1, e1) = RECORDED[key]
        law = seed2[key]
        v2, e2 = law["values"][2], law["fit_stderr"]
        qm, qsd = quick_mean_sd(quick)
        mean, sd, se, n = ladder.combine([v1, v2])
        val[:, b], spread[:, b] = (qm, mean), (qsd, sd)
        fit_se[1, b] = np.nanmean([e1, e2]) if n else math.nan
        rows.append((key, qm, qsd, v1, e1, v2, e2, mean, se, n, law))
    ds = xr.Dataset(
        {"value": (("rung", "law"), val), "spread": (("rung", "law"), spread),
         "fit_stderr": (("rung", "law"), fit_se),
         "band_low": ("law", [row[-1]["band_low"] for row in rows]),
         "band_high": ("law", [row[-1]["band_high"] for row in rows])},
        coords={"rung": [ladder.BASE, "quick-base20x20"], "law": keys})
    verdict = ladder.verdicts(ds)
    for key, qm, qsd, v1, e1, v2, e2, mean, se, n, law in rows:
        print(f"{key}\n   quick {qm:.4g} (sd {qsd:.2g}) | s1 {v1:.4g}±{e1:.2g} | "
              f"s2 {v2:.4g}±{e2:.2g} | mean {mean:.4g} ± {se:.2g} (n={n}) | "
              f"paper {law['paper_value']:.4g} [{law['band_low']:.4g}, "
              f"{law['band_high']:.4g}] | {verdict[key]}")


if __name__ == "__main__":
    main()
