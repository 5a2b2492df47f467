"""The bag scene's set-up: the annulus bead packer, the skin mesh and the LIGGGHTS data file."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

from jamrod.case import bag_mesh, bag_packing, data_file, packing
from postproc import names, packing_stats

RB = 0.002                  # bead radius (m)
RI, RO = 0.0055, 0.030      # annulus (m): a multi-layer sleeve, about 6 bead diameters thick


def _length_for(n: int, fraction: float, spread: float) -> float:
    """Annulus length holding n beads at `fraction`: E[r^3] = rb^3 (1 + s^2) for r uniform in rb (1 +- s)."""
    bead = 4.0 / 3.0 * math.pi * RB ** 3 * (1.0 + spread ** 2)
    return n * bead / fraction / (math.pi * (RO ** 2 - RI ** 2))


def test_packer_1e5_beads_no_overlap_in_annulus_at_the_fraction():
    """1e5 beads at 0.55, +-10 % sizes, within 60 s: every overlap < 1e-3 r_b (the packer's
    tolerance), checked by an independent pair search (nearest-neighbour bound, not the packer's
    Verlet list); solid fraction within 1 % of the request (the count is set to one bead's volume);
    radii in r_b (1 +- 0.1) with mean r_b and std 0.1 r_b / sqrt(3) (a uniform distribution's)
    within 2 % (sampling error of 1e5 draws is ~0.3 %); every bead inside the annulus (to 1e-12 r_b,
    the rounding of the projection)."""
    spread, fraction = 0.1, 0.55
    length = _length_for(100_000, fraction, spread)
    t0 = time.perf_counter()
    x, r = bag_packing.pack_annulus(length, RI, RO, RB, size_spread=spread, solid_fraction=fraction, seed=7)
    elapsed = time.perf_counter() - t0
    assert elapsed < 60.0, f"packing 1e5 beads took {elapsed:.1f} s"
    assert abs(len(r) - 100_000) < 1000
    stats = bag_packing.check_packing(x, r, length, RI, RO)
    assert stats["max_overlap"] < 1e-3 * RB
    assert abs(stats["solid_fraction"] / fraction - 1.0) < 0.01
    assert stats["wall_violation"] <= 1e-12 * RB
    assert r.min() >= RB * (1 - spread) and r.max() <= RB * (1 + spread)
    assert abs(r.mean() / RB - 1.0) < 0.02
    assert abs(r.std() / (spread * RB / math.sqrt(3.0)) - 1.0) < 0.02
    rho = np.hypot(x[:, 1], x[:, 2])
    assert np.all(rho - r >= RI - 1e-12 * RB) and np.all(rho + r <= RO + 1e-12 * RB)
    assert np.all(x[:, 0] - r >= -1e-12 * RB) and np.all(x[:, 0] + r <= length + 1e-12 * RB)


def test_packer_deterministic_per_seed_and_axial_window():
    """The same seed gives the same packing bit for bit, another seed another one; x0/x1 bound the beads."""
    args = dict(length=0.2, inner_radius=RI, outer_radius=0.015, bead_radius=RB, size_spread=0.2,
                solid_fraction=0.5, x0=0.05, x1=0.09)
    a = bag_packing.pack_annulus(seed=3, **args)
    b = bag_packing.pack_annulus(seed=3, **args)
    c = bag_packing.pack_annulus(seed=4, **args)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[1][: len(c[1])], c[1][: len(a[1])])
    assert np.all(a[0][:, 0] - a[1] >= 0.05) and np.all(a[0][:, 0] + a[1] <= 0.09)


def test_impossible_fractions_raise():
    """0.8 exceeds the densest sphere packing pi/sqrt(18) = 0.7405: refused at once. 0.68 exceeds
    random close packing (~0.64): the relaxation gives up after max_iter with the overlap reached.
    0.55 in an annulus 1.44 bead diameters wide exceeds what its walls allow (a monolayer, ~0.44)."""
    with pytest.raises(bag_packing.PackingError, match="densest.*lower solid_fraction"):
        bag_packing.pack_annulus(0.1, RI, RO, RB, solid_fraction=0.8)
    with pytest.raises(bag_packing.PackingError, match="largest overlap .* lower solid_fraction"):
        bag_packing.pack_annulus(0.02, RI, RO, RB, size_spread=0.1, solid_fraction=0.68, max_iter=200)
    # Jammed: the largest overlap stops dropping, so the relaxation ends long before max_iter.
    with pytest.raises(bag_packing.PackingError, match=r"1\.4\d mean bead diameters wide") as err:
        bag_packing.pack_annulus(0.15, 0.0055, 0.017, 0.004, size_spread=0.1, solid_fraction=0.55, max_iter=3000)
    iterations = int(str(err.value).split(" not relaxed after ")[1].split()[0])
    assert iterations < 3000
    with pytest.raises(bag_packing.PackingError, match="thinner than the largest bead"):
        bag_packing.pack_annulus(0.1, 0.005, 0.008, RB)


def _brute_gaps(x, r):
    d = np.linalg.norm(x[:, None] - x[None], axis=-1) - r[:, None] - r[None]
    return d[np.triu_indices(len(x), 1)]


def test_coordination_number_and_min_gap_against_brute_force():
    """On 500 beads, packing_stats (k-d tree) against the O(N^2) pair count: exact (same pairs)."""
    length = _length_for(500, 0.5, 0.1)
    x, r = bag_packing.pack_annulus(length, RI, RO, RB, size_spread=0.1, solid_fraction=0.5, seed=1)
    gaps = _brute_gaps(x, r)
    for tol in (0.0, 0.02 * RB, 0.2 * RB):
        assert packing_stats.coordination_number(x, r, tol) == 2.0 * np.sum(gaps < tol) / len(x)
    assert packing_stats.min_gap(x, r) == pytest.approx(gaps.min(), rel=1e-12, abs=1e-15)
    # A random gas (no packing) where the nearest centre is not the smallest gap: sizes 1..10.
    rng = np.random.default_rng(0)
    xg, rg = rng.random((500, 3)), rng.uniform(0.001, 0.01, 500)
    assert packing_stats.min_gap(xg, rg) == pytest.approx(_brute_gaps(xg, rg).min(), rel=1e-12)


def test_solid_fraction_in_cylinder_counts_centres():
    """Two beads of radius 1 in a unit-free cylinder R = 10, x 0..10 (one centre outside): 4/3 pi / (1000 pi)."""
    x = np.array([[5.0, 3.0, 0.0], [11.0, 0.0, 0.0]])
    assert packing_stats.solid_fraction_in_cylinder(x, [1.0, 1.0], 0.0, 10.0, 10.0) == pytest.approx(
        4.0 / 3.0 / 1000.0, rel=1e-14)


# ---- skin mesh -------------------------------------------------------------------------------

MESHES = [(0.15, 0.02, 0.004), (0.5, 0.017, 0.003), (0.02, 0.01, 0.004)]


def _antiprism_stack(mesh):
    """(volume, surface area) of the exact polyhedron: n_rings - 1 antiprism bands between regular
    n-gons of circumradius R turned by pi/n, plus two flat n-gon ends. Band volume by the
    prismatoid formula h/6 (A_1 + A_2 + 4 A_mid), exact for antiprisms; A_mid is the regular
    2n-gon through the lateral edges' midpoints (circumradius R cos(pi/2n)). Each band is 2n
    isosceles triangles, base 2 R sin(pi/n), height sqrt(h^2 + R^2 (1 - cos(pi/n))^2), h the
    band's own height (the skin's triangles only: septa are left out)."""
    n, R = mesh.n_theta, mesh.radius
    h = np.diff(mesh.ring_x)
    a_ngon = 0.5 * n * R ** 2 * math.sin(2 * math.pi / n)
    a_mid = n * (R * math.cos(math.pi / (2 * n))) ** 2 * math.sin(math.pi / n)
    volume = h.sum() / 6.0 * (2 * a_ngon + 4 * a_mid)
    tri = R * math.sin(math.pi / n) * np.hypot(h, R * (1 - math.cos(math.pi / n)))
    return volume, float(np.sum(2 * n * tri)) + 2 * a_ngon, a_ngon


@pytest.mark.parametrize("length,radius,spacing", MESHES)
def test_mesh_closed_oriented_volume_area(length, radius, spacing):
    """Every edge in exactly two triangles, once each way (a closed, consistently oriented
    surface), V - E + F = 2 (a sphere's Euler characteristic); the signed volume
    sum x1 . (x2 x x3) / 6 equals the antiprism stack's exactly (1e-12, rounding) and lies
    between the inscribed n-gon prism's A_n L and the cylinder's pi R^2 L (the faceting error);
    lumped areas sum to the analytic surface area (1e-12); the flat ends add up to the n-gon's
    area, so no end triangle folds over another."""
    m = bag_mesh.bag_mesh(length, radius, spacing)
    t = m.triangles
    directed = t[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    undirected, counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert np.all(counts == 2)
    assert len(np.unique(directed, axis=0)) == len(directed)
    assert len(m.nodes) - len(undirected) + len(t) == 2
    p = m.nodes[t]
    volume = np.sum(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2]))) / 6.0
    v_exact, area_exact, a_ngon = _antiprism_stack(m)
    assert volume == pytest.approx(v_exact, rel=1e-12)
    assert a_ngon * length < volume < math.pi * radius ** 2 * length
    assert m.lumped_areas().sum() == pytest.approx(area_exact, rel=1e-12)
    assert np.all(m.lumped_areas() > 0)
    for x_end in (0.0, length):
        on_end = np.all(p[:, :, 0] == x_end, axis=1)
        assert m.triangle_areas()[on_end].sum() == pytest.approx(a_ngon, rel=1e-12)


def test_mesh_with_septa():
    """Two septa: the skin alone still closes (every skin edge in two skin triangles, opposite
    ways) with the antiprism stack's volume and area (1e-12); a ring lies on each septum; each
    septum's inner edges lie in two septum triangles (opposite ways) and its rim edges in one
    septum and two skin triangles; a septum covers its n-gon exactly once (area to 1e-12, every
    normal +x); the chamber x < x_1 (skin triangles on that side plus the first septum, whose
    normal points out of it) encloses the stack's volume for length x_1; septum nodes are "skin"."""
    L, R, a, septa = 0.12, 0.015, 0.003, [0.04, 0.0755]
    m = bag_mesh.bag_mesh(L, R, a, septa=septa)
    skin_t = m.triangles[m.kinds == "skin"]
    directed = skin_t[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    _, counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert np.all(counts == 2) and len(np.unique(directed, axis=0)) == len(directed)
    p = m.nodes[skin_t]
    volume = np.sum(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2]))) / 6.0
    v_exact, area_exact, a_ngon = _antiprism_stack(m)
    assert volume == pytest.approx(v_exact, rel=1e-12)
    assert m.triangle_areas()[m.kinds == "skin"].sum() == pytest.approx(area_exact, rel=1e-12)
    skin_edges = {tuple(e) for e in np.sort(directed, axis=1).tolist()}
    for x_s in septa:
        assert x_s in m.ring_x
        on = (m.kinds == "septum") & np.all(m.nodes[m.triangles][:, :, 0] == x_s, axis=1)
        st = m.triangles[on]
        assert m.triangle_areas()[on].sum() == pytest.approx(a_ngon, rel=1e-12)
        assert np.all(m.normals()[on][:, 0] > 0)
        sd = st[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        keys, counts = np.unique(np.sort(sd, axis=1), axis=0, return_counts=True)
        assert len(np.unique(sd, axis=0)) == len(sd)
        rim = keys[counts == 1]
        assert len(rim) == m.n_theta and all(tuple(e) in skin_edges for e in rim.tolist())
        assert set(counts) == {1, 2}
        inner = np.unique(st)
        assert set(m.roles[inner]) == {"skin"}
    pt = m.nodes[m.triangles]
    on_a_septum = np.zeros(len(pt), dtype=bool)
    for x_s in septa:
        on_a_septum |= np.all(pt[:, :, 0] == x_s, axis=1)
    assert np.array_equal(m.kinds == "septum", on_a_septum)  # every septum triangle flat on a septum
    first = ((m.kinds == "skin") & (pt[:, :, 0].mean(axis=1) < septa[0])) | \
        ((m.kinds == "septum") & np.all(pt[:, :, 0] == septa[0], axis=1))
    q = pt[first]
    chamber = np.sum(np.einsum("ij,ij->i", q[:, 0], np.cross(q[:, 1], q[:, 2]))) / 6.0
    assert chamber == pytest.approx(v_exact * septa[0] / L, rel=1e-12)
    with pytest.raises(bag_mesh.MeshError, match="septum at x = 0.119"):
        bag_mesh.bag_mesh(L, R, a, septa=[0.119])


def _winding_numbers(mesh, points):
    """Winding number of the closed mesh about each point: sum of the triangles' signed solid
    angles / 4 pi (van Oosterom and Strackee 1983, IEEE Trans. Biomed. Eng. 30, 125); 1 inside
    an outward-oriented surface, 0 outside."""
    tri = mesh.nodes[mesh.triangles]
    out = np.empty(len(points))
    for k, q in enumerate(points):
        a, b, c = (tri[:, i] - q for i in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        num = np.einsum("ij,ij->i", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", a, c) * lb
               + np.einsum("ij,ij->i", b, c) * la)
        out[k] = np.sum(2.0 * np.arctan2(num, den)) / (4.0 * math.pi)
    return out


def test_every_triangle_normal_points_out():
    """For every triangle, the point a small step (1e-4 spacing) along (x2-x1)x(x3-x1) from its
    centroid is outside the bag (winding number 0) and the point a step against it inside (1),
    to 1e-9 (rounding of the solid-angle sum)."""
    m = bag_mesh.bag_mesh(0.03, 0.01, 0.004)
    n = m.normals()
    n /= np.linalg.norm(n, axis=1)[:, None]
    c = m.nodes[m.triangles].mean(axis=1)
    step = 1e-4 * m.spacing
    assert np.all(np.abs(_winding_numbers(m, c + step * n)) < 1e-9)
    assert np.all(np.abs(_winding_numbers(m, c - step * n) - 1.0) < 1e-9)


def test_mesh_roles_holes_and_file():
    """Roles: "base" exactly the nodes at x = 0 (end ring + disc), "cap" those at x = L, "skin" the
    rest, all on the cylinder; the widest hole (largest circumradius) holds a bead of r_b when
    below r_b + node_radius, else MeshError; the file round-trips with tags from first_tag."""
    L, R, a = 0.1, 0.017, 0.003
    m = bag_mesh.bag_mesh(L, R, a, bead_radius=RB)
    assert m.node_radius == 0.5 * a
    x = m.nodes[:, 0]
    assert set(m.roles) == {"skin", "base", "cap"}
    assert np.array_equal(m.roles == "base", x == 0.0)
    assert np.array_equal(m.roles == "cap", x == L)
    skin = m.roles == "skin"
    assert np.allclose(np.hypot(m.nodes[skin, 1], m.nodes[skin, 2]), R, rtol=1e-12)
    assert np.sum((m.roles == "base") & np.isclose(np.hypot(m.nodes[:, 1], m.nodes[:, 2]), R)) == m.n_theta
    assert set(m.kinds) == {"skin"}
    ranges = bag_mesh.role_ranges(m, first_tag=11)
    for role, (lo, hi) in ranges.items():  # each role one contiguous ID range, in the order skin, base, cap
        assert np.array_equal(np.flatnonzero(m.roles == role), np.arange(lo - 11, hi - 11 + 1))
    assert ranges["skin"][0] == 11 and ranges["base"][0] == ranges["skin"][1] + 1
    assert ranges["cap"][0] == ranges["base"][1] + 1 and ranges["cap"][1] == 10 + len(m.nodes)
    hole = m.circumradii().max()
    assert a / math.sqrt(3) <= hole < RB + m.node_radius
    with pytest.raises(bag_mesh.MeshError, match="a bead could pass"):
        bag_mesh.bag_mesh(L, R, a, node_radius=0.5 * a, bead_radius=hole - 0.5 * a)


def test_mesh_file_format_round_trip(tmp_path):
    m = bag_mesh.bag_mesh(0.05, 0.01, 0.003)
    path = bag_mesh.write_mesh(tmp_path / "bag.mesh", m, first_tag=101, description="test bag")
    lines = path.read_text().splitlines()
    assert lines[:4] == ["# jamrod membrane mesh: test bag", f"nodes {len(m.nodes)}",
                         f"triangles {len(m.triangles)}", "Nodes"]
    assert lines[4 + len(m.nodes)] == "Triangles"
    tags, roles, tri, kinds = bag_mesh.read_mesh(path)
    assert np.array_equal(tags, 101 + np.arange(len(m.nodes)))
    assert list(roles) == list(m.roles) and list(kinds) == list(m.kinds)
    assert np.array_equal(tri, m.triangles + 101)


# ---- data file read by LIGGGHTS -------------------------------------------------------------

READ_DECK = """units si
atom_style sphere
atom_modify map array sort 0 0.0
neighbor 0.001 bin
boundary f f f
read_data data.bag
dump d all custom 1 dump.atoms id type radius mass x y z
dump_modify d sort id format "%d %d %.17g %.17g %.17g %.17g %.17g"
run 0
"""


@pytest.mark.liggghts
def test_data_file_read_by_liggghts(tmp_path, run_deck):
    """LIGGGHTS reads the bag scene's data file: IDs in the order core, beads, skin; types 1, 2, 4;
    radii, masses and positions in its dump equal the intended ones to 1e-9 relative (17 digits
    written; 1e-9 leaves room for the dump's own formatting). Intended masses from their
    definitions: core rho_c pi r_c^2 dx, bead rho_b 4/3 pi r^3, skin node rho_s t A_node, and the
    skin's total rho_s t x the analytic surface area."""
    L, rc, n_core = 0.08, 0.005, 17
    core = packing.core_positions(n_core, L)
    beads, rb = bag_packing.pack_annulus(L, RI, 0.015, RB, size_spread=0.1, solid_fraction=0.45, seed=2)
    mesh = bag_mesh.bag_mesh(L, 0.017, 0.003, bead_radius=RB)
    rho_c, rho_b, rho_s, t_s = 1100.0, 2500.0, 1200.0, 5e-4
    atoms = data_file.bag_scene_atoms(core, rc, rho_c, beads, rb, rho_b, mesh, rho_s, t_s)
    folder = tmp_path / "liggghts"
    folder.mkdir()
    data_file.write_data(folder / "data.bag", atoms)
    res = run_deck(READ_DECK.replace("read_data data.bag", f"read_data {folder / 'data.bag'}"))
    dump = np.loadtxt(res.path("dump.atoms"), skiprows=9)
    n_b, n_m = len(beads), len(mesh.nodes)
    assert len(dump) == n_core + n_b + n_m
    assert np.array_equal(dump[:, 0], np.arange(1, len(dump) + 1))
    assert np.array_equal(dump[:, 1], [names.CORE_TYPE] * n_core + [names.BEAD_TYPE] * n_b
                          + [names.MEMBRANE_TYPE] * n_m)
    radius = np.concatenate([np.full(n_core, rc), rb, np.full(n_m, mesh.node_radius)])
    dx = L / (n_core - 1)
    mass = np.concatenate([np.full(n_core, rho_c * math.pi * rc ** 2 * dx), rho_b * 4 / 3 * math.pi * rb ** 3,
                           rho_s * t_s * mesh.lumped_areas()])
    assert np.allclose(dump[:, 2], radius, rtol=1e-9, atol=0)
    assert np.allclose(dump[:, 3], mass, rtol=1e-9, atol=0)
    positions = np.concatenate([core, beads, mesh.nodes])
    assert np.allclose(dump[:, 4:7], positions, rtol=0, atol=1e-9 * L)
    _, area, _ = _antiprism_stack(mesh)
    assert dump[-n_m:, 3].sum() == pytest.approx(rho_s * t_s * area, rel=1e-9)


BAG_DECK = """units si
atom_style sphere
atom_modify map array sort 0 0.0
neighbor 0.001 bin
boundary f f f
communicate single vel yes
read_data DATA
group bag type 4
fix bag bag membrane/bag mesh MESH youngs 1.0e6 thickness 3.0e-4 poisson 0.49 pressure 1000.0 level 1.0 tip_cap free
variable e equal f_bag
variable capf equal f_bag[2]
variable ntri equal f_bag[4]
thermo_style custom step v_e v_capf v_ntri
run 0
print "RESULT ${e} ${capf} ${ntri}"
"""


@pytest.mark.liggghts
@pytest.mark.parametrize("septa", [[], [0.03]])
def test_mesh_and_data_read_by_fix_membrane_bag(tmp_path, run_deck, septa):
    """fix membrane/bag reads the data and mesh files (closed skin, septum rim on the skin, outward
    volume > 0, every tag an atom) and reports, at the reference state: zero elastic energy (to
    1e-20 J, rounding); its elastic triangles = those with a "skin" node plus the septa (exact);
    and the vacuum's force on the cap along x = -P sum over triangles of (cap nodes in it / 3) x
    (its A n)_x, the follower pressure's nodal share computed here from the mesh (1e-9)."""
    L, P = 0.06, 1000.0
    core = packing.core_positions(13, L)
    beads, rb = bag_packing.pack_annulus(L, RI, 0.015, RB, size_spread=0.1, solid_fraction=0.45, seed=1)
    mesh = bag_mesh.bag_mesh(L, 0.0165, 0.003, bead_radius=RB, septa=septa)
    atoms = data_file.bag_scene_atoms(core, 0.005, 1100.0, beads, rb, 2500.0, mesh, 930.0, 3e-4)
    data_file.write_data(tmp_path / "data.bag", atoms)
    bag_mesh.write_mesh(tmp_path / "bag.mesh", mesh, first_tag=len(core) + len(beads) + 1)
    res = run_deck(BAG_DECK.replace("DATA", str(tmp_path / "data.bag")).replace("MESH", str(tmp_path / "bag.mesh")))
    line = [ln for ln in res.log.splitlines() if ln.startswith("RESULT")][-1]
    energy, cap_force, n_elastic = (float(v) for v in line.split()[1:])
    assert abs(energy) < 1e-20
    roles = mesh.roles[mesh.triangles]
    assert n_elastic == np.sum((roles == "skin").any(axis=1) & (mesh.kinds == "skin")) + np.sum(mesh.kinds == "septum")
    share = (roles == "cap").sum(axis=1) / 3.0
    assert cap_force == pytest.approx(-P * np.sum(share * 0.5 * mesh.normals()[:, 0]), rel=1e-9)


def test_write_data_refuses_atoms_outside_the_box(tmp_path):
    atoms = data_file.make_atoms(2, 0.004, 2500.0, [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    with pytest.raises(ValueError, match="atom 2 .* outside the box"):
        data_file.write_data(tmp_path / "d", atoms, box=np.array([[-0.01, 0.05], [-0.01, 0.01], [-0.01, 0.01]]))
