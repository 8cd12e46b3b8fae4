"""The parameter grid of a validated config: scene points, their runs, names and Scenes.

A scene point's name is ``theta~24/N~12500/gamma~0/dl~0.333``, where N is the N the config's
grid gives (Table 2's N, on the paper's 20d x 100d base): the N a user types is the N every
path, dataset and title shows. The flowing beads actually simulated on the preset's smaller
base at the same h/d are a second number, ``n_beads`` (:attr:`ScenePoint.n`; 625 for
N = 12500 on quick's 10d x 10d). A run of it (:class:`SceneRun`) is one realization: its
directory is the point's name, then ``p~<digest>`` when its inputs (the base and the bead
count among them) differ from the reference config's (the shipped reproduction), then
``seed~K``. So a directory name carries every input that shapes its result, and two configs
share a run only if those are equal. h_stop chains (:class:`HStopRun`) are named the same
way. A study's files live under :func:`study_root`.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from granflow.core import schema as core_schema
from granflow.core.errors import ConfigError
from granflow.model.material import Material, SceneError
from granflow.model.scene import (
    Bed,
    Box,
    Scene,
    Timing,
    Vibration,
    n_for_height,
    scale_paper_n,
)

#: the text of a scene name's theta and gamma: what :func:`fmt` gives for any value >= 0
#: (common.smk's wildcard constraints use it; tests check every accepted value matches)
NUMBER_RE = r"[0-9]+(?:\.[0-9]+)?(?:e[+-][0-9]+)?"


def fmt(value: float) -> str:
    """Shortest exact-looking text of a parameter value: 24 -> '24', 0.021 -> '0.021'.

    ``-0.0`` is written ``0``; tiny or huge values keep their exponent (``1e-05``).
    """
    return f"{value + 0.0:.6g}"


@dataclass(frozen=True)
class ScenePoint:
    """One (theta, N, Gamma, d/lambda) point of the grid.

    ``n_paper`` is the N the config's grid row gives (the name's ``N~``), ``n`` the flowing
    beads simulated on the row's base (``n_beads`` in the datasets; :func:`points`).
    """

    row: str
    regime: str
    theta: float
    n_paper: int
    n: int
    gamma: float
    lambda_over_d: float

    @property
    def dl(self) -> str:
        return f"{1.0 / self.lambda_over_d:.3f}"

    @property
    def wildcards(self) -> dict[str, str]:
        return {"theta": fmt(self.theta), "N": str(self.n_paper), "gamma": fmt(self.gamma),
                "dl": self.dl}

    @property
    def name(self) -> str:
        w = self.wildcards
        return f"theta~{w['theta']}/N~{w['N']}/gamma~{w['gamma']}/dl~{w['dl']}"


def box(config: Mapping[str, Any], row: str | None = None) -> Box:
    """The base of ``row``: the config's ``box``, with the row's ``boxes`` entry laid over."""
    return Box(**{**config["box"], **config.get("boxes", {}).get(row, {})})


def points(config: Mapping[str, Any]) -> list[ScenePoint]:
    """Every scene point of the rows the config selects, in grid order, without repeats."""
    rows = config["rows"]
    out: dict[str, ScenePoint] = {}
    for row in config["grid"]:
        if rows != "all" and row["id"] not in rows:
            continue
        base = box(config, row["id"])
        subset = {} if rows == "all" else rows[row["id"]]
        for n_paper in subset.get("N", row["N"]):
            for gamma in subset.get("gamma", row["gamma"]):
                p = ScenePoint(row=row["id"], regime=row["regime"],
                               theta=float(row["theta"]) + 0.0, n_paper=int(n_paper),
                               n=scale_paper_n(int(n_paper), base), gamma=float(gamma) + 0.0,
                               lambda_over_d=float(row["lambda_over_d"]))
                _refuse_collision(out, p.name, p, _identity(config, p), "grid")
    return [p for p, _ in out.values()]


def _identity(config: Mapping[str, Any], p: "ScenePoint") -> tuple:
    """What makes a scene point the scene it is (its row and paper N do not)."""
    b = box(config, p.row)
    return (p.regime, p.theta, p.n, p.gamma, p.lambda_over_d, b.lx_over_d, b.ly_over_d)


def _refuse_collision(out: dict, name: str, item: Any, identity: tuple, where: str) -> None:
    """Keep ``item`` under ``name`` once; refuse another, different item of the same name.

    Two distinct scenes with one name would share one directory: one would silently be
    dropped (or overwrite the other).
    """

    if name not in out:
        out[name] = (item, identity)
    elif out[name][1] != identity:
        first = out[name][0]
        raise ConfigError(
            f"config keys '{where}' rows {getattr(first, 'row', '?')!r} and "
            f"{getattr(item, 'row', '?')!r} give distinct scenes with the same name {name} "
            f"(so the same directory): {_describe_identity(out[name][1])} vs "
            f"{_describe_identity(identity)}; make them differ in the name "
            "(theta, N, gamma to 6 digits, d/lambda to 3), put a row on another base in its "
            "own study (key 'study'), or drop one")


def _describe_identity(identity: tuple) -> str:
    if len(identity) == 7:
        regime, theta, n, gamma, lam, lx, ly = identity
        return (f"{regime} theta={theta!r} gamma={gamma!r} lambda/d={lam!r} "
                f"base {lx!r}d x {ly!r}d ({n} beads)")
    theta, gamma, lam = identity
    return f"theta={theta!r} gamma={gamma!r} lambda/d={lam!r}"


def ranks(config: Mapping[str, Any], n: int) -> int:
    """MPI ranks of a run of ``n`` flowing beads (a scene, or the starting probe of an h_stop
    chain): one per ``parallel.beads_per_rank`` beads begun, at most ``parallel.max_ranks``."""
    par = config["parallel"]
    return max(1, min(par["max_ranks"], -(-int(n) // par["beads_per_rank"])))


def hstop_ranks(config: Mapping[str, Any]) -> int:
    """MPI ranks of every probe of an h_stop chain: those of its starting (largest) probe."""
    return ranks(config, hstop_range(config)[1])


def scene(config: Mapping[str, Any], point: ScenePoint, mpi_ranks: int = 1,
          seed: int | None = None) -> Scene:
    """The Scene of ``point`` under ``config`` (raises SceneError on a bad value), with
    ``seed`` (default: the config's first, :func:`seeds`).

    The flowing launch (``timing.launch_theta``) applies to the gravity regime and the h_stop
    probes only: a vibration-regime pile starts from rest, as its arrest at Gamma = 0 must.
    """
    timing = dict(config["timing"])
    if point.regime == "vibration":
        timing["launch_theta"] = 0.0
    return Scene(
        material=Material(**config["material"]),
        box=box(config, point.row),
        bed=Bed(lambda_over_d=point.lambda_over_d, coverage=config["bed"]["coverage"],
                coverage_reading=config["bed"].get("coverage_reading", "area")),
        theta_deg=point.theta,
        n_particles=point.n,
        vibration=Vibration(gamma=point.gamma, frequency=config["vibration"]["frequency"],
                            floor=config["vibration"]["floor"]),
        timing=Timing(**timing),
        seed=int(seeds(config)[0] if seed is None else seed),
        mpi_ranks=mpi_ranks,
        neighbor_skin_over_d=config["parallel"]["neighbor_skin_over_d"],
    )


#: a Scene field whose config key is not the section of its own name
_SCENE_FIELD_KEYS = {"neighbor_skin_over_d": "parallel.neighbor_skin_over_d"}


class SceneParams(dict):
    """A scene's parameters as plain data: every field a run needs, recorded by the part
    that makes its result only.

    Snakemake compares a rule's params by their ``repr``: this one is the repr of
    :meth:`result` -- without the fields of config keys marked ``result: false`` in the
    schema (``timing.thermo_every``, ``parallel.*``) and with numbers normalised
    (:func:`granflow.core.schema.result_part`) -- so editing such a key, or writing ``28.0``
    for ``28``, reruns no simulation. It pickles as a plain dict.
    """

    def result(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in self.items():
            path = _SCENE_FIELD_KEYS.get(key, key)
            if not core_schema.counts(path):
                continue
            sections = core_schema.schema()["properties"]
            # a field named after a config section (material, timing, ...) is read with that
            # section's schema; theta_deg, n_particles and the like are kept as they are
            out[key] = core_schema.result_part(value, core_schema.node(path)) \
                if path in sections else value
        return out

    def __repr__(self) -> str:
        return repr(self.result())

    def __reduce__(self):  # type: ignore[override]
        return (dict, (dict(self),))


def scene_params(config: Mapping[str, Any], point: ScenePoint) -> SceneParams:
    """The physical parameters of ``point`` as plain data (what a simulate rule depends on;
    :class:`SceneParams`: its result part is what the rule's record compares)."""
    data = scene(config, point).to_dict()
    data.pop("mpi_ranks")  # how a scene is run is not what it is
    return SceneParams(data)


@dataclass(frozen=True)
class HStopCase:
    """One (theta, Gamma, d/lambda) at which h_stop is searched."""

    theta: float
    gamma: float
    lambda_over_d: float
    row: str = ""

    @property
    def wildcards(self) -> dict[str, str]:
        return {"theta": fmt(self.theta), "gamma": fmt(self.gamma),
                "dl": f"{1.0 / self.lambda_over_d:.3f}"}

    @property
    def name(self) -> str:
        w = self.wildcards
        return f"theta~{w['theta']}/gamma~{w['gamma']}/dl~{w['dl']}"


def hstop_cases(config: Mapping[str, Any]) -> list[HStopCase]:
    """Every h_stop case the config selects, in grid order, without repeats."""
    hs = config["hstop"]
    rows = hs["rows"]
    out: dict[str, HStopCase] = {}
    for row in hs["grid"]:
        if rows != "all" and row["id"] not in rows:
            continue
        subset = {} if rows == "all" else rows[row["id"]]
        for theta in subset.get("theta", row["theta"]):
            for gamma in subset.get("gamma", row["gamma"]):
                c = HStopCase(theta=float(theta) + 0.0, gamma=float(gamma) + 0.0,
                              lambda_over_d=float(row["lambda_over_d"]), row=row["id"])
                _refuse_collision(out, c.name, c, (c.theta, c.gamma, c.lambda_over_d),
                                  "hstop.grid")
    return [c for c, _ in out.values()]


def hstop_range(config: Mapping[str, Any]) -> tuple[int, int]:
    """(n_min, n_max): bead counts of the smallest and the starting h/d on the base."""
    hs, base = config["hstop"], box(config)
    one_layer = int(math.floor(base.lx_over_d) * math.floor(base.ly_over_d))
    n_min = max(one_layer, n_for_height(hs["h_min_over_d"], base))
    n_max = n_for_height(hs["h_max_over_d"], base)
    if n_max <= n_min:
        raise ValueError(f"config key 'hstop.h_max_over_d' = {hs['h_max_over_d']!r} gives "
                         f"{n_max} beads, not above the smallest pile's {n_min}")
    return n_min, n_max


def check_scenes(config: Mapping[str, Any]) -> None:
    """Refuse, before any simulation starts, a scene point or an h_stop case whose Scene the
    config cannot make (a ValueError naming it, after the SceneError's key, value and
    allowed range): every scene and the starting probe of every chain."""
    for point in points(config):
        try:
            scene(config, point)
        except SceneError as err:
            raise ValueError(f"scene {point.name}: {err}") from None
    cases = hstop_cases(config)
    n_max = hstop_range(config)[1] if cases else 0
    for case in cases:
        try:
            hstop_scene(config, case, n_max)
        except SceneError as err:
            raise ValueError(f"h_stop case {case.name}: {err}") from None


#: the ``hstop`` keys each protocol's probes and plan read (granflow.run.hstop_chain)
HSTOP_SETTINGS = {
    "step_down": ("observation_time", "step_over_d", "mobile_over_d", "mobile_fraction",
                  "tolerance_over_d", "coarse_fraction", "entry_margin_over_d",
                  "max_probes"),
    "bisection": ("threshold", "window", "probe_time", "tolerance_over_d", "max_probes"),
}


def hstop_settings(config: Mapping[str, Any]) -> dict[str, Any]:
    """The ``hstop`` keys the configured protocol reads (and only those: editing another
    reruns no chain)."""
    hs = config["hstop"]
    return {k: hs[k] for k in HSTOP_SETTINGS[hs["protocol"]]}


def hstop_scene(config: Mapping[str, Any], case: HStopCase, n: int,
                mpi_ranks: int = 1, seed: int | None = None) -> Scene:
    """Scene of an h_stop probe of ``n`` beads (timing from the config; the time limit is
    ``hstop.probe_time``, or for ``protocol: step_down`` ``observation_time`` plus one segment,
    with no steeper launch)."""
    timing, hs = dict(config["timing"]), config["hstop"]
    timing["max_time"] = hs["probe_time"]
    if hs.get("protocol") == "step_down":  # entered at theta itself, flowing after T_obs
        timing["launch_theta"] = 0.0
        # as granflow.run.hstop_chain.ChainSpec.probe sets it for every probe
        timing["max_time"] = hs["observation_time"] + timing["segment_time"]
    point = ScenePoint(row="hstop", regime="hstop", theta=case.theta, n_paper=0, n=n,
                       gamma=case.gamma, lambda_over_d=case.lambda_over_d)
    return scene({**config, "timing": timing}, point, mpi_ranks, seed)


def hstop_scene_params(config: Mapping[str, Any], case: HStopCase) -> SceneParams:
    """The physical parameters of the probes of ``case`` as plain data, as those of its
    starting probe (each probe sets its own N; how many ranks run it is not what it is)."""
    data = hstop_scene(config, case, hstop_range(config)[1]).to_dict()
    data.pop("mpi_ranks")
    return SceneParams(data)


#: the config keys that shape one scene's run and its reduction (besides its grid row)
SCENE_CONFIG_KEYS = ("fidelity", "seed", "material", "bed", "vibration", "box", "timing",
                     "steady", "profiles", "parallel", "limits")


def scene_config_subset(config: Mapping[str, Any], scene_name: str) -> dict[str, Any]:
    """The part of a resolved config that made scene ``scene_name``.

    :data:`SCENE_CONFIG_KEYS`, the scene's grid row (``grid_row``) and its base
    (``boxes[row]`` when the row has its own). Empty when the scene is not in the config.
    """
    by_name = {p.name: p for p in points(config)}
    if scene_name not in by_name:
        return {}
    row = by_name[scene_name].row
    out = {k: config[k] for k in SCENE_CONFIG_KEYS if k in config}
    out["grid_row"] = next((r for r in config.get("grid", []) if r.get("id") == row), {})
    if row in config.get("boxes", {}):
        out["boxes"] = {row: config["boxes"][row]}
    return out


# ---- realizations, run names and the study's directories -------------------------------------

def seeds(config: Mapping[str, Any]) -> list[int]:
    """The config's realizations: ``seeds``, else the one-element list ``[seed]``."""
    chosen = config.get("seeds")
    if chosen is None:
        chosen = [config.get("seed", 1)]
    return [int(k) for k in chosen]


def named_seeds(user_config: Mapping[str, Any]) -> Any:
    """The realizations a user's own config names (before a preset is laid under it):
    ``seeds``, else ``[seed]``, else None (the preset's, or the schema's default)."""
    if "seeds" in user_config:  # as written: the schema checks the values
        return user_config["seeds"]
    if "seed" in user_config:
        return [user_config["seed"]]
    return None


def for_seed(config: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """``config`` with the one realization ``seed`` (what a run of that seed is made of)."""
    return {**config, "seed": int(seed), "seeds": [int(seed)]}


#: the study whose files are ``results/`` and ``logs/`` themselves
REPRODUCTION = "reproduction"


def study_root(config: Mapping[str, Any]) -> tuple[str, str]:
    """(results, logs) directories of the config's ``study``: ``results``/``logs`` for the
    reproduction, ``results/study~NAME``/``logs/study~NAME`` for any other study."""
    study = str(config.get("study") or REPRODUCTION)
    if study == REPRODUCTION:
        return "results", "logs"
    return f"results/study~{study}", f"logs/study~{study}"


class Digest(dict):
    """A dict whose ``repr`` is its short digest: a rule parameter that Snakemake records and
    compares in full (any change reruns) but prints as a few characters in a job's reason."""

    def __init__(self, data: Mapping[str, Any] = (), **more: Any) -> None:
        super().__init__(data, **more)
        #: what the digest is of: a SceneParams' result part (cosmetic keys rerun nothing)
        self._of = data.result() if isinstance(data, SceneParams) else None

    def __repr__(self) -> str:
        return f"<{digest(dict(self) if self._of is None else self._of)}>"

    def __reduce__(self):  # type: ignore[override]
        return (dict, (dict(self),))


def digest(data: Any) -> str:
    """The first 8 hex digits of the SHA-256 of ``data`` as sorted JSON."""
    text = json.dumps(data, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def scene_inputs(config: Mapping[str, Any], point: ScenePoint) -> dict[str, Any]:
    """What shapes a scene run's result besides its seed: the Scene's physical and numerical
    parameters, the steady-state test and the depth bins."""
    data = scene_params(config, point).result()
    data.pop("seed", None)
    return {"scene": data,
            "steady": core_schema.result_part(config["steady"], core_schema.node("steady")),
            "profiles": core_schema.result_part(config["profiles"],
                                                core_schema.node("profiles"))}


def hstop_inputs(config: Mapping[str, Any], case: HStopCase) -> dict[str, Any]:
    """What shapes an h_stop chain's result besides its seed: its probes' Scene parameters
    and the search's settings (not the grid and row selection that chose the case)."""
    data = hstop_scene_params(config, case).result()
    data.pop("seed", None)
    search = {k: v for k, v in config["hstop"].items() if k not in ("grid", "rows")}
    return {"scene": data, "hstop": core_schema.result_part(search, core_schema.node("hstop"))}


def _tag(inputs: Callable[[Mapping[str, Any]], dict[str, Any]],
         reference: Mapping[str, Any] | None, config: Mapping[str, Any]) -> str:
    """'' when ``inputs`` gives the same under ``reference`` as under ``config``, else
    ``p~<digest>`` of the config's."""
    mine = inputs(config)
    if reference is not None:
        try:
            if inputs(reference) == mine:
                return ""
        except Exception:  # the point is not a valid scene of the reference config
            pass
    return f"p~{digest(mine)}"


def run_name(base: str, tag: str, seed: int) -> str:
    """A run's directory under its kind's root: ``<base>[/<tag>]/seed~<seed>``."""
    return "/".join([base, *([tag] if tag else []), f"seed~{seed}"])


@dataclass(frozen=True)
class SceneRun:
    """One realization of a scene point: its seed and the tag of inputs unlike the
    reference's."""

    point: ScenePoint
    seed: int
    tag: str = ""

    @property
    def name(self) -> str:
        return run_name(self.point.name, self.tag, self.seed)


@dataclass(frozen=True)
class HStopRun:
    """One realization of an h_stop case (named like :class:`SceneRun`)."""

    case: HStopCase
    seed: int
    tag: str = ""

    @property
    def name(self) -> str:
        return run_name(self.case.name, self.tag, self.seed)


def scene_runs(config: Mapping[str, Any],
               reference: Mapping[str, Any] | None = None) -> list[SceneRun]:
    """Every point of the grid once per seed; tagged where its inputs differ from those the
    ``reference`` config gives the same point (every run tagged without a reference)."""
    out = []
    for p in points(config):
        tag = _tag(lambda c, p=p: scene_inputs(c, p), reference, config)
        out += [SceneRun(p, k, tag) for k in seeds(config)]
    return out


def hstop_runs(config: Mapping[str, Any],
               reference: Mapping[str, Any] | None = None) -> list[HStopRun]:
    """Every h_stop case once per seed, tagged as :func:`scene_runs` tags scenes."""
    out = []
    for c in hstop_cases(config):
        tag = _tag(lambda cfg, c=c: hstop_inputs(cfg, c), reference, config)
        out += [HStopRun(c, k, tag) for k in seeds(config)]
    return out
