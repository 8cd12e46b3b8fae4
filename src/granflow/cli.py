"""The ``granflow`` command line: inspect scenes and reduce dumps outside the workflow.

Every command checks each file it reads (a regular file it may read, never a named pipe, a
device or a directory) and each file it writes (writable) with
:mod:`granflow.core.files` before it opens the first: a refusal writes nothing.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import xarray as xr
import yaml

from granflow import __version__
from granflow.analysis import headline as headline_table
from granflow.core import files, provenance, schema
from granflow.core.errors import ConfigError
from granflow.engine import liggghts_input, verify
from granflow.model import config as gconfig
from granflow.model import cost, sweep
from granflow.present import manual, pages, report, snapshots, vibration_page
from granflow.present.figures import particles, readings
from granflow.reduce import profiles
from granflow.studies import hstop_protocol


def _cmd_scene(args: argparse.Namespace) -> int:
    cfg = gconfig.load(args.config)
    points = {p.name: p for p in sweep.points(cfg)}
    if args.list or not args.scene:
        print("\n".join(points))
        return 0
    if args.scene not in points:
        print(f"granflow scene: no scene {args.scene!r} in {args.config}; run with --list",
              file=sys.stderr)
        return 2
    point = points[args.scene]
    scene = sweep.scene(cfg, point, mpi_ranks=1)
    out = Path(args.output or Path("scene") / point.name)
    files.require_writable(out, "-o", directory=True)
    files.require_all_writable(out / name for name in
                               (*liggghts_input.scene_files(scene), "seg0001.in"))
    info = liggghts_input.write_scene_files(scene, out, point.name)
    seg = liggghts_input.segment_input(
        scene, segment=1, restart_in="settled.restart", restart_out="seg0001.restart",
        atom_dump="seg0001.dump", contact_dump="seg0001.contacts",
        segment_steps=scene.steps(scene.timing.segment_time), scene_name=point.name)
    (out / "seg0001.in").write_text(seg)
    print(f"wrote {out}/settle.in, seg0001.in, initial.data, scene.json: {info['n_bed']} bed "
          f"spheres (coverage {info['bed_coverage']:.3f}), {scene.n_particles} beads, "
          f"dt = {scene.dt:.4g} s; run: cd {out} && liggghts -in settle.in && "
          f"liggghts -in seg0001.in")
    return 0


def _same_file(a: str | Path, b: str | Path) -> bool:
    try:
        return Path(a).resolve() == Path(b).resolve() or os.path.samefile(a, b)
    except OSError:
        return False


def _cmd_reduce(args: argparse.Namespace) -> int:
    out = Path(args.output)
    for path in [*args.dumps, *(args.contacts or [])]:
        if _same_file(path, out):
            raise ValueError(f"-o {out} is also an input: the output must be a new file")
        files.require_readable(path)
    files.require_writable(out, "-o", make_parents=False)
    z0 = args.z0 if args.z0 is not None else 0.0
    # every input read and checked before the output is opened
    found = verify.check_reduce_inputs(args.dumps, args.contacts or [], z0=z0,
                                       width=args.width, bed_type=args.bed_type)
    d = found["d"]
    width = args.width if args.width is not None else d / 2
    if args.contacts and args.bed_diameter is None and args.n_bed > 0:
        raise ValueError(f"--n-bed {args.n_bed} counts bed atoms in the contacts of "
                         f"{args.contacts[0]}: give their diameter with --bed-diameter")
    ds = profiles.depth_profiles(args.dumps, args.contacts or None, z0=z0, bin_width=width,
                                 density=args.density, dt=args.dt, d=d,
                                 bed_type=args.bed_type, n_bed=args.n_bed,
                                 bed_diameter=args.bed_diameter)
    ds.attrs.update(granflow_version=__version__, source_dumps=" ".join(args.dumps))
    provenance.write_dataset(ds, args.output)
    print(f"wrote {args.output}: {ds.sizes['z']} bins of {width:.4g} m from z0 = {z0:.4g} m, "
          f"{ds.attrs.get('n_samples')} snapshots, bead diameter {d:.4g} m")
    return 0


def _parse_override(text: str) -> dict:
    """``a.b=v`` -> {"a": {"b": v}}, the value read as YAML (numbers, lists, booleans)."""

    key, sep, value = text.partition("=")
    if not sep or not key:
        raise ConfigError(f"--config-override {text!r}: expected key=value, e.g. "
                                  "timing.dt=5.0e-5")
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError as err:
        problem = getattr(err, "problem", None) or " ".join(str(err).split())
        raise ConfigError(f"--config-override {text!r}: the value of config key "
                                  f"'{key}' is not valid YAML ({problem}); e.g. "
                                  "timing={dt: 1.0e-4} or timing.dt=1.0e-4") from None
    out: dict = {}
    node = out
    parts = key.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
    node[parts[-1]] = parsed
    return out


def parse_overrides(texts: Sequence[str] | None, base: Mapping | None = None) -> dict:
    """``--config-override`` texts (``a.b=v`` each, :func:`_parse_override`) merged in order
    over ``base``: the overrides mapping of :func:`granflow.model.config.load`."""
    overrides: dict = dict(base or {})
    for text in texts or []:
        overrides = gconfig.deep_merge(overrides, _parse_override(text))
    return overrides


def _cmd_estimate(args: argparse.Namespace) -> int:
    overrides = parse_overrides(args.config_override)
    cfg = gconfig.load(args.config, overrides=overrides)
    throughput = args.throughput or cost.THROUGHPUT_1RANK
    estimates = [cost.estimate(cfg, bound, throughput) for bound in cost.BOUNDS]
    estimates.append(cost.expected(estimates[1], estimates[0]))
    print(cost.format_estimate(cfg, estimates, cores=args.cores))
    if cfg.get("phase", {}).get("protocols", {}).get("rest") or \
            cfg.get("phase", {}).get("protocols", {}).get("flow"):
        print(cost.format_phase_estimate(
            cfg, [cost.phase_estimate(cfg, b, throughput) for b in cost.BOUNDS], args.cores))
    if args.per_job:
        print(cost.format_per_job(estimates[0]))
    print("These are the config's scene runs and h_stop chains. The price of the jobs of one "
          "target, fits, figures and reports included: `snakemake -n TARGET` prints it.")
    return 0


def _scene_arg(args: argparse.Namespace) -> str:
    if args.scene:
        return args.scene.strip("/")
    found = snapshots.scenes_with_runs(args.results)
    if not found:
        raise ValueError(f"no finished scene under {args.results}/scenes; give SCENE")
    return found[0]


def _cmd_fig02(args: argparse.Namespace) -> int:
    scene = _scene_arg(args)
    files.require_all_writable((Path(args.output).with_suffix(f".{ext}") for ext in
                                FIG02_FORMATS), "-o")
    snap = snapshots.last_snapshot(snapshots.run_dir(args.results, scene))
    out = particles.fig02(snap, args.output, title=scene, formats=FIG02_FORMATS)
    print(f"wrote {', '.join(map(str, out))}: scene {scene}, timestep {snap.timestep}, "
          f"{snap.n} spheres")
    return 0


#: the files ``granflow fig02`` writes (beside each other, the -o name with these suffixes)
FIG02_FORMATS = ("png", "pdf")


def _cmd_vtk(args: argparse.Namespace) -> int:
    scene = _scene_arg(args)
    out_dir = Path(args.output or Path(args.results) / "scenes" / scene / "vtk")
    files.require_writable(out_dir, "-o", directory=True)
    if files.file_kind(out_dir) == "a directory":  # the snapshots it may write again
        files.require_all_writable(sorted(out_dir.glob("snap_*.vtk")), "-o")
    written = snapshots.vtk_series(snapshots.run_dir(args.results, scene), out_dir,
                                   every=args.every, last_only=not args.all)
    print(f"wrote {len(written)} legacy VTK file(s) in {out_dir} (last {written[-1].name}); "
          "ParaView: Glyph filter, Sphere, scale by radius x 2")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    scene = _scene_arg(args)
    nc = Path(args.results) / "scenes" / scene / "profiles.nc"
    if files.file_kind(nc) == "missing":
        raise ValueError(f"{nc}: no such file (the scene is not reduced yet)")
    files.require_readable(nc)
    png = Path(args.output or nc.with_suffix(".png"))
    files.require_writable(png, "-o")
    _readable_netcdf(nc)
    out = snapshots.plot_profiles(nc, png)
    print(f"wrote {out[0]}: phi, v_x, T, sigma against z/d of {scene}")
    return 0


def _readable_netcdf(path: Path) -> None:
    """Raise ValueError naming ``path`` unless it opens as a netCDF file."""
    try:
        with xr.open_dataset(path):
            pass
    except Exception as err:  # noqa: BLE001 - whatever the backend says, name the file
        why = " ".join(str(err).split())[:160] or type(err).__name__
        raise ValueError(f"{path}: not a readable netCDF file ({why}); reduce its scene "
                         "again (delete it and run snakemake)") from None


def _default_seeds() -> list[int] | None:
    """The shipped reproduction's realizations: its config/config.yaml resolved with its
    preset (None outside a checkout)."""
    path = _ROOT / "config" / "config.yaml"
    return sweep.seeds(gconfig.load(path)) if path.is_file() else None


def _cmd_headline(args: argparse.Namespace) -> int:
    if args.readme:  # the README is read, checked and writable before any figure is written
        _headline_parts(args.readme)
        files.require_writable(args.readme, "--readme")
    commit, command = report.made_by(args.results, _default_seeds())
    if commit == "unknown":
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True).stdout.strip() or "unknown"
    text = report.headline(args.results, args.out, commit=commit, fidelity=args.fidelity,
                           command=command, ladder_csv=args.ladder, rung=args.ladder_rung,
                           keep_fits=True)
    print(text)
    if args.readme:
        set_headline(args.readme, text)
        print(f"updated the headline of {args.readme}")
    return 0


#: the project root of a source checkout (where ``workflow/rules`` lives)
_ROOT = Path(__file__).resolve().parents[2]


#: the figure ``granflow vibration figure`` draws into --out (a PNG of this name)
VIBRATION_FIGURE = "vibration-profiles"


def _vibration_outputs(args: argparse.Namespace) -> None:
    """Raise ValueError naming the first file ``granflow vibration store`` or ``figure``
    may not write (every one checked before the first is written)."""
    if args.action == "store":
        files.require_writable(args.data, "DATA", directory=True)
        files.require_all_writable(Path(args.data) / name for name in (
            vibration_page.FITS_CSV, vibration_page.PROFILES_NC, vibration_page.PROVENANCE))
    elif args.action == "figure":
        files.require_writable(args.out, "--out", directory=True)
        files.require_writable(Path(args.out) / f"{VIBRATION_FIGURE}.png", "--out")


def _vibration_inputs(args: argparse.Namespace) -> list[Path]:
    """The files ``granflow vibration ACTION`` reads (checked before it opens any)."""
    data = Path(args.data)
    if args.action == "store":
        return [Path(study) / rel for study in (args.moving, args.still)
                for rel in ("fits/fits.nc", "sweep/sweep.nc")]
    if args.action == "figure":
        return [data / vibration_page.PROFILES_NC]
    return [data / name for name in (vibration_page.FITS_CSV, vibration_page.PROVENANCE,
                                     vibration_page.PROFILES_NC)]


def _cmd_vibration(args: argparse.Namespace) -> int:
    _vibration_outputs(args)  # every output, then every input: both before any is touched
    for path in _vibration_inputs(args):
        files.require_readable(path)
    if args.action == "store":
        studies = {"moving": args.moving, "still": args.still}
        configs = {r: str(Path(args.data) / f"study-{r}.yaml") for r in studies}
        for path in vibration_page.store(studies, args.data, configs):
            print(f"wrote {path}")
        return 0
    if args.action == "figure":
        with xr.open_dataset(Path(args.data) / vibration_page.PROFILES_NC) as ds:
            print(f"wrote {readings.readings_figure(ds.load(), args.out, VIBRATION_FIGURE)}")
        return 0
    sys.stdout.write(vibration_page.page(args.data))
    return 0


def _cmd_manual(args: argparse.Namespace) -> int:
    if args.page == "config":
        text = manual.config_reference()
    elif args.page == "layout":
        text = manual.layout_map(args.root)
    else:
        for rel in manual.DATASETS.values():  # a named pipe there would block the reader
            if files.file_kind(Path(args.results) / rel) != "missing":
                files.require_readable(Path(args.results) / rel)
        found = manual.open_datasets(args.results)
        if not found:
            print(f"granflow manual datasets: none of {sorted(manual.DATASETS.values())} "
                  f"under {args.results}", file=sys.stderr)
            return 2
        text = manual.dataset_reference(found)
    sys.stdout.write(text)
    return 0


def _cmd_hstop_tables(args: argparse.Namespace) -> int:
    probes = Path(args.rows).with_name("probes.jsonl")
    sys.stdout.write(hstop_protocol.tables(
        hstop_protocol.read_rows(args.rows),
        probes=hstop_protocol.read_probes(probes) if probes.is_file() else ()))
    if args.hstop:
        with xr.open_dataset(files.require_readable(Path(args.hstop))) as ds:
            sys.stdout.write(f"\n### Eq. 1 at Γ = 0, bed by bed ({Path(args.hstop).name})\n\n"
                             + hstop_protocol.eq1_table(ds.load()))
    if args.laws:
        before, after = (headline_table.read_table(p, headline_table.FITS_COLUMNS, "--laws")
                         for p in args.laws)
        sys.stdout.write("\n### The laws on h_stop, earlier protocol against this one\n\n"
                         + hstop_protocol.law_change_table(
                             before, after, Path(args.laws[0]).stem,
                             f"step-down ({Path(args.laws[1]).parent.name})"))
    return 0


HEADLINE_BEGIN, HEADLINE_END = "<!-- headline:begin -->", "<!-- headline:end -->"


def _headline_parts(readme: str | Path) -> tuple[str, str]:
    """What stands before the begin marker and after the end marker of ``readme``; raise
    ValueError naming it when it is no readable file or its markers are missing."""
    readme = files.require_readable(readme, "--readme")
    body = readme.read_text()
    if HEADLINE_BEGIN not in body or HEADLINE_END not in body:
        raise ValueError(f"{readme}: no {HEADLINE_BEGIN} ... {HEADLINE_END} markers")
    begin, end = body.index(HEADLINE_BEGIN), body.find(HEADLINE_END, body.index(HEADLINE_BEGIN))
    if end < 0:
        raise ValueError(f"{readme}: {HEADLINE_END} stands before {HEADLINE_BEGIN}; put the "
                         "begin marker first")
    return body[:begin], body[end + len(HEADLINE_END):]


def set_headline(readme: str | Path, text: str) -> None:
    """Replace what stands between the headline markers of ``readme`` with ``text``."""
    before, after = _headline_parts(readme)
    files.require_writable(readme, "--readme")
    Path(readme).write_text(f"{before}{HEADLINE_BEGIN}\n{text.strip()}\n{HEADLINE_END}{after}")


def _number(low: float | None = None, *, strict: bool = True,
            integer: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number (an integer), above ``low`` when given."""
    what = "an integer" if integer else "a finite number"
    if low is not None:
        what += f" {'>' if strict else '>='} {low:g}"

    def parse(text: str) -> float:
        try:
            value = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: must be {what}") from None
        if not math.isfinite(value) or (low is not None and (
                value <= low if strict else value < low)):
            raise argparse.ArgumentTypeError(f"{text!r}: must be {what}")
        return value

    parse.__name__ = what  # argparse names the type in its messages
    return parse


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line, pointing at ``-h``."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: {message} (see {self.prog} -h)\n")


def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="granflow", description=__doc__)
    ap.add_argument("--version", action="version", version=f"granflow {__version__}")
    ap.add_argument("--debug", action="store_true",
                    help="show the Python traceback of an error")
    sub = ap.add_subparsers(dest="command", required=True)

    _add_run_commands(sub)
    _add_page_commands(sub)
    _add_scene_views(sub)
    pages.add_parser(sub)
    return ap


def _add_run_commands(sub: Any) -> None:
    """scene, reduce and estimate: one scene's input, any dumps' profiles, a config's cost."""
    sc = sub.add_parser("scene", help="write the LIGGGHTS input and bed of one scene")
    sc.add_argument("config", help="config file, e.g. config/config.yaml")
    sc.add_argument("scene", nargs="?", help="scene name, e.g. theta~24/N~12500/gamma~0/dl~0.333")
    sc.add_argument("-o", "--output", help="directory (default scene/<name>)")
    sc.add_argument("--list", action="store_true", help="list the scenes of the config")
    sc.set_defaults(func=_cmd_scene)

    rd = sub.add_parser("reduce", help="depth profiles of any LIGGGHTS dumps")
    rd.add_argument("dumps", nargs="+", help="dump custom files (type x y z vx vy vz radius)")
    rd.add_argument("-o", "--output", required=True, help="profiles.nc to write")
    rd.add_argument("--contacts", nargs="*", help="dump local files of pair/gran/local")
    rd.add_argument("--z0", type=_number(), help="bed top (m), z is measured from it "
                                                 "(default 0)")
    rd.add_argument("--width", type=_number(0), help="bin width (m), default d/2")
    rd.add_argument("--bed-type", type=_number(1, strict=False, integer=True),
                    help="atom type of the bed, excluded")
    rd.add_argument("--n-bed", type=_number(0, strict=False, integer=True), default=0,
                    help="contact ids <= this are bed atoms")
    rd.add_argument("--bed-diameter", type=_number(0), help="bed sphere diameter (m)")
    rd.add_argument("--density", type=_number(0), default=schema.default("material", "density"),
                    help="kg/m^3 (default: the config's material.density default, %(default)g)")
    rd.add_argument("--dt", type=_number(0), default=1.0,
                    help="time step (s) for the time axis")
    rd.set_defaults(func=_cmd_reduce)

    es = sub.add_parser("estimate", help="predicted core-hours per rule of a config")
    es.add_argument("config", help="config file, e.g. config/config.yaml")
    es.add_argument("--config-override", action="append", metavar="KEY=VALUE",
                    help="override one key, e.g. fidelity=smoke or timing.dt=5.0e-5 "
                         "(repeatable)")
    es.add_argument("--throughput", type=_number(0),
                    help="flowing particle-steps per second on one rank "
                         "(default: granflow.model.cost.THROUGHPUT_1RANK)")
    es.add_argument("--cores", type=_number(1, strict=False, integer=True), default=2,
                    help="cores for the wall-time line")
    es.add_argument("--per-job", action="store_true",
                    help="also list every scene and h_stop probe (upper bound)")
    es.set_defaults(func=_cmd_estimate)


def _add_page_commands(sub: Any) -> None:
    """headline, vibration, manual and hstop-tables: pages printed from stored data."""
    hl = sub.add_parser("headline", help="README thumbnails and fit table from a finished run")
    hl.add_argument("--results", default="results")
    hl.add_argument("--out", default=str(report.HEADLINE_DIR),
                    help="directory of headline.md, ablation-table.md and the thumbnails "
                         "(default %(default)s)")
    hl.add_argument("--fidelity", default="quick", help="the preset that made the results")
    hl.add_argument("--readme", help="also replace the headline between the markers of this "
                                     "file (README.md)")
    hl.add_argument("--ladder", help="a ladder.csv: add quick's measured bias against "
                                     "--ladder-rung beside each law")
    hl.add_argument("--ladder-rung", default="quick-base20x20",
                    help="the rung the bias is measured against (default %(default)s)")
    hl.set_defaults(func=_cmd_headline)

    vb = sub.add_parser("vibration", help="the vibration regime under both readings of the "
                                          "base (docs/explanation/vibration.md)")
    vb.add_argument("action", choices=["page", "store", "figure"],
                    help="page: print the page's tables from the stored data; store: write "
                         "the stored data from the two studies; figure: draw the profiles "
                         "of both readings (--out)")
    vb.add_argument("data", nargs="?", default="reference/vibration",
                    help="the stored data directory (default %(default)s)")
    vb.add_argument("--moving", default="results/study~vib-moving",
                    help="store: the floor-moving study's results (default %(default)s)")
    vb.add_argument("--still", default="results/study~vib-still",
                    help="store: the floor-still study's results (default %(default)s)")
    vb.add_argument("--out", default="docs/explanation",
                    help="figure: where vibration-profiles.png goes (default %(default)s)")
    vb.set_defaults(func=_cmd_vibration)

    mn = sub.add_parser("manual", help="print a generated reference page (docs/reference/)")
    mn.add_argument("page", choices=["config", "datasets", "layout"],
                    help="config: every config key, from the schema; datasets: the variables "
                         "of the datasets under --results; layout: the modules and rule files")
    mn.add_argument("--results", default="results", help="results tree (datasets)")
    mn.add_argument("--root", default=str(_ROOT), help="project root (layout)")
    mn.set_defaults(func=_cmd_manual)

    ht = sub.add_parser("hstop-tables", help="the h_stop protocol's tables "
                        "(docs/explanation/hstop.md) from its chain rows")
    ht.add_argument("rows", nargs="?", default=str(_ROOT / "reference" / "hstop" /
                                                   "rows.jsonl"),
                    help="JSON lines of benchmarks/hstop_protocol.py (default %(default)s)")
    ht.add_argument("--hstop", help="an hstop.nc of several beds: Eq. 1 at Gamma = 0 per bed "
                                    "on both heights")
    ht.add_argument("--laws", nargs=2, metavar=("BEFORE", "AFTER"),
                    help="two fits.csv (the earlier protocol's, this one's): each law on h_stop "
                         "before and after, in units of the realization spread")
    ht.set_defaults(func=_cmd_hstop_tables)



def _add_scene_views(sub: Any) -> None:
    """fig02, vtk and plot: looks at one finished scene."""
    for name, help_text in (("fig02", "Fig. 2: 3D and bottom view of a scene's last kept "
                                      "snapshot (results/figures/fig02.png)"),
                            ("vtk", "legacy VTK point data of a scene's kept snapshot(s) "
                                    "for ParaView/OVITO"),
                            ("plot", "phi, v, T, sigma against z/d of a scene's profiles.nc")):
        sp = sub.add_parser(name, help=help_text)
        sp.add_argument("scene", nargs="?", help="scene name, e.g. theta~20/N~62500/gamma~4.26/"
                                                 "dl~0.333 (default: the first finished one, "
                                                 "vibrated first)")
        sp.add_argument("--results", default="results", help="results directory")
        sp.set_defaults(func={"fig02": _cmd_fig02, "vtk": _cmd_vtk, "plot": _cmd_plot}[name])
        if name == "fig02":
            sp.add_argument("-o", "--output", default="results/figures/fig02.png",
                            help="PNG to write (a PDF beside it)")
        elif name == "vtk":
            sp.add_argument("-o", "--output", help="directory (default "
                                                   "results/scenes/SCENE/vtk)")
            sp.add_argument("--all", action="store_true",
                            help="every kept snapshot, not only the last")
            sp.add_argument("--every", type=_number(1, strict=False, integer=True), default=1,
                            help="with --all: every n-th snapshot")
        else:
            sp.add_argument("-o", "--output", help="PNG to write (default "
                                                   "results/scenes/SCENE/profiles.png)")



def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; an error is one line naming the file or key (``--debug``: traceback)."""
    args = parser().parse_args(argv)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"granflow {args.command}: interrupted (Ctrl-C)", file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - no traceback for the user without --debug
        if args.debug:
            raise
        known = (ValueError, OSError, RuntimeError, KeyError)
        lines = [line.strip() for line in str(err).splitlines() if line.strip()]
        text = " ".join(lines[:1]) + "".join(f"; {line}" for line in lines[1:]) \
            if lines else type(err).__name__
        text = text.replace(":; ", ": ")
        hint = "" if isinstance(err, known) else \
            f" ({type(err).__name__}; run with --debug for the traceback)"
        print(f"granflow {args.command}: {text}{hint}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
