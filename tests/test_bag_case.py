"""Bag scenes as cases: the skin's critical-step factor against the lattice's eigenvalues, the derived counts
against the files written, the refusals, the random sleeve of a scene without a bag, and the sweep table's
summary columns.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from jamrod.case import cases, stability
from jamrod.case.features import bag as bag_feature
from jamrod.case.bag_mesh import read_mesh
from jamrod.deck import scene as decks
from jamrod.run import sweeps
from postproc import names
from postproc.errors import UserError

SMALL = {"core_length": 0.03, "n_core": 9}


def _cst_stiffness(points: np.ndarray, youngs: float, nu: float, t: float) -> np.ndarray:
    """Linear constant-strain-triangle stiffness (6 x 6) in plane stress: t A B^T D B (any finite-element text)."""
    x, y = points[:, 0], points[:, 1]
    area = 0.5 * ((x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]))
    b = np.array([y[1] - y[2], y[2] - y[0], y[0] - y[1]])
    c = np.array([x[2] - x[1], x[0] - x[2], x[1] - x[0]])
    B = np.zeros((3, 6))
    B[0, 0::2], B[1, 1::2], B[2, 0::2], B[2, 1::2] = b, c, c, b
    B /= 2.0 * area
    D = youngs / (1.0 - nu ** 2) * np.array([[1.0, nu, 0.0], [nu, 1.0, 0.0], [0.0, 0.0, 0.5 * (1.0 - nu)]])
    return t * area * B.T @ D @ B


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.49])
def test_skin_stiffness_factor_is_the_lattice_eigenvalue(nu):
    """The stability check's skin mode k = (8/sqrt 3) E t / (1 - nu^2) is the largest eigenvalue of an assembled
    periodic equilateral lattice (12 x 12 nodes, edge 1.3 mm): an independent assembly, to 1e-9 (round-off)."""
    n, h, E, t = 12, 1.3e-3, 1.4e6, 3e-4
    index = lambda i, j: (i % n) * n + (j % n)
    pos = lambda i, j: np.array([(i + 0.5 * j) * h, j * h * math.sqrt(3.0) / 2.0])
    K = np.zeros((2 * n * n, 2 * n * n))
    for i in range(n):
        for j in range(n):
            for tri in ([(i, j), (i + 1, j), (i, j + 1)], [(i + 1, j), (i + 1, j + 1), (i, j + 1)]):
                k = _cst_stiffness(np.array([pos(*q) for q in tri]), E, nu, t)
                dofs = [d for q in tri for d in (2 * index(*q), 2 * index(*q) + 1)]
                K[np.ix_(dofs, dofs)] += k
    largest = np.linalg.eigvalsh(K).max()
    assert largest == pytest.approx(bag_feature.SKIN_STIFFNESS_FACTOR * E * t / (1.0 - nu ** 2), rel=1e-9)


def test_derived_counts_match_the_written_files(tmp_path):
    """n_beads, n_membrane_nodes and the role ID ranges the deck's groups use are those of bag.data and bag.mesh."""
    p = cases.load_case("3d_bag_jammed", SMALL)
    decks.write_case(p, tmp_path)
    lines = (tmp_path / names.BAG_DATA_FILE).read_text().splitlines()
    start = lines.index("Atoms") + 2
    atoms = np.loadtxt(lines[start:start + p.n_core + p.n_beads + p.n_membrane_nodes], ndmin=2)
    types = atoms[:, 1].astype(int)
    assert np.count_nonzero(types == names.BEAD_TYPE) == p.n_beads
    assert np.count_nonzero((types == names.MEMBRANE_TYPE) | (types == names.CAP_TYPE)) == p.n_membrane_nodes
    tags, roles, _, _ = read_mesh(tmp_path / names.BAG_MESH_FILE)
    for role, ids in (("skin", p.bag_skin_ids), ("base", p.bag_base_ids), ("cap", p.bag_cap_ids)):
        mine = np.sort(tags[roles == role])
        assert mine[0] == ids[0] and mine[-1] == ids[1] and len(mine) == ids[1] - ids[0] + 1
    skin = atoms[np.isin(atoms[:, 0], tags[roles == "skin"])]
    assert np.all(skin[:, 1] == names.MEMBRANE_TYPE)
    # the skin's node centres on the derived radius (the cylinder part)
    radius = np.hypot(skin[:, 5], skin[:, 6])
    assert np.allclose(radius, p.skin_radius, rtol=1e-12)
    params = json.loads((tmp_path / "params.json").read_text())
    assert (params["membrane_type"], params["cap_type"]) == (names.MEMBRANE_TYPE, names.CAP_TYPE)


def test_bag_refusals_name_the_key():
    with pytest.raises(UserError, match="membrane_radius.*inside the sleeve"):
        cases.load_case("3d_bag_jammed", dict(SMALL, membrane_radius=0.0095))
    with pytest.raises(UserError, match="core_surface"):
        cases.load_case("3d_bag_jammed", dict(SMALL, core_surface="spheres"))
    with pytest.raises(UserError, match="contact_law"):
        cases.load_case("3d_bag_jammed", dict(SMALL, contact_law="hooke"))
    with pytest.raises(UserError, match="skin_thickness"):
        cases.load_case("3d_bag_jammed", dict(SMALL, skin_thickness=0.0))
    with pytest.raises(UserError, match="skin_youngs_modulus"):
        cases.load_case("3d_bag_jammed", dict(SMALL, skin_youngs_modulus=-1.0))


def test_random_sleeve_without_a_bag(tmp_path):
    """sleeve_packing = random on the radial-tube probe: sleeve.data holds the core and the derived number of beads,
    every bead inside the annulus and between the ends, and the deck reads it."""
    p = cases.load_case("3d_tube_probe", SMALL)
    deck = decks.write_case(p, tmp_path)
    text = (tmp_path / names.SLEEVE_DATA_FILE).read_text().splitlines()
    start = text.index("Atoms") + 2
    atoms = np.loadtxt(text[start:start + p.n_core + p.n_beads], ndmin=2)
    beads = atoms[atoms[:, 1] == names.BEAD_TYPE]
    assert len(beads) == p.n_beads and len(atoms) == p.n_core + p.n_beads
    r = 0.5 * beads[:, 2]
    rho = np.hypot(beads[:, 5], beads[:, 6])
    assert np.all(rho - r >= p.sleeve_inner_radius - 1e-12) and np.all(rho + r <= p.sleeve_outer_radius + 1e-12)
    assert np.all(beads[:, 4] - r >= p.sleeve_gap - 1e-12)
    assert np.all(beads[:, 4] + r <= p.core_length - p.sleeve_gap + 1e-12)
    assert f"read_data {names.SLEEVE_DATA_FILE}" in deck.read_text()


def test_sweep_table_carries_summary_columns(tmp_path):
    """A point whose summary.json has the loading and bag figures puts them in sweep.csv; a point without: nan."""
    sw = sweeps.load_sweep("3d_bag_probe_sweep")
    points = sweeps.sweep_points("3d_bag_probe_sweep", {})
    results = {}
    for i, pt in enumerate(points):
        folder = tmp_path / pt.name
        folder.mkdir()
        summary = {"tip_y_mean_last": -1e-4}
        if i == 0:
            summary.update(initial_stiffness_N_per_m=123.0, solid_fraction=0.61, yield_force_N=[0.05, 0.06])
        (folder / "summary.json").write_text(json.dumps(summary))
        results[pt.name] = {"status": "ok", "run_dir": str(folder), "figures": {}}
    rows = sweeps.aggregate(sw, points, results)
    sweeps.write_csv(tmp_path / "sweep.csv", rows)
    header, first, second = (tmp_path / "sweep.csv").read_text().splitlines()[:3]
    cols = header.split(",")
    assert {"initial_stiffness_N_per_m", "solid_fraction", "yield_force_N"} <= set(cols)
    assert "coordination_number" not in cols
    row1, row2 = dict(zip(cols, first.split(","))), dict(zip(cols, second.split(",")))
    assert float(row1["initial_stiffness_N_per_m"]) == 123.0 and float(row1["yield_force_N"]) == 0.05
    assert row2["solid_fraction"] == "nan"
