"""Ablation: which set-up knob moves which of the paper's laws, and how far.

Each variant of the config's ``ablation`` section changes one or more knobs of the set-up
against the default sweep:

* ``floor``: ``vibration.floor`` (``moving``: the flat floor under the bed vibrates with the
  bed spheres, the paper's vibrated xy-plane; ``still``: only the bed spheres move);
* ``torsion_torque``: ``material.torsion_torque`` (LIGGGHTS' torsional part of
  ``rolling_friction cdt``, absent from the paper's Appendix A);
* ``dt``: ``timing.dt`` (s);
* ``coverage``: ``bed.coverage``.

A variant runs the ablation's rows (``vibration``, its default part: theta = 20 deg, the
Table 2 N of the preset, Gamma = 2.13, 4.26, 6.40), when it lists ``flowrule`` the h_stop
chains of Eq. 1 at Gamma = 0, and when it lists ``gravity`` the gravity rows of
``ablation.gravity_rows`` (for Eqs. 2, 5 and 6, which also need its flow rule). Every run uses the production code (``granflow.model.sweep``,
``granflow.run.simulate`` with the steady-state controller, ``granflow.run.hstop``), so a variant differs
from the default sweep in its knobs only. The default variant (no knob) is the default sweep
itself: its runs are read from ``results/scenes`` and ``results/hstop``, not repeated.

The table (:func:`table_rows`) holds, for each variant, the fits.csv rows of the laws in
:data:`LAWS` (``granflow.analysis.sweep_fits.analyse`` on the variant's own sweep and h_stop data).
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from granflow.analysis import fit_table
from granflow.analysis import sweep_fits as analysis
from granflow.analysis.fit_table import write_rows_csv
from granflow.model import sweep
from granflow.model.sweep import HStopCase, ScenePoint
from granflow.reduce import collect
from granflow.run import chain_run, hstop_chain
from granflow.run.hstop import collect_hstop

#: knob name -> (config section, key)
KNOBS: dict[str, tuple[str, str]] = {
    "floor": ("vibration", "floor"),
    "torsion_torque": ("material", "torsion_torque"),
    "dt": ("timing", "dt"),
    "coverage": ("bed", "coverage"),
}
PARTS = ("vibration", "flowrule", "gravity")
BASELINE = "default"

#: (parameter, regular expression its whole fits.csv condition matches) of the table's laws
LAWS: tuple[tuple[str, str], ...] = (
    ("xi_exponent", r"theta=20"),                                   # Eq. 7, Fig. 10
    ("xi_exponent", r"theta=20, eq7=slip"),                         # Eq. 7 with slip
    ("xi_exponent", r"theta=20, quantity=delta_over_beta_d, T=total"),
    ("kappa", r"theta=20, N=\d+, gamma=2\.13, .*"),                 # Eq. 12, Fig. 13
    ("gamma_vy", r"theta=20, N=\d+, gamma=2\.13, .*"),
    ("alpha", r"theta=20, T=(total|incoherent)"),                   # Eq. 9
    ("beta", r"theta=20, T=(total|incoherent)"),
    ("theta1_deg", r"gamma=0, .*"),                                 # Eq. 1 at Gamma = 0
    ("theta2_deg", r"gamma=0, .*"),
    ("L", r"gamma=0, .*"),
    ("c3D", r"regime=gravity, .*"),                                 # Eq. 2
    ("beta_pouliquen", r"regime=gravity"),                          # Eq. 5
    ("v_over_vs", r"regime=gravity"),                               # Fig. 7 inset
    ("beta_tilde", r"regime=gravity, hstop_eff=.*"),                # Eq. 6
)


@dataclass(frozen=True)
class Variant:
    """One set of knob settings; ``parts`` say which runs it needs."""

    id: str
    knobs: Mapping[str, Any] = field(default_factory=dict)
    parts: tuple[str, ...] = ("vibration",)

    @property
    def is_baseline(self) -> bool:
        return not self.knobs


def variants(config: Mapping[str, Any]) -> list[Variant]:
    """The default sweep (id ``default``) and every variant of ``config["ablation"]``."""
    out = [Variant(BASELINE, {}, PARTS)]
    for v in config["ablation"]["variants"]:
        knobs = {k: v[k] for k in KNOBS if k in v}
        if not knobs:
            raise ValueError(f"config key 'ablation.variants' {v['id']!r}: no knob set; "
                             f"knobs are {sorted(KNOBS)}")
        parts = tuple(v.get("parts", ["vibration"]))
        bad = [p for p in parts if p not in PARTS]
        if bad or v["id"] == BASELINE:
            raise ValueError(f"config key 'ablation.variants' {v['id']!r}: parts {bad} or id "
                             f"not allowed; parts are {PARTS}, ids other than {BASELINE!r}")
        out.append(Variant(str(v["id"]), knobs, parts))
    ids = [v.id for v in out]
    if len(set(ids)) != len(ids):
        raise ValueError(f"config key 'ablation.variants': ids repeat: {ids}")
    return out


def variant_config(config: Mapping[str, Any], variant: Variant) -> dict[str, Any]:
    """``config`` with the variant's knobs set, selecting the ablation's rows and chains."""
    cfg = copy.deepcopy(dict(config))
    for knob, value in variant.knobs.items():
        section, key = KNOBS[knob]
        cfg[section] = {**cfg[section], key: value}
    abl = config["ablation"]
    cfg["rows"] = {}
    if "vibration" in variant.parts:
        cfg["rows"].update(copy.deepcopy(abl["rows"]))
    if "gravity" in variant.parts:
        cfg["rows"].update(copy.deepcopy(abl["gravity_rows"]))
    flow = abl["flowrule"] if "flowrule" in variant.parts else {"theta": []}
    cfg["hstop"] = {**cfg["hstop"],
                    "rows": {flow["row"]: {"theta": list(flow["theta"]), "gamma": [0.0]}}
                    if flow["theta"] else {}}
    return cfg


def check_variant(config: Mapping[str, Any], variant: Variant) -> None:
    """Refuse a variant whose knobs make a scene or chain of its runs impossible
    (:func:`granflow.model.sweep.check_scenes` on its config: a ValueError naming the
    variant, the key, the value and the allowed range). The default variant is checked too:
    its rows need not be the study's."""
    try:
        sweep.check_scenes(variant_config(config, variant))
    except ValueError as err:
        knobs = ", ".join(f"{k} = {v!r}" for k, v in variant.knobs.items())
        raise ValueError(f"config key 'ablation.variants' {variant.id!r} "
                         f"({knobs or 'the study config'}): {err}") from None


def scene_points(config: Mapping[str, Any], variant: Variant) -> list[ScenePoint]:
    cfg = variant_config(config, variant)
    return sweep.points(cfg) if cfg["rows"] else []


def hstop_cases(config: Mapping[str, Any], variant: Variant) -> list[HStopCase]:
    cfg = variant_config(config, variant)
    return sweep.hstop_cases(cfg) if cfg["hstop"]["rows"] else []


def hstop_chain_params(config: Mapping[str, Any], variant: Variant,
                       case: HStopCase) -> dict[str, Any]:
    """What one h_stop chain of the variant depends on: its probes' scene and bead range."""
    cfg = variant_config(config, variant)
    n_min, n_max = sweep.hstop_range(cfg)
    return {"scene": sweep.hstop_scene_params(cfg, case), "n_min": n_min, "n_max": n_max}


def hstop_settings(config: Mapping[str, Any], variant: Variant) -> dict[str, Any]:
    """The variant's h_stop protocol and the ``hstop`` keys that protocol reads
    (:func:`granflow.model.sweep.hstop_settings`): what :func:`run_hstop_chain` is given."""
    cfg = variant_config(config, variant)
    return {"protocol": cfg["hstop"]["protocol"], **sweep.hstop_settings(cfg)}


def run_hstop_chain(chain: Mapping[str, Any], case: Mapping[str, Any],
                    hstop: Mapping[str, Any], out_dir: str | Path, *, mpi_ranks: int = 1,
                    log: Callable[[str], None] = print) -> dict[str, Any]:
    """The whole h_stop chain of ``case`` (theta, gamma, lambda_over_d) under the config's
    protocol (:func:`granflow.run.chain_run.run_chain`); ``chain`` is
    :func:`hstop_chain_params`, ``hstop`` :func:`hstop_settings`. Returns
    :func:`granflow.run.hstop_chain.summary`."""
    last = chain_run.run_chain(hstop_chain.chain_of(
        hstop["protocol"], out_dir, scene_params=chain["scene"],
        n_min=chain["n_min"], n_max=chain["n_max"], settings=hstop, mpi_ranks=mpi_ranks),
        log=log)
    return hstop_chain.summary(last, theta=case["theta"], gamma=case["gamma"],
                               lambda_over_d=case["lambda_over_d"],
                               tolerance_over_d=hstop["tolerance_over_d"])


def variant_rows(variant_id: str, knobs: Mapping[str, Any], points: Mapping[str, Any],
                 profiles: Sequence[str], hstop_summaries: Sequence[Mapping[str, Any]],
                 d: float) -> list[dict[str, Any]]:
    """The :data:`LAWS` rows of fits.csv for one variant, from its scenes and h_stop cases.

    ``points`` maps scene names to their :class:`granflow.model.sweep.ScenePoint` fields, ``d`` is
    the bead diameter (m). Laws the variant has no data for come out as failed fits.
    """

    sweep_ds = collect.collect_files(list(profiles), points=dict(points)) if profiles else None
    hstop_ds = collect_hstop(list(hstop_summaries), d=d) if hstop_summaries else None
    rows = fit_table.table_rows(analysis.analyse(sweep_ds, hstop_ds))
    out = []
    for parameter, pattern in LAWS:
        for row in rows:
            if row["parameter"] == parameter and re.fullmatch(pattern, row["condition"]):
                out.append({"variant": variant_id, **knobs, **row})
    return out


def knob_columns(config: Mapping[str, Any], variant: Variant) -> dict[str, Any]:
    """The value of every knob in the variant (the default config's where it sets none)."""
    cfg = variant_config(config, variant)
    return {knob: cfg[section].get(key, "") for knob, (section, key) in KNOBS.items()}


COLUMNS = ("variant", *KNOBS, *fit_table.COLUMNS)


def write_csv(rows: Sequence[Mapping[str, Any]], path: str | Path) -> Path:
    """The ablation table, atomically (as fits.csv): one row per variant, law and condition."""

    return write_rows_csv(rows, path, COLUMNS)


#: a fit's status that says the variant has no data for the law (it does not run that part)
_NOT_RUN = ("no h_stop data", "no scene in the sweep")


def not_run(row: Mapping[str, Any]) -> bool:
    """True when a failed row only says that its variant does not run the law's part."""
    return row["value"] == "" and any(s in str(row["status"]) for s in _NOT_RUN)


def markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The ablation table as Markdown: one row per law, one column per variant
    (value ± std, "failed", or "–" where the variant does not run the law's part), the
    paper's value last; the failures' reasons below."""
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    laws = list(dict.fromkeys((r["parameter"], r["condition"]) for r in rows))
    cell = {(r["variant"], r["parameter"], r["condition"]): r for r in rows}
    knobs = {r["variant"]: ", ".join(f"{k}={r[k]}" for k in KNOBS) for r in rows}
    lines = ["| law | condition | " + " | ".join(variants) + " | paper |",
             "|---|---|" + "---|" * (len(variants) + 1)]
    for param, cond in laws:
        cells = []
        for vid in variants:
            r = cell.get((vid, param, cond))
            if r is None or not_run(r):
                cells.append("–")
            elif r["value"] == "":
                cells.append("failed")
            else:
                std = f" ± {float(r['std']):.2g}" if r["std"] != "" else ""
                cells.append(f"{float(r['value']):.3g}{std}")
        paper = next((r["paper_value"] for r in rows if (r["parameter"], r["condition"]) ==
                      (param, cond) and r["paper_value"] != ""), "")
        lines.append(f"| {param} | {cond} | " + " | ".join(cells) +
                     f" | {float(paper):.3g} |" if paper != "" else
                     f"| {param} | {cond} | " + " | ".join(cells) + " |  |")
    lines += ["", "Variants: " + "; ".join(f"`{v}` ({knobs[v]})" for v in variants) + "."]
    failed = [(r["variant"], r["parameter"], r["condition"], r["status"]) for r in rows
              if r["value"] == "" and not not_run(r)]
    if failed:
        lines += ["", "Failed fits: " + "; ".join(f"{v} {p} [{c}]: {s}"
                                                  for v, p, c, s in failed) + "."]
    return "\n".join(lines) + "\n"
