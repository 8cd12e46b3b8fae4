"""Tests of granflow.engine.dump: streaming LIGGGHTS text dumps."""

import numpy as np
import pytest

from granflow.engine import dump
from granflow.engine.dump import (
    CONTACT_COLUMNS,
    DumpFormatError,
    format_snapshot,
    iter_snapshots,
    read_snapshots,
)

BOX = [[0.0, 0.1], [0.0, 0.05], [0.0, 0.2]]


def _cols(n, seed=0, names=("type", "x", "y", "z", "vx", "vy", "vz", "radius")):
    rng = np.random.default_rng(seed)
    return {k: (rng.integers(1, 3, n) if k == "type" else rng.random(n)) for k in names}


def test_roundtrip_columns_and_box(tmp_path):
    cols = _cols(50)
    p = tmp_path / "a.dump"
    p.write_text(format_snapshot(100, cols, BOX) + format_snapshot(200, cols, BOX))
    snaps = read_snapshots(p)
    assert [s.timestep for s in snaps] == [100, 200]
    s = snaps[0]
    assert s.kind == "atoms" and s.n == 50 and s.boundary == ("pp", "pp", "fm")
    np.testing.assert_allclose(s.box, BOX)
    np.testing.assert_allclose(s.lengths, [0.1, 0.05, 0.2])
    for k, v in cols.items():
        np.testing.assert_allclose(s[k], v, rtol=1e-8)


def test_segments_repeated_timestep_kept_once(tmp_path):
    a, b = tmp_path / "seg0001.dump", tmp_path / "seg0002.dump"
    a.write_text("".join(format_snapshot(t, _cols(5, t), BOX) for t in (0, 10, 20)))
    b.write_text("".join(format_snapshot(t, _cols(5, t + 1), BOX) for t in (20, 30)))
    snaps = read_snapshots([a, b])
    assert [s.timestep for s in snaps] == [0, 10, 20, 30]
    # the kept t=20 is the first one read (end of segment 1)
    np.testing.assert_allclose(snaps[2]["x"], _cols(5, 20)["x"], rtol=1e-8)


def test_local_dump_and_contact_names(tmp_path):
    vals = {f"c_cpl[{i + 1}]": np.arange(4.0) + i for i in range(12)}
    p = tmp_path / "x.contacts"
    p.write_text(format_snapshot(5, vals, BOX, local=True, boundary="pp pp ff"))
    (s,) = read_snapshots(p, column_names=CONTACT_COLUMNS)
    assert s.kind == "entries" and s.n == 4
    np.testing.assert_allclose(s["fz"], np.arange(4.0) + 11)
    (s,) = read_snapshots(p)
    assert "c_cpl[12]" in s


def test_blocks_across_read_buffers_and_empty_snapshot(tmp_path, monkeypatch):
    monkeypatch.setattr(dump, "_READ_SIZE", 37)  # many buffer refills, odd boundaries
    p = tmp_path / "a.dump"
    p.write_text(format_snapshot(1, _cols(40, 1), BOX) + format_snapshot(2, _cols(0), BOX)
                 + format_snapshot(3, _cols(7, 3), BOX).rstrip("\n"))  # no final newline
    snaps = read_snapshots(p)
    assert [s.n for s in snaps] == [40, 0, 7]
    np.testing.assert_allclose(snaps[0]["vz"], _cols(40, 1)["vz"], rtol=1e-8)
    np.testing.assert_allclose(snaps[2]["radius"], _cols(7, 3)["radius"], rtol=1e-8)


def test_every_and_generator(tmp_path):
    p = tmp_path / "a.dump"
    p.write_text("".join(format_snapshot(t, _cols(3), BOX) for t in range(0, 100, 10)))
    it = iter_snapshots(p, every=3)
    assert next(it).timestep == 0
    assert [s.timestep for s in it] == [30, 60, 90]


def test_malformed(tmp_path):
    p = tmp_path / "bad.dump"
    p.write_text(format_snapshot(1, _cols(4), BOX).replace("ITEM: NUMBER OF ATOMS\n4",
                                                           "ITEM: NUMBER OF ATOMS\n6"))
    with pytest.raises(DumpFormatError):
        read_snapshots(p)
    p.write_text("hello\n")
    with pytest.raises(DumpFormatError, match="TIMESTEP"):
        read_snapshots(p)


def _binary_columns(n, seed=0):
    rng = np.random.default_rng(seed)
    from granflow.engine.dump import ATOM_COLUMNS
    # LIGGGHTS' atom ids: distinct integers >= 1 (the reader refuses others)
    return {k: rng.random(n) if k != "id" else np.arange(1.0, n + 1) for k in ATOM_COLUMNS}


def test_binary_dump_round_trip_over_ranks(tmp_path):
    from granflow.engine.dump import binary_snapshot
    box = [[0, 0.06], [0, 0.06], [-0.006, 0.3]]
    cols = _binary_columns(50)
    one, two = tmp_path / "one.bin", tmp_path / "two.bin"
    one.write_bytes(b"".join(binary_snapshot(t, cols, box) for t in (0, 62, 124)))
    two.write_bytes(b"".join(binary_snapshot(t, cols, box, nchunk=2) for t in (0, 62, 124)))
    a, b = read_snapshots(one), read_snapshots(two)
    assert [s.timestep for s in a] == [0, 62, 124] == [s.timestep for s in b]
    assert a[0].boundary == ("pp", "pp", "fm") and a[0].box.tolist() == box
    for name, col in cols.items():
        assert np.array_equal(a[2][name], col) and np.array_equal(b[1][name], col)
    assert len(read_snapshots(one, every=2)) == 2


def test_binary_dump_names_its_columns_with_or_without_ids(tmp_path):
    """The scenes dump the id and the 8 reduced columns; dumps of runs made before the ids
    (8 columns) read as before, without id."""
    from granflow.engine.dump import ATOM_COLUMNS, ATOM_COLUMNS_NO_ID, binary_snapshot

    assert ATOM_COLUMNS == ("id",) + ATOM_COLUMNS_NO_ID
    assert ATOM_COLUMNS_NO_ID == ("type", "x", "y", "z", "vx", "vy", "vz", "radius")
    box = [[0, 1], [0, 1], [0, 1]]
    cols = _binary_columns(5)
    new, old = tmp_path / "new.bin", tmp_path / "old.bin"
    new.write_bytes(binary_snapshot(0, {"id": np.arange(1.0, 6.0),
                                        **{k: cols[k] for k in ATOM_COLUMNS_NO_ID}}, box))
    old.write_bytes(binary_snapshot(0, {k: cols[k] for k in ATOM_COLUMNS_NO_ID}, box))
    a, b = read_snapshots(new)[0], read_snapshots(old)[0]
    assert tuple(a.columns) == ATOM_COLUMNS and a["id"].tolist() == [1, 2, 3, 4, 5]
    assert tuple(b.columns) == ATOM_COLUMNS_NO_ID and "id" not in b
    for k in ATOM_COLUMNS_NO_ID:
        assert np.array_equal(a[k], b[k]) and np.array_equal(a[k], cols[k])


def test_bytes_per_bead_of_a_snapshot_are_the_cost_models():
    """A binary snapshot of the columns the scenes dump grows by cost.ATOM_BYTES a bead (the
    figure the cost model and the config's dump-volume check count with)."""
    from granflow.engine.dump import binary_snapshot
    from granflow.model import cost

    box = [[0, 1], [0, 1], [0, 1]]
    size = {n: len(binary_snapshot(0, _binary_columns(n), box)) for n in (100, 300)}
    assert (size[300] - size[100]) / 200 == cost.ATOM_BYTES


@pytest.mark.liggghts
def test_a_real_atom_dump_holds_the_cost_models_bytes_per_bead(tmp_path):
    """What LIGGGHTS writes: every atom dump of a tiny run (full and pruned segments) holds
    cost.ATOM_BYTES per atom (bead or bed sphere) and snapshot, within its headers."""
    from helpers import tiny_scene

    from granflow.model import cost
    from granflow.run.simulate import FixedController, simulate

    run = tmp_path / "run"
    manifest = simulate(tiny_scene(), run, controller=FixedController(0.0),
                        log=lambda line: None)
    dumps = [run / seg["atom_dump"] for seg in manifest["segments"]]
    assert dumps and all(p.exists() for p in dumps)
    for p in dumps:
        beads = sum(s.n for s in read_snapshots(p))
        assert beads > 300
        assert p.stat().st_size / beads == pytest.approx(cost.ATOM_BYTES, rel=0.01), p.name


def test_binary_dump_cut_or_unnamed_is_an_error(tmp_path):
    from granflow.engine.dump import binary_snapshot
    box = [[0, 1], [0, 1], [0, 1]]
    data = binary_snapshot(0, _binary_columns(20), box)
    cut = tmp_path / "cut.bin"
    cut.write_bytes(data + data[:-9])
    with pytest.raises(DumpFormatError, match="cut.bin: snapshot at timestep 0 is cut"):
        read_snapshots(cut)
    odd = tmp_path / "odd.bin"
    odd.write_bytes(binary_snapshot(0, {"x": np.zeros(3), "y": np.ones(3)}, box))
    with pytest.raises(DumpFormatError, match="2 columns; give column_names"):
        read_snapshots(odd)
    assert read_snapshots(odd, column_names=("x", "y"))[0]["y"].tolist() == [1, 1, 1]


def test_the_id_column_leaves_the_reduced_profiles_identical(tmp_path):
    """The same beads dumped with ids (what the scenes write now) and without (before) give
    the same depth profiles and time series, value for value."""
    import xarray as xr

    from granflow.engine.dump import ATOM_COLUMNS_NO_ID, binary_snapshot
    from granflow.reduce.profiles import depth_profiles

    rng = np.random.default_rng(3)
    n, box = 400, [[0, 0.02], [0, 0.02], [0, 0.03]]
    new, old = tmp_path / "new.bin", tmp_path / "old.bin"
    for step in (0, 10, 20, 30):
        cols = {"type": np.r_[np.full(40, 2.0), np.ones(n - 40)],
                "x": rng.uniform(0, 0.02, n), "y": rng.uniform(0, 0.02, n),
                "z": rng.uniform(0.001, 0.02, n), "vx": rng.normal(0.1, 0.02, n),
                "vy": rng.normal(0, 0.01, n), "vz": rng.normal(0, 0.01, n),
                "radius": np.full(n, 0.0005)}
        ids = rng.permutation(n) + 1.0  # LIGGGHTS writes its atoms in no id order
        with open(new, "ab") as fh:
            fh.write(binary_snapshot(step, {"id": ids, **cols}, box))
        with open(old, "ab") as fh:
            fh.write(binary_snapshot(step, {k: cols[k] for k in ATOM_COLUMNS_NO_ID}, box))
    kw = dict(z0=0.0, bin_width=0.0005, density=2500.0, dt=1e-5, bed_type=2)
    a, b = depth_profiles([new], **kw), depth_profiles([old], **kw)
    assert float(a["phi"].max()) > 0
    xr.testing.assert_identical(a, b)


def _z_twice(tmp_path, first_good=False):
    """A text dump whose ATOMS header names z twice (the second z column holds 1.0); with
    ``first_good`` after a good snapshot."""
    good = format_snapshot(0, _cols(4), BOX)
    head, rows = format_snapshot(10, _cols(4), BOX).split(
        "ITEM: ATOMS type x y z vx vy vz radius\n")
    rows = "".join(f"{line} 1.0\n" for line in rows.splitlines())
    p = tmp_path / "twice.dump"
    p.write_text((good if first_good else "")
                 + f"{head}ITEM: ATOMS type x y z vx vy vz radius z\n{rows}")
    return p


def test_a_column_named_twice_is_refused(tmp_path):
    """``z`` twice in ITEM: ATOMS: the reader kept the last z silently (and reduce wrote
    phi = 2.18); now the header is refused naming the column, in a snapshot ``every``
    skips too."""
    for p, every in ((_z_twice(tmp_path), 1), (_z_twice(tmp_path, first_good=True), 2)):
        with pytest.raises(DumpFormatError, match=r"twice.dump:\d+: column\(s\) z named twice "
                                                  r"in the header type x y z vx vy vz radius z"):
            read_snapshots(p, every=every)
    with pytest.raises(DumpFormatError, match=r"column\(s\) x named twice"):
        read_snapshots(_write_ok(tmp_path),
                       column_names=("type", "x", "y", "x", "vx", "vy", "vz", "radius"))


def _write_ok(tmp_path):
    p = tmp_path / "ok.dump"
    p.write_text(format_snapshot(0, _cols(4), BOX))
    return p


def test_binary_column_names_given_twice_are_refused(tmp_path):
    from granflow.engine.dump import ATOM_COLUMNS_NO_ID, binary_snapshot

    cols = _binary_columns(5)
    p = tmp_path / "a.bin"
    p.write_bytes(binary_snapshot(0, {k: cols[k] for k in ATOM_COLUMNS_NO_ID},
                                  [[0, 1], [0, 1], [0, 1]]))
    with pytest.raises(DumpFormatError, match=r"a.bin: column\(s\) z named twice"):
        read_snapshots(p, column_names=("type", "x", "y", "z", "vx", "vy", "z", "radius"))


def test_reduce_refuses_a_column_named_twice(tmp_path, capsys):
    from granflow import cli

    out = tmp_path / "p.nc"
    assert cli.main(["reduce", str(_z_twice(tmp_path)), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "column(s) z named twice in the header" in err and not out.exists()
