"""The phase diagram's chains from the config's ``phase`` section (Fig. 1 measured).

One chain per (pile height h, angle theta, protocol, seed): a bisection in Gamma
(:class:`granflow.run.chain.GammaPlan`) run as a :class:`granflow.run.phase.GammaChain`. This
module turns the validated config into those chains and their scenes, and refuses what the
schema cannot say (before anything runs, naming the key):

* an angle of a protocol at or above ``phase.theta_c``: the Gamma search runs below the
  critical angle (above it the diagram's line comes from the h_stop(theta, Gamma) chains);
* a height outside the h_stop probe range [``hstop.h_min_over_d``, ``hstop.h_max_over_d``];
* ``phase.gamma_min`` not below ``phase.gamma_max``; a tolerance not in (0, 1].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

from granflow.core.errors import ConfigError
from granflow.model import sweep
from granflow.model.scene import Scene, n_for_height

PROTOCOLS = ("rest", "flow")


@dataclass(frozen=True)
class PhaseChain:
    """One Gamma search: a pile of ``h_over_d`` at ``theta`` (deg) by ``protocol``."""

    h_over_d: float
    theta: float
    protocol: str
    seed: int
    lambda_over_d: float

    @property
    def wildcards(self) -> dict[str, str]:
        return {"h": sweep.fmt(self.h_over_d), "theta": sweep.fmt(self.theta),
                "protocol": self.protocol, "seed": str(self.seed)}

    @property
    def name(self) -> str:
        w = self.wildcards
        return f"h~{w['h']}/theta~{w['theta']}/protocol~{w['protocol']}/seed~{w['seed']}"


def _refuse(key: str, value: Any, why: str) -> None:
    raise ConfigError(f"invalid configuration:\n  config key '{key}' = {value!r}: {why}")


def check(config: Mapping[str, Any]) -> None:
    """Refuse a ``phase`` section the schema lets through (see the module docstring)."""
    ph = config.get("phase")
    if not ph:
        return
    tol = ph["tolerance"]
    if not (isinstance(tol, (int, float)) and 0 < tol <= 1):
        _refuse("phase.tolerance", tol, "must be > 0 and <= 1 (the bracket's width over its "
                "midpoint)")
    if not 0 < ph["gamma_min"] < ph["gamma_max"]:
        _refuse("phase.gamma_min", ph["gamma_min"], f"must be > 0 and below phase.gamma_max "
                f"= {ph['gamma_max']!r}")
    theta_c = ph["theta_c"]
    for protocol in PROTOCOLS:
        for theta in ph["protocols"].get(protocol, []):
            if not theta < theta_c:
                _refuse(f"phase.protocols.{protocol}", theta,
                        f"must be below phase.theta_c = {theta_c!r} deg (the Gamma search runs "
                        "below the critical angle; above it the diagram's line comes from "
                        "the h_stop(theta, Gamma) chains)")
        if len(set(ph["protocols"].get(protocol, []))) != len(ph["protocols"].get(protocol, [])):
            _refuse(f"phase.protocols.{protocol}", ph["protocols"][protocol],
                    "an angle is listed twice")
    if not any(ph["protocols"].get(p) for p in PROTOCOLS):
        return  # no chains: the heights are not used
    hs = config["hstop"]
    lo, hi = hs["h_min_over_d"], hs["h_max_over_d"]
    for h in ph["h_over_d"]:
        if not lo <= h <= hi:
            _refuse("phase.h_over_d", h, f"must be inside the h_stop probe range [hstop."
                    f"h_min_over_d, hstop.h_max_over_d] = [{lo!r}, {hi!r}]")


def chains(config: Mapping[str, Any]) -> list[PhaseChain]:
    """Every chain of the config's ``phase`` section (after :func:`check`), in the order
    heights, protocols, angles, seeds."""
    check(config)
    ph = config.get("phase")
    if not ph:
        return []
    out = []
    for h in ph["h_over_d"]:
        for protocol in PROTOCOLS:
            for theta in ph["protocols"].get(protocol, []):
                for seed in ph["seeds"]:
                    out.append(PhaseChain(h_over_d=float(h) + 0.0, theta=float(theta) + 0.0,
                                          protocol=protocol, seed=int(seed),
                                          lambda_over_d=float(ph["lambda_over_d"])))
    return out


def n_beads(config: Mapping[str, Any], chain: PhaseChain) -> int:
    """Flowing beads of the chain's pile (h/d on the config's base)."""
    return n_for_height(chain.h_over_d, sweep.box(config))


def scene(config: Mapping[str, Any], chain: PhaseChain, gamma: float, fresh: bool,
          mpi_ranks: int = 1) -> Scene:
    """The Scene of one probe at ``gamma``; its time limit is ``hstop.probe_time``.

    ``fresh``: the chain's first probe, a new pile. From rest it is settled and tilted to
    theta without a launch (a pile at rest); from flow it is launched like an h_stop probe
    (``timing.launch_theta``), so that it flows before it comes down to theta.
    """
    timing = dict(config["timing"])
    timing["max_time"] = config["hstop"]["probe_time"]
    regime = "vibration" if (chain.protocol == "rest" or not fresh) else "hstop"
    point = sweep.ScenePoint(row="phase", regime=regime, theta=chain.theta, n_paper=0,
                             n=n_beads(config, chain), gamma=float(gamma) + 0.0,
                             lambda_over_d=chain.lambda_over_d)
    # the chain's seed is its bed realization (the config's own seed(s) are the sweep's)
    own = {**sweep.for_seed(config, chain.seed), "timing": timing}
    base = sweep.scene(own, point, mpi_ranks)
    return dataclasses.replace(base, seed=chain.seed)


#: the config sections a chain's probes depend on (its job's params)
CONFIG_KEYS = ("fidelity", "material", "bed", "vibration", "box", "timing", "parallel",
               "hstop", "phase")


def config_subset(config: Mapping[str, Any]) -> dict[str, Any]:
    """The part of a resolved config the chains and their scenes are made of."""
    return {k: config[k] for k in CONFIG_KEYS if k in config}


#: the phase keys a chain's search depends on (its angle, height and seed are its own; the
#: lists of the others, and theta_c, are not part of it)
SEARCH_KEYS = ("gamma_min", "gamma_max", "tolerance", "max_probes", "lambda_over_d")


#: the hstop keys a chain's probes use (the probe verdict and its time limit; not its grid)
PROBE_KEYS = ("threshold", "window", "probe_time")


def chain_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`config_subset` with only the :data:`SEARCH_KEYS` of ``phase``: a chain job's
    params, so that adding an angle or a seed reruns no finished chain."""
    out = config_subset(config)
    out["phase"] = {k: config["phase"][k] for k in SEARCH_KEYS}
    out["hstop"] = {k: config["hstop"][k] for k in PROBE_KEYS}
    return out


def chain_from_wildcards(config: Mapping[str, Any], wildcards: Mapping[str, str]) -> PhaseChain:
    """The configured chain of a job's wildcards (h, theta, protocol, seed)."""
    by_name = {c.name: c for c in chains(config)}
    name = (f"h~{wildcards['h']}/theta~{wildcards['theta']}/protocol~{wildcards['protocol']}"
            f"/seed~{wildcards['seed']}")
    if name not in by_name:
        raise ValueError(f"phase chain {name} is not in the configured phase section")
    return by_name[name]


def ranks(config: Mapping[str, Any]) -> int:
    """MPI ranks of a probe: as the config's scenes of that many beads."""
    chs = chains(config)
    if not chs:
        return 1
    return sweep.ranks(config, max(n_beads(config, c) for c in chs))


def expected_probes(config: Mapping[str, Any]) -> int:
    """Probes of one chain whose boundary lies inside the Gamma range (the start probe and the
    log-Gamma bisections; :meth:`granflow.run.chain.GammaPlan.expected_probes` is the same
    count), at most ``phase.max_probes``."""
    ph = config["phase"]
    tol = ph["tolerance"]
    r = (1 + tol / 2) / (1 - tol / 2)
    width = math.log(ph["gamma_max"] / ph["gamma_min"])
    k = max(0, math.ceil(math.log2(width / math.log(r)) - 1e-12))
    return min(ph["max_probes"], 1 + k)
