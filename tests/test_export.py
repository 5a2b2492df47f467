"""`jamrod export`: the ParaView files read back (meshio) against the dump and the plugin's own outputs.

A short bag run (3d_bag_jammed, 200 steps, a frame every 100: the vacuum ramps in and strains the
skin) and a short core_only run (5000 steps: the cantilever bends under gravity and its tip load).
References:
- the dump's own values (positions, radii, velocities, dump.contacts rows): exact;
- contact counts: a second count by geometry on the 17-digit positions (bead-bead, bead-bag node
  overlaps, beads nearer the core's polyline than r_c + r): exact;
- the skin: fix membrane/bag's thermo outputs at that step, computed in C++ from the same
  positions: the elastic energy f_bag (sum over elastic triangles), the mean hoop and axial Cauchy
  stress of the middle third f_bag[5], f_bag[6], the largest principal strain f_bag[7]; 2e-7
  relative: the log prints 8 significant digits;
- the core: fix chain/kelvinvoigt's bending energy f_core[2] = sum 1/2 M kappa l_v over the interior
  nodes; 1e-4 relative: the core's dump has 6 significant digits (turning angles to ~1e-5 rad);
- the .pvd: one entry per exported frame at time = step dt, each file present.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from jamrod.cli import main
from jamrod.export import export_run
from jamrod.export.run_export import frame_values, selected_frames
from jamrod.export.vtk_files import read_pvd
from jamrod.run import runner
from postproc import log
from postproc.bag_analysis import polyline_coords
from postproc.dump import read_dump, read_frame
from postproc.errors import UserError
from postproc.packing_stats import pair_gaps

pytestmark = pytest.mark.liggghts


@pytest.fixture(scope="module")
def bag_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("export") / "bag"
    info = runner.run_case("3d_bag_jammed", run_dir=run_dir, variables={"steps": 200, "dump_every": 100},
                           quiet=True, analyze=False, plot=False)
    assert info["status"] == "ok", info["message"]
    return run_dir, export_run(run_dir)


@pytest.fixture(scope="module")
def core_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("export") / "core"
    info = runner.run_case("core_only", run_dir=run_dir, variables={"steps": 5000}, quiet=True, analyze=False,
                           plot=False)
    assert info["status"] == "ok", info["message"]
    return run_dir


def thermo_at(run_dir, step: int, keyword: str) -> float:
    table = log.thermo(run_dir / "log.liggghts")
    return float(log.column(table, keyword)[table["Step"] == step].iloc[-1])


def test_every_body_has_a_time_series_of_every_frame(bag_run):
    run_dir, result = bag_run
    dt = json.loads((run_dir / "params.json").read_text())["dt"]
    assert result["steps"] == [0, 100, 200]
    assert sorted(result["pvd"]) == ["beads", "core", "force_chains", "skin"]
    for body, pvd in result["pvd"].items():
        entries = read_pvd(pvd)
        assert [t for t, _ in entries] == pytest.approx([0.0, 100 * dt, 200 * dt], rel=1e-15)
        assert all(path.is_file() for _, path in entries), body


def test_beads_match_the_dump_and_a_count_by_geometry(bag_run):
    run_dir, result = bag_run
    traj = read_dump(run_dir / "dump.atoms")
    got = frame_values(result["out_dir"] / "beads_200.vtu")
    bead = traj.types == 2
    x, r = traj.positions[-1], traj["radius"][-1]
    np.testing.assert_array_equal(got["point_data"]["id"], traj.ids[bead])
    np.testing.assert_array_equal(got["points"], x[bead])
    np.testing.assert_array_equal(got["point_data"]["radius"], r[bead])
    np.testing.assert_array_equal(got["point_data"]["velocity"][:, 1], traj["vy"][-1][bead])
    # the second count: overlaps of the 17-digit positions
    bag, core = np.isin(traj.types, (4, 5)), traj.types == 1
    pairs, _ = pair_gaps(x[bead], r[bead], 0.0)
    count = np.bincount(pairs.ravel(), minlength=bead.sum())
    near = cKDTree(x[bead]).sparse_distance_matrix(cKDTree(x[bag]), float(r[bead].max() + r[bag].max()),
                                                   output_type="ndarray")
    touch = near["v"] < r[bead][near["i"]] + r[bag][near["j"]]
    count += np.bincount(near["i"][touch], minlength=bead.sum())
    r_c = json.loads((run_dir / "params.json").read_text())["core_radius"]
    _, _, _, d = polyline_coords(x[bead], x[core])
    count += d < r_c + r[bead]
    assert count.sum() > 0
    np.testing.assert_array_equal(got["point_data"]["contact_count"], count)
    ramp = 0.01  # s, the case's vacuum_ramp_time: level 1 x t / T at t = 200 dt
    np.testing.assert_allclose(got["point_data"]["vacuum_level"], 200 * traj_dt(run_dir) / ramp, rtol=1e-12)


def traj_dt(run_dir) -> float:
    return json.loads((run_dir / "params.json").read_text())["dt"]


def test_the_skin_agrees_with_fix_membrane_bag(bag_run):
    run_dir, result = bag_run
    got = frame_values(result["out_dir"] / "skin_200.vtu")
    cd = got["cell_data"]
    mesh_lines = (run_dir / "bag.mesh").read_text().splitlines()
    assert len(got["points"]) == int(mesh_lines[1].split()[1])
    assert len(got["cells"]["triangle"]) == int(mesh_lines[2].split()[1])
    assert cd["elastic_energy"].sum() == pytest.approx(thermo_at(run_dir, 200, "f_bag"), rel=2e-7)
    strain = max(np.abs(cd["strain_max_principal"]).max(), np.abs(cd["strain_min_principal"]).max())
    assert strain == pytest.approx(thermo_at(run_dir, 200, "f_bag[7]"), rel=2e-7)
    # the fix's hoop and axial means: elastic, non-septum triangles whose centroid lies in the middle third
    x0 = frame_values(result["out_dir"] / "skin_000.vtu")["points"]
    lo, hi = x0[:, 0].min(), x0[:, 0].max()
    c = got["points"][got["cells"]["triangle"]].mean(axis=1)
    rho = np.hypot(c[:, 1], c[:, 2])
    mid = (cd["elastic"] == 1) & (cd["septum"] == 0) & (c[:, 0] >= lo + (hi - lo) / 3) & (c[:, 0] <= hi - (hi - lo) / 3)
    e_theta = np.stack([np.zeros(len(c)), -c[:, 2] / rho, c[:, 1] / rho], axis=1)
    sigma = cd["cauchy_stress"].reshape(-1, 3, 3)
    hoop = np.einsum("mi,mij,mj->m", e_theta[mid], sigma[mid], e_theta[mid]).mean()
    assert hoop == pytest.approx(thermo_at(run_dir, 200, "f_bag[5]"), rel=2e-7)
    assert sigma[mid, 0, 0].mean() == pytest.approx(thermo_at(run_dir, 200, "f_bag[6]"), rel=2e-7)
    # the reference frame is unstrained to round-off (C - I of O(1) entries)
    assert np.abs(frame_values(result["out_dir"] / "skin_000.vtu")["cell_data"]["green_strain"]).max() < 1e-14


def test_force_chains_are_the_contacts_of_dump_contacts(bag_run):
    run_dir, result = bag_run
    got = frame_values(result["out_dir"] / "force_chains_200.vtu")
    _, columns, rows = read_frame(run_dir / "dump.contacts", 200)
    col = {c: k for k, c in enumerate(columns)}
    ids = np.stack([rows[:, col["c_contacts[7]"]], rows[:, col["c_contacts[8]"]]], axis=1).astype(np.int64)
    pairs = {tuple(sorted(p)) for p in ids.tolist()}
    assert len(got["cells"]["line"]) == len(pairs) > 0
    assert {tuple(sorted(p)) for p in zip(got["cell_data"]["id1"], got["cell_data"]["id2"])} == pairs
    first = {(int(a), int(b)): k for k, (a, b) in enumerate(ids)}
    k = first[(int(got["cell_data"]["id1"][0]), int(got["cell_data"]["id2"][0]))]
    f = rows[k, [col["c_contacts[10]"], col["c_contacts[11]"], col["c_contacts[12]"]]]
    np.testing.assert_array_equal(got["cell_data"]["force_vector"][0], f)
    x1 = rows[k, [col["c_contacts[1]"], col["c_contacts[2]"], col["c_contacts[3]"]]]
    x2 = rows[k, [col["c_contacts[4]"], col["c_contacts[5]"], col["c_contacts[6]"]]]
    line = got["points"][got["cells"]["line"][0]]
    np.testing.assert_array_equal(line, [x1, x2])
    n = (x1 - x2) / np.linalg.norm(x1 - x2)
    assert got["cell_data"]["force"][0] == pytest.approx(float(f @ n), rel=1e-15)


def test_the_core_bending_energy_is_the_chain_fixs(core_run, tmp_path):
    result = export_run(core_run, every=7, out_dir=tmp_path / "pv")
    assert result["steps"] == [0, 1750, 3500, 5000] and "beads" not in result["pvd"]
    got = frame_values(tmp_path / "pv" / "core_5000.vtu")["point_data"]
    rest = json.loads((core_run / "params.json").read_text())["rest_length"]
    assert np.isnan(got["curvature"][[0, -1]]).all() and np.isfinite(got["curvature"][1:-1]).all()
    energy = 0.5 * np.sum(got["bending_moment"][1:-1] * got["curvature"][1:-1]) * rest
    assert energy == pytest.approx(thermo_at(core_run, 5000, "f_core[2]"), rel=1e-4)


def test_the_command_line_and_its_errors(core_run, tmp_path, capsys):
    assert main(["export", str(core_run), "--every", "100", "-o", str(tmp_path / "pv")]) == 0
    assert "core.pvd" in capsys.readouterr().out
    assert main(["export", str(core_run), "--every", "0"]) == 1
    assert "--every 0: expected a whole number >= 1" in capsys.readouterr().err
    assert main(["export", str(tmp_path / "nothing")]) == 1
    assert "no such run folder" in capsys.readouterr().err
    with pytest.raises(UserError):
        selected_frames(3, -1)
