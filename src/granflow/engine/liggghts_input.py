"""LIGGGHTS input files for a Scene, rendered from the templates in ``granflow/templates``.

A run has two kinds of stages:

* ``settle.in``: read the bed and the loose pack from a data file, settle with gravity normal
  to the bed, tilt gravity linearly to theta, write a restart;
* ``segment.in``: continue from a restart for a whole number of vibration periods with the
  bed wiggling along y (only when Gamma > 0), dump the atom ids and the columns the reducers
  need, write a restart. A probe of the h_stop bisection first deletes the beads above a cut height.

Model only what a scene requires: the rolling-friction model appears only when mu_r > 0 and
the vibration fix only when Gamma > 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from string import Template

import numpy as np

from granflow import __version__
from granflow.core import files
from granflow.engine import dump
from granflow.model import floor
from granflow.model.bed import InitialPack, RoughBed, loose_lattice, rough_bed
from granflow.model.scene import BED_TYPE, FLOW_TYPE, G, Scene


def _template(name: str) -> Template:
    text = resources.files("granflow").joinpath("templates", name).read_text()
    return Template(text)


@dataclass(frozen=True)
class InitialState:
    """Bed and loose pack of one scene, as written to the data file."""

    bed: RoughBed
    pack: InitialPack


def initial_state(scene: Scene) -> InitialState:
    """The rough bed and the loose pack of ``scene`` (deterministic in ``scene.seed``)."""
    bed = rough_bed(scene.lx, scene.ly, scene.bed_diameter, scene.bed.coverage,
                    seed=scene.seed, reading=scene.bed.coverage_reading)
    pack = loose_lattice(scene.n_particles, scene.lx, scene.ly, scene.d,
                         z_start=scene.bed_top + 0.1 * scene.d, seed=scene.seed)
    return InitialState(bed=bed, pack=pack)


def data_file_text(scene: Scene, state: InitialState) -> str:
    """LAMMPS data file (atom_style granular): bed atoms get ids 1..n_bed, type 2."""
    bed, pack = state.bed, state.pack
    n_bed = bed.n
    zhi = pack.top + 2 * scene.d
    header = (
        f"granflow {__version__}: rough bed ({n_bed} spheres, coverage {bed.coverage:.4f}) "
        f"and {scene.n_particles} beads\n\n"
        f"{n_bed + scene.n_particles} atoms\n2 atom types\n\n"
        f"0.0 {scene.lx:.10g} xlo xhi\n0.0 {scene.ly:.10g} ylo yhi\n"
        f"{-scene.d:.10g} {zhi:.10g} zlo zhi\n\nAtoms\n\n"
    )
    rho = scene.material.density
    ids = np.arange(1, n_bed + scene.n_particles + 1)
    types = np.r_[np.full(n_bed, BED_TYPE), np.full(scene.n_particles, FLOW_TYPE)]
    diam = np.r_[np.full(n_bed, bed.diameter), np.full(scene.n_particles, scene.d)]
    xyz = np.c_[np.r_[bed.x, pack.x], np.r_[bed.y, pack.y], np.r_[bed.z, pack.z]]
    rows = np.c_[ids, types, diam, np.full(ids.size, rho), xyz]
    lines = "\n".join(
        f"{int(r[0])} {int(r[1])} {r[2]:.10g} {r[3]:.10g} {r[4]:.10g} {r[5]:.10g} {r[6]:.10g}"
        for r in rows)
    return header + lines + "\n"


def _contact_model(scene: Scene) -> str:
    m = scene.material
    rolling = m.rolling_friction > 0
    # torsionTorque (material.torsion_torque) is LIGGGHTS' default 'off' unless asked for:
    # the paper's Appendix A describes the rolling torque only (README, contact model).
    rolling_model = " rolling_friction cdt" if rolling else ""
    rolling_keywords = " torsionTorque on" if rolling and m.torsion_torque else ""
    rolling_property = (
        f"fix             m5 all property/global coefficientRollingFriction peratomtypepair 2 "
        f"{m.rolling_friction:g} {m.rolling_friction:g} {m.rolling_friction:g} "
        f"{m.rolling_friction:g}" if rolling else "# no rolling friction: mu_r = 0")
    return _template("contact_model.in").substitute(
        skin=f"{scene.neighbor_skin_over_d * scene.d:.6g}",
        E=f"{m.youngs_modulus:.8g}", nu=f"{m.poisson_ratio:g}", e=f"{m.restitution:g}",
        mu_pp=f"{m.friction_pp:g}", mu_pw=f"{m.friction_pw:g}",
        rolling_property=rolling_property, rolling_model=rolling_model,
        rolling_keywords=rolling_keywords,
        bed_type=BED_TYPE, floor_wall=floor.wall_lines(uses_floor_mesh(scene),
                                    f"model hertz tangential history{rolling_model}",
                                    rolling_keywords),
        dt=f"{scene.dt:.12g}", thermo_every=scene.timing.thermo_every,
    )


def uses_floor_mesh(scene: Scene) -> bool:
    """True when the scene's floor is the moving mesh plane (see :mod:`granflow.model.floor`)."""
    return floor.uses_mesh(scene.vibration.floor, scene.vibration.active)


def processors(scene: Scene) -> str:
    """Processor grid "px py 1": split along x and y, never along z for a pile on a bed.

    Of the factor pairs px * py = ranks, the one whose cells are closest to square (ties: more
    cuts along x, the flow direction) keeps the ghost layers of each rank thinnest.
    """
    n = scene.mpi_ranks
    pairs = [(px, n // px) for px in range(1, n + 1) if n % px == 0]
    px, py = min(pairs, key=lambda p: (abs(scene.lx / p[0] - scene.ly / p[1]), -p[0]))
    return f"{px} {py} 1"


def _tilt_block(scene: Scene) -> str:
    """Ramp gravity from 0 to theta, through a hold at ``timing.launch_theta`` if steeper.

    A pile settled at rest and tilted to an angle below its starting angle may never start
    to flow; the launch makes it flow at a steeper angle first, so that the scene (an h_stop
    probe above all) starts from a flowing state, as the paper's definition of h_stop needs.
    """
    g = f"{G:g}"
    ramp, hold = _template("ramp.in"), _template("hold.in")
    tilt = scene.steps(scene.timing.tilt_time)
    theta, launch = scene.theta_deg, scene.timing.launch_theta
    if launch <= theta:
        return ramp.substitute(k=1, start="0.0", end=f"{theta:.10g}", steps=tilt,
                               steps_or_one=max(tilt, 1), g=g)
    rad = math.radians(launch)
    return "\n".join([
        ramp.substitute(k=1, start="0.0", end=f"{launch:.10g}", steps=tilt,
                        steps_or_one=max(tilt, 1), g=g),
        hold.substitute(theta=f"{launch:.10g}", steps=scene.steps(scene.timing.launch_time),
                        g=g, gx=f"{math.sin(rad):.12g}", gz=f"{-math.cos(rad):.12g}"),
        ramp.substitute(k=2, start=f"{launch:.10g}", end=f"{theta:.10g}", steps=tilt,
                        steps_or_one=max(tilt, 1), g=g)])


def settle_input(scene: Scene, data_file: str, restart_out: str, scene_name: str = "") -> str:
    """Input of the settle-and-tilt stage (with the flowing launch when the scene has one)."""
    return _template("settle.in").substitute(
        scene_name=scene_name, granflow_version=__version__,
        processors=processors(scene), data_file=data_file, bed_type=BED_TYPE,
        flow_type=FLOW_TYPE, contact_model=_contact_model(scene), g=f"{G:g}",
        settle_steps=scene.steps(scene.timing.settle_time),
        tilt_block=_tilt_block(scene), restart_out=restart_out,
    )


def segment_input(scene: Scene, *, segment: int, restart_in: str, restart_out: str,
                  atom_dump: str, contact_dump: str, segment_steps: int,
                  delete_above: float | None = None, scene_name: str = "",
                  reset_timestep: bool = False) -> str:
    """Input of one production (or probe) segment continuing from ``restart_in``.

    ``segment_steps`` must be a whole number of vibration periods, so that every segment
    starts at phase 0 of the bed motion and the re-specified wiggle continues it exactly.
    ``reset_timestep`` starts the step count at 0: for a restart written by another scene
    (another time step), whose step count is no whole number of this scene's dump
    intervals and periods (the dumps and the phase bins count from step 0).
    """
    if segment_steps % scene.steps_per_period:
        raise ValueError(f"segment_steps = {segment_steps} is not a multiple of the "
                         f"{scene.steps_per_period} steps of one vibration period")
    theta = math.radians(scene.theta_deg)
    vib = scene.vibration
    if vib.active:
        # wiggle 0 A 0: a NULL component would be integrated under force
        vibration_block = (f"fix             vibrate bed move wiggle 0.0 {vib.amplitude:.10g} "
                           f"0.0 {vib.period:.12g}")
        if uses_floor_mesh(scene):  # the floor moves with the bed: same A, T and phase
            vibration_block += "\n" + floor.move_line(vib.amplitude, vib.period)
    else:
        vibration_block = "# no vibration: Gamma = 0, the bed stays still"
    if delete_above is not None:
        # LIGGGHTS deletes atoms of a restarted run only after a first run command
        delete_block = (f"run             0\n"
                        f"region          cut block INF INF INF INF {delete_above:.10g} INF "
                        f"units box\ndelete_atoms    region cut compress no")
    else:
        delete_block = "# no beads deleted"
    return _template("segment.in").substitute(
        segment=segment, scene_name=scene_name, granflow_version=__version__,
        theta_deg=f"{scene.theta_deg:.10g}", gamma=f"{vib.gamma:g}",
        processors=processors(scene), restart_in=restart_in,
        contact_model=_contact_model(scene), g=f"{G:g}",
        gx=f"{math.sin(theta):.12g}", gz=f"{-math.cos(theta):.12g}",
        delete_block=delete_block, vibration_block=vibration_block,
        timestep_block=("reset_timestep  0" if reset_timestep else
                        "# the step count goes on from the restart's"),
        sample_every=scene.sample_every, contact_every=scene.contact_sample_every,
        atom_dump=atom_dump, atom_columns=" ".join(dump.ATOM_COLUMNS),
        contact_dump=contact_dump, segment_steps=segment_steps,
        atom_dump_format=("# binary dump (.bin): full double precision, no text to format"
                          if dump.is_binary(atom_dump) else
                          'dump_modify     atoms format "%d %d %.9g %.9g %.9g %.9g %.9g %.9g %.6g"'),
        restart_out=restart_out,
    )


def scene_files(scene: Scene) -> tuple[str, ...]:
    """The names of the files :func:`write_scene_files` writes for ``scene``."""
    return ("scene.json", *((floor.STL_NAME,) if uses_floor_mesh(scene) else ()),
            "initial.data", "settle.in")


def write_scene_files(scene: Scene, directory: str | Path, scene_name: str = "") -> dict:
    """Write ``scene.json``, ``initial.data`` and ``settle.in`` (and the floor mesh of a
    moving floor, :func:`scene_files`) into ``directory``, each checked writable before the
    first is written.

    Returns a summary with the bed's achieved coverage and sphere count.
    """
    directory = Path(directory)
    files.require_writable(directory, directory=True)
    files.require_all_writable(directory / name for name in scene_files(scene))
    directory.mkdir(parents=True, exist_ok=True)
    state = initial_state(scene)
    (directory / "scene.json").write_text(scene.to_json() + "\n")
    if uses_floor_mesh(scene):
        (directory / floor.STL_NAME).write_text(floor.stl_text(scene.lx, scene.ly, scene.d))
    (directory / "initial.data").write_text(data_file_text(scene, state))
    (directory / "settle.in").write_text(
        settle_input(scene, "initial.data", "settled.restart", scene_name))
    return {"n_bed": state.bed.n, "bed_coverage": state.bed.coverage,
            "bed_target_coverage": scene.bed.coverage, "pack_top": state.pack.top}
