"""read_dump / Trajectory / read_log against files written here with known contents."""
from __future__ import annotations

import gzip
import warnings

import numpy as np
import pytest

from postproc import Trajectory, read_dump, read_log
from postproc.errors import UserError
from postproc.log import column

COLUMNS = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "f_vac", "c_stress[2]"]


def write_dump(path, steps, ids, data, columns=COLUMNS, shuffle=None, box=((-1, 1),) * 3, sep=" "):
    """LAMMPS dump custom layout (trailing space on every atom line); data (n_frames, n_atoms, n_cols-1)."""
    rng = np.random.default_rng(shuffle) if shuffle is not None else None
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "wt") as fh:
        for k, step in enumerate(steps):
            order = rng.permutation(len(ids)) if rng is not None else np.arange(len(ids))
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(ids)}\n"
                     "ITEM: BOX BOUNDS ff ff ff\n" + "".join(f"{lo} {hi}\n" for lo, hi in box)
                     + "ITEM: ATOMS " + " ".join(columns) + "\n")
            for i in order:
                fh.write(sep.join([str(ids[i])] + [repr(float(v)) for v in data[k, i]]) + " \n")


def make_data(n_frames=4, n_atoms=7, seed=1):
    rng = np.random.default_rng(seed)
    data = rng.standard_normal((n_frames, n_atoms, len(COLUMNS) - 1))
    data[..., 0] = (np.arange(n_atoms) % 2) + 1  # type
    ids = np.arange(n_atoms) * 3 + 5  # non-contiguous ids
    return np.arange(n_frames) * 1000, ids, data


@pytest.mark.parametrize("suffix", ["", ".gz"])
@pytest.mark.parametrize("shuffle", [None, 7])
def test_round_trip_keeps_every_column_sorted_by_id(tmp_path, suffix, shuffle):
    steps, ids, data = make_data()
    path = tmp_path / f"dump.atoms{suffix}"
    write_dump(path, steps, ids, data, shuffle=shuffle)
    traj = read_dump(path, dt=1e-4)
    assert isinstance(traj, Trajectory)
    assert traj.columns == COLUMNS
    np.testing.assert_array_equal(traj.steps, steps)
    np.testing.assert_array_equal(traj.ids, ids)
    np.testing.assert_allclose(traj.times, steps * 1e-4, rtol=1e-15)
    np.testing.assert_array_equal(traj.types, data[0, :, 0].astype(int))
    # repr() floats round-trip exactly through the C parser
    np.testing.assert_array_equal(traj.positions, data[..., 1:4])
    np.testing.assert_array_equal(traj["radius"], data[..., 7])
    np.testing.assert_array_equal(traj["f_vac"], data[..., 8])
    np.testing.assert_array_equal(traj["c_stress[2]"], data[..., 9])
    assert traj.positions.shape == (4, 7, 3) and traj["vx"].shape == (4, 7)


@pytest.mark.parametrize("chunk_bytes", [1, 700])
@pytest.mark.parametrize("sep", [" ", "  "])
def test_chunked_threaded_parse_matches(tmp_path, monkeypatch, chunk_bytes, sep):
    from postproc import dump

    steps, ids, data = make_data(n_frames=9, n_atoms=11, seed=4)
    path = tmp_path / "dump.chunks"
    write_dump(path, steps, ids, data, shuffle=5, sep=sep)
    monkeypatch.setattr(dump, "CHUNK_BYTES", chunk_bytes)
    monkeypatch.setattr(dump, "_threads", lambda: 4)
    traj = read_dump(path)
    np.testing.assert_array_equal(traj.ids, ids)
    np.testing.assert_array_equal(traj.positions, data[..., 1:4])
    np.testing.assert_array_equal(traj["c_stress[2]"], data[..., 9])


def test_irregular_whitespace_is_parsed(tmp_path):
    steps, ids, data = make_data(n_frames=2, n_atoms=3)
    path = tmp_path / "dump.ws"
    write_dump(path, steps, ids, data, sep="   ")
    np.testing.assert_array_equal(read_dump(path).positions, data[..., 1:4])


def test_select_tip_and_times_default(tmp_path):
    steps, ids, data = make_data()
    path = tmp_path / "dump.atoms"
    write_dump(path, steps, ids, data, shuffle=3)
    traj = read_dump(path)
    assert traj.times is None
    core = traj.select(type=1)
    want = ids[data[0, :, 0] == 1]
    np.testing.assert_array_equal(core.ids, want)
    np.testing.assert_array_equal(core.tip(), data[:, np.nonzero(ids == want[-1])[0][0], 1:4])
    sub = traj.select(ids=[ids[4], ids[1]])
    np.testing.assert_array_equal(sub.ids, [ids[1], ids[4]])
    with pytest.raises(UserError, match="no atoms with ids"):
        traj.select(ids=[999])


def test_scaled_coordinates_are_converted(tmp_path):
    cols = ["id", "type", "xs", "ys", "zs"]
    s = np.array([[[1, 0.25, 0.5, 1.0], [1, 0.0, 0.1, 0.2]]])
    path = tmp_path / "dump.scaled"
    write_dump(path, [0], [1, 2], s, columns=cols, box=((0, 2), (-1, 1), (10, 12)))
    traj = read_dump(path)
    np.testing.assert_allclose(traj.positions[0], [[0.5, 0.0, 12.0], [0.0, -0.8, 10.4]], atol=1e-12)


def test_changing_atom_count_pads_with_nan(tmp_path):
    path = tmp_path / "dump.lost"
    with open(path, "w") as fh:
        for step, rows in [(0, [(1, 0.1), (2, 0.2), (3, 0.3)]), (10, [(3, 3.3), (1, 1.1)])]:
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\nITEM: BOX BOUNDS pp pp pp\n"
                     "0 1\n0 1\n0 1\nITEM: ATOMS id x y z\n")
            for i, v in rows:
                fh.write(f"{i} {v} {2 * v} {3 * v} \n")
    with pytest.warns(UserWarning, match="atom set changes"):
        traj = read_dump(path)
    np.testing.assert_array_equal(traj.ids, [1, 2, 3])
    np.testing.assert_allclose(traj["x"], [[0.1, 0.2, 0.3], [1.1, np.nan, 3.3]])


def test_truncated_last_frame_is_dropped(tmp_path):
    steps, ids, data = make_data(n_frames=3)
    path = tmp_path / "dump.cut"
    write_dump(path, steps, ids, data)
    text = path.read_text()
    path.write_text(text[: text.rfind("\n", 0, len(text) - 200)])  # cut inside the last atom block
    with pytest.warns(UserWarning, match="truncated"):
        traj = read_dump(path)
    assert traj.n_frames == 2
    np.testing.assert_array_equal(traj.positions, data[:2, :, 1:4])


def test_bad_number_names_file_and_line(tmp_path):
    steps, ids, data = make_data(n_frames=2, n_atoms=3)
    path = tmp_path / "dump.bad"
    write_dump(path, steps, ids, data)
    lines = path.read_text().splitlines(keepends=True)
    assert repr(float(data[1, 1, 2])) in lines[22]
    lines[22] = lines[22].replace(repr(float(data[1, 1, 2])), "garbage", 1)  # frame 2, second atom
    path.write_text("".join(lines))
    with pytest.raises(UserError, match=r"dump\.bad: line 23: expected 11 numbers"):
        read_dump(path)


def test_missing_atom_line_names_file_and_line(tmp_path):
    steps, ids, data = make_data(n_frames=2, n_atoms=3)
    path = tmp_path / "dump.short"
    write_dump(path, steps, ids, data)
    lines = path.read_text().splitlines(keepends=True)
    del lines[10]  # first frame now has 2 atom lines for 3 declared
    path.write_text("".join(lines))
    with pytest.raises(UserError, match=r"dump\.short: line 10: frame at step 0 declares 3 atoms but has 2"):
        read_dump(path)


def test_missing_columns_name_file_and_column(tmp_path):
    path = tmp_path / "dump.noid"
    write_dump(path, [0], [1], np.zeros((1, 1, 3)), columns=["type", "x", "y", "z"][0:1] + ["x", "y", "z"])
    # the writer puts the id in the first field, so rename it to something unknown
    path.write_text(path.read_text().replace("ITEM: ATOMS type x y z", "ITEM: ATOMS mol x y z"))
    with pytest.raises(UserError, match=r"dump\.noid: dump has no column 'id'"):
        read_dump(path)
    path2 = tmp_path / "dump.norad"
    write_dump(path2, [0], [1], np.zeros((1, 1, 4)), columns=["id", "type", "x", "y", "z"])
    traj = read_dump(path2)
    with pytest.raises(UserError, match=r"dump\.norad: dump has no column 'radius'"):
        traj["radius"]


def test_missing_or_empty_file(tmp_path):
    with pytest.raises(UserError, match="no such dump file"):
        read_dump(tmp_path / "nope.atoms")
    (tmp_path / "empty").write_text("")
    with pytest.raises(UserError, match="no frames"):
        read_dump(tmp_path / "empty")
    (tmp_path / "bad.gz").write_bytes(b"not gzip at all")
    with pytest.raises(UserError, match=r"bad\.gz: cannot read dump"):
        read_dump(tmp_path / "bad.gz")


LOG = """LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26)
variable dt index 1e-5
Setting up run at Sat Dec 13 06:00:00 2026

Memory usage per processor = 4.1 Mbytes
    Step    Atoms         KinEng            vac        core[1]        core[2]           core 
       0      147             -0              0              0              0              0 
     100      147  1.2345678e-05          1e-07          2e-06          3e-06          5e-06 
WARNING: Fix vacuum/contact: level clamped to 1 (../fix_vacuum_contact.cpp:120)
     200      147  2.2345678e-05          2e-07          4e-06          6e-06          1e-05 
Loop time of 0.12 on 1 procs for 200 steps with 147 atoms, 99.5% CPU use with 1 MPI tasks x no OpenMP threads

Setting up run at Sat Dec 13 06:00:01 2026
    Step    Atoms         KinEng 
     200      147  2.2345678e-05 
     300      147  3.2345678e-05 
Loop time of 0.05 on 1 procs for 100 steps with 147 atoms

    Step    Atoms         KinEng 
     300      147  3.2345678e-05 
     400      147  9.9e+99 
     500      14"""


def test_read_log_two_tables_and_a_truncated_one(tmp_path):
    path = tmp_path / "log.liggghts"
    path.write_text(LOG)
    tables = read_log(path)
    assert len(tables) == 3
    t0, t1, t2 = tables
    assert list(t0.columns) == ["Step", "Atoms", "KinEng", "vac", "core[1]", "core[2]", "core"]
    np.testing.assert_array_equal(t0["Step"], [0, 100, 200])  # the WARNING line is skipped
    assert t0["Step"].dtype == np.int64
    np.testing.assert_allclose(column(t0, "f_core[2]"), [0, 3e-6, 6e-6], rtol=1e-12)
    np.testing.assert_allclose(column(t0, "f_vac"), [0, 1e-7, 2e-7], rtol=1e-12)
    assert column(t0, "f_missing") is None
    np.testing.assert_array_equal(t1["Step"], [200, 300])
    # the partial table of a killed run is kept; the cut-off last row is dropped
    np.testing.assert_array_equal(t2["Step"], [300, 400])
    assert t2["KinEng"].iloc[-1] == pytest.approx(9.9e99)


def test_read_log_stops_at_error(tmp_path):
    path = tmp_path / "log.err"
    path.write_text("Step KinEng f_vac\n0 0 0\n10 1.5 2.5\nERROR: Lost atoms: original 147 current 140\n20 3 3\n")
    (t,) = read_log(path)
    np.testing.assert_array_equal(t["Step"], [0, 10])
    np.testing.assert_allclose(t["f_vac"], [0, 2.5])
    with pytest.raises(UserError, match="no such log file"):
        read_log(tmp_path / "missing.log")
