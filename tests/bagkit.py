"""Small bags for the fix membrane/bag tests: meshes, data files and deck fragments.

A bag is a closed triangulated surface whose nodes are sphere atoms of type 4. The
generators return a `Bag`: node positions and roles (skin, base, cap, "disc K"), triangles as atom-ID
triples ordered so that (x2 - x1) x (x3 - x1) points out, and the kind of each triangle.
`write_bag` writes the LIGGGHTS data file and the mesh file the fix reads (format in
src/fix_membrane_bag.h). Optional core atoms (type 1) take the IDs 1..n_core, before the
bag's nodes: the fix rides the cap on the two highest core IDs. SI units.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

BAG_TYPE = 4
CORE_TYPE = 1


@dataclass
class Bag:
    x: np.ndarray                 # (n, 3) node positions (m)
    role: list                    # per node: "skin" | "base" | "cap" | "disc K" (K a core atom ID)
    tri: np.ndarray               # (m, 3) node indices (0-based), outward order
    kind: list = field(default_factory=list)  # per triangle: "skin" | "septum"
    first_tag: int = 1            # atom ID of node 0

    def tags(self, role: str) -> np.ndarray:
        """Atom IDs of the nodes of `role` ("disc": every disc node, whatever its K)."""
        match = (lambda r: r.startswith("disc ")) if role == "disc" else (lambda r: r == role)
        return np.array([self.first_tag + i for i, r in enumerate(self.role) if match(r)], dtype=int)

    def areas(self) -> np.ndarray:
        a, b, c = (self.x[self.tri[:, k]] for k in range(3))
        return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def _orient_out(x: np.ndarray, tri: np.ndarray, centre) -> np.ndarray:
    """Reorder each triangle so its normal points away from `centre` (a convex bag)."""
    tri = tri.copy()
    a, b, c = (x[tri[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    inward = np.einsum("ij,ij->i", n, (a + b + c) / 3.0 - np.asarray(centre)) < 0.0
    tri[inward, 1], tri[inward, 2] = tri[inward, 2].copy(), tri[inward, 1].copy()
    return tri


def cylinder(radius: float, length: float, n_theta: int, n_seg: int, x0: float = 0.0,
             cap: str = "cap", base: str = "base", septum_ring: int | None = None,
             septum_disc: int | None = None, septum_inner: float = 0.5) -> Bag:
    """Closed cylinder along +x from x0 to x0 + length, flat end discs.

    Rings k = 0..n_seg of n_theta nodes at x0 + k length/n_seg; ring 0 and the base disc's
    centre are `base`, ring n_seg and the tip disc's centre are `cap` (or `skin` with
    cap="skin"), the rings between are `skin`. Each quad is split along the same diagonal;
    each end disc is a fan from its centre. Node order: skin rings, base ring + centre, cap
    ring + centre (so each role's atom IDs are contiguous).

    septum_ring: a flat septum (kind "septum", normals +x) on that ring, a fan from a skin
    centre node. With septum_disc = K (a core atom ID) the septum is a rigid disc on core node
    K instead: an inner ring of n_theta nodes at radius septum_inner R (turned by half a step)
    and the centre, role "disc K", appended after the cap; the strip between the rim (skin)
    and the inner ring glues the disc to the skin.
    """
    th = 2.0 * math.pi * np.arange(n_theta) / n_theta
    pts, role, ring_index = [], [], {}

    def add_ring(k, r):
        ring_index[k] = len(pts)
        for t in th:
            pts.append((x0 + k * length / n_seg, radius * math.cos(t), radius * math.sin(t)))
            role.append(r)

    for k in range(1, n_seg):
        add_ring(k, "skin")
    septum_centre = len(pts)
    if septum_ring is not None and septum_disc is None:
        pts.append((x0 + septum_ring * length / n_seg, 0.0, 0.0))
        role.append("skin")
    add_ring(0, base)
    base_centre = len(pts)
    pts.append((x0, 0.0, 0.0))
    role.append(base)
    add_ring(n_seg, cap)
    tip_centre = len(pts)
    pts.append((x0 + length, 0.0, 0.0))
    role.append(cap)
    if septum_disc is not None:
        xs = x0 + septum_ring * length / n_seg
        inner = len(pts)
        for t in th + math.pi / n_theta:
            pts.append((xs, septum_inner * radius * math.cos(t), septum_inner * radius * math.sin(t)))
            role.append(f"disc {septum_disc}")
        septum_centre = len(pts)
        pts.append((xs, 0.0, 0.0))
        role.append(f"disc {septum_disc}")
    tris = []
    for k in range(n_seg):
        a0, b0 = ring_index[k], ring_index[k + 1]
        for j in range(n_theta):
            j1 = (j + 1) % n_theta
            tris.append((a0 + j, b0 + j, b0 + j1))
            tris.append((a0 + j, b0 + j1, a0 + j1))
    for j in range(n_theta):
        j1 = (j + 1) % n_theta
        tris.append((base_centre, ring_index[0] + j, ring_index[0] + j1))
        tris.append((tip_centre, ring_index[n_seg] + j, ring_index[n_seg] + j1))
    x = np.array(pts, dtype=float)
    tri = _orient_out(x, np.array(tris, dtype=int), (x0 + 0.5 * length, 0.0, 0.0))
    kind = ["skin"] * len(tri)
    if septum_ring is not None:
        rim = ring_index[septum_ring]
        if septum_disc is None:
            sep = [(septum_centre, rim + j, rim + (j + 1) % n_theta) for j in range(n_theta)]
        else:  # strip rim -> inner ring (inner j between rim j and j+1), then the fan
            sep = []
            for j in range(n_theta):
                j1 = (j + 1) % n_theta
                sep += [(rim + j, rim + j1, inner + j), (rim + j1, inner + j1, inner + j),
                        (septum_centre, inner + j, inner + j1)]
        sep = np.array(sep, dtype=int)
        sep = _orient_out(x, sep, (x0 + septum_ring * length / n_seg - 1.0, 0.0, 0.0))  # normals +x
        tri = np.vstack([tri, sep])
        kind += ["septum"] * len(sep)
    return Bag(x=x, role=role, tri=tri, kind=kind)


def tetrahedron(size: float = 0.01) -> Bag:
    """Four skin nodes, four triangles: the smallest closed bag."""
    x = size * np.array([[0.0, 0.0, 0.0], [1.0, 0.1, 0.0], [0.2, 1.0, 0.1], [0.3, 0.2, 0.9]])
    tri = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    tri = _orient_out(x, tri, x.mean(axis=0))
    return Bag(x=x, role=["skin"] * 4, tri=tri, kind=["skin"] * 4)


def node_masses(bag: Bag, density: float, thickness: float) -> np.ndarray:
    """Lumped masses (kg): a third of each adjacent triangle's area times density and thickness."""
    m = np.zeros(len(bag.x))
    for t, a in zip(bag.tri, bag.areas()):
        m[t] += density * thickness * a / 3.0
    return m


def mesh_text(bag: Bag, comment: str = "test bag") -> str:
    lines = [f"# {comment}", f"nodes {len(bag.x)}", f"triangles {len(bag.tri)}", "Nodes"]
    lines += [f"{bag.first_tag + i} {r}" for i, r in enumerate(bag.role)]
    lines.append("Triangles")
    lines += [f"{a + bag.first_tag} {b + bag.first_tag} {c + bag.first_tag} {k}"
              for (a, b, c), k in zip(bag.tri, bag.kind)]
    return "\n".join(lines) + "\n"


def write_bag(folder, bag: Bag, density: float, thickness: float, node_diameter: float,
              core=None, core_diameter: float = 0.004, core_mass: float = 1e-3,
              margin: float = 0.01, name: str = "bag") -> dict:
    """Write NAME.data (4 atom types; core type 1 with IDs 1..n_core, bag type 4) and NAME.mesh.

    `core`: (n_core, 3) positions of core atoms or None. Returns the atom IDs of each role
    ("skin", "base", "cap", "disc": (first, last)) and the box.
    """
    folder = Path(folder)
    core = np.zeros((0, 3)) if core is None else np.asarray(core, dtype=float)
    bag.first_tag = len(core) + 1
    masses = node_masses(bag, density, thickness)
    vol = math.pi / 6.0 * node_diameter**3
    allx = np.vstack([core, bag.x]) if len(core) else bag.x
    lo, hi = allx.min(axis=0) - margin, allx.max(axis=0) + margin
    lines = ["LIGGGHTS data file: membrane/bag test", "", f"{len(core) + len(bag.x)} atoms", "4 atom types",
             f"{lo[0]:.17g} {hi[0]:.17g} xlo xhi", f"{lo[1]:.17g} {hi[1]:.17g} ylo yhi",
             f"{lo[2]:.17g} {hi[2]:.17g} zlo zhi", "", "Atoms", ""]
    core_vol = math.pi / 6.0 * core_diameter**3
    for i, p in enumerate(core):
        lines.append(f"{i + 1} {CORE_TYPE} {core_diameter:.17g} {core_mass / core_vol:.17g} "
                     f"{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}")
    for i, p in enumerate(bag.x):
        lines.append(f"{bag.first_tag + i} {BAG_TYPE} {node_diameter:.17g} {masses[i] / vol:.17g} "
                     f"{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}")
    (folder / f"{name}.data").write_text("\n".join(lines) + "\n")
    (folder / f"{name}.mesh").write_text(mesh_text(bag))
    ranges = {}
    for r in ("skin", "base", "cap", "disc"):
        t = bag.tags(r)
        if len(t):
            assert np.all(np.diff(t) == 1), f"{r} IDs not contiguous"
            ranges[r] = (int(t[0]), int(t[-1]))
    return {"ranges": ranges, "masses": masses, "box": (lo, hi)}


def head(data: str = "bag.data", dt: float = 1e-5, processors: str = "", neighbor: float = 0.001) -> str:
    """Units, atom style, read_data, neighbour settings (no pair style: the bag's nodes
    interact only through the fix), bag and role groups."""
    lines = ["units si", "atom_style sphere", "atom_modify map array sort 0 0", "boundary f f f",
             "newton off", "communicate single vel yes"]
    if processors:
        lines.append(processors)
    lines += [f"read_data {data}", f"neighbor {neighbor} bin",
              f"neigh_modify delay 0 exclude type {BAG_TYPE} {BAG_TYPE}", f"timestep {dt:.17g}",
              f"group bag type {BAG_TYPE}"]
    return "\n".join(lines) + "\n"


def role_groups(ranges: dict) -> str:
    return "".join(f"group {r} id <> {a} {b}\n" for r, (a, b) in ranges.items())


def thermo_table(log: str, index: int = -1) -> np.ndarray:
    """Rows of the index-th thermo table of a log (numbers only, as printed)."""
    tables, rows, inside = [], None, False
    for line in log.splitlines():
        w = line.split()
        if w and w[0] == "Step":
            rows, inside = [], True
            continue
        if inside and line.startswith("Loop time"):
            tables.append(np.array(rows))
            inside = False
            continue
        if inside:
            try:
                rows.append([float(v) for v in w])
            except ValueError:
                pass
    if inside and rows:
        tables.append(np.array(rows))
    return tables[index]


def last_frame(path) -> dict:
    """Last frame of a custom dump `id x y z ...`: {id: row of floats}, sorted by id."""
    text = Path(path).read_text().splitlines()
    starts = [i for i, l in enumerate(text) if l.startswith("ITEM: TIMESTEP")]
    s = starts[-1]
    n = int(text[s + 3])
    cols = text[s + 8].split()[2:]
    rows = np.array([[float(v) for v in l.split()] for l in text[s + 9:s + 9 + n]])
    rows = rows[np.argsort(rows[:, 0])]
    return {"cols": cols, "data": rows}


def svk_forces(x0: np.ndarray, x: np.ndarray, tri: np.ndarray, youngs: float, thickness: float,
               poisson: float) -> np.ndarray:
    """Nodal forces -dW/dx of plane-stress St Venant-Kirchhoff constant-strain triangles, formed in numpy
    from each triangle's deformation gradient (a second implementation of the skin's law, fix
    membrane/bag's header): F = [e1 e2] Dm^-1 in the reference triangle's own plane, E = (F^T F - I)/2,
    S = lambda tr(E) I + 2 mu E, dW/d[e1 e2] = A0 t F S Dm^-T; node 2 takes minus its first column, node 3
    minus its second, node 1 their sum. tri: (m, 3) indices into x0 and x (only triangles that carry energy)."""
    lam, mu = youngs * poisson / (1 - poisson ** 2), youngs / (2 * (1 + poisson))
    A, B, C = (x0[tri[:, k]] for k in range(3))
    E1, E2 = B - A, C - A
    n = np.cross(E1, E2)
    twice_area = np.linalg.norm(n, axis=1)
    u = E1 / np.linalg.norm(E1, axis=1)[:, None]
    w = np.cross(n / twice_area[:, None], u)
    dot = lambda p, q: np.einsum("ij,ij->i", p, q)  # noqa: E731
    Dm = np.stack([np.stack([dot(E1, u), dot(E2, u)], axis=1), np.stack([dot(E1, w), dot(E2, w)], axis=1)], axis=1)
    Dinv = np.linalg.inv(Dm)
    a, b, c = (x[tri[:, k]] for k in range(3))
    F = np.stack([b - a, c - a], axis=2) @ Dinv
    E = 0.5 * (np.transpose(F, (0, 2, 1)) @ F - np.eye(2))
    S = lam * (E[:, 0, 0] + E[:, 1, 1])[:, None, None] * np.eye(2) + 2 * mu * E
    G = (0.5 * twice_area * thickness)[:, None, None] * (F @ S @ np.transpose(Dinv, (0, 2, 1)))
    f = np.zeros_like(x)
    np.add.at(f, tri[:, 1], -G[:, :, 0])
    np.add.at(f, tri[:, 2], -G[:, :, 1])
    np.add.at(f, tri[:, 0], G[:, :, 0] + G[:, :, 1])
    return f


def pressure_forces(x: np.ndarray, tri: np.ndarray, pressure: float) -> np.ndarray:
    """Follower pressure -p A n per triangle (A n = (x2 - x1) x (x3 - x1) / 2), a third on each node."""
    a, b, c = (x[tri[:, k]] for k in range(3))
    per_node = -pressure * 0.5 * np.cross(b - a, c - a) / 3.0
    f = np.zeros_like(x)
    for k in range(3):
        np.add.at(f, tri[:, k], per_node)
    return f


def middle_third_cauchy_stress(x0: np.ndarray, x: np.ndarray, tri: np.ndarray, youngs: float, thickness: float,
                               poisson: float) -> tuple[float, float]:
    """Mean hoop and axial Cauchy stress (Pa) of the triangles whose current centroid lies in the middle third
    of the nodes' reference x-range, as fix membrane/bag defines its outputs [5] and [6], formed with numpy:
    sigma = F S F^T / (J lambda3), J = A / A0, lambda3 = sqrt(1 - 2 nu/(1 - nu) tr E) (plane stress), hoop
    along (0, -z, y)/r at the centroid. tri: the triangles with a skin node (septa excluded)."""
    lam, mu = youngs * poisson / (1 - poisson ** 2), youngs / (2 * (1 + poisson))
    A, B, C = (x0[tri[:, k]] for k in range(3))
    E1, E2 = B - A, C - A
    n = np.cross(E1, E2)
    twice_area0 = np.linalg.norm(n, axis=1)
    u = E1 / np.linalg.norm(E1, axis=1)[:, None]
    w = np.cross(n / twice_area0[:, None], u)
    dot = lambda p, q: np.einsum("ij,ij->i", p, q)  # noqa: E731
    Dm = np.stack([np.stack([dot(E1, u), dot(E2, u)], axis=1), np.stack([dot(E1, w), dot(E2, w)], axis=1)], axis=1)
    a, b, c = (x[tri[:, k]] for k in range(3))
    F = np.stack([b - a, c - a], axis=2) @ np.linalg.inv(Dm)
    E = 0.5 * (np.transpose(F, (0, 2, 1)) @ F - np.eye(2))
    trE = E[:, 0, 0] + E[:, 1, 1]
    S = lam * trE[:, None, None] * np.eye(2) + 2 * mu * E
    J = np.linalg.norm(np.cross(b - a, c - a), axis=1) / twice_area0
    lambda3 = np.sqrt(np.maximum(1e-12, 1.0 - 2.0 * poisson / (1.0 - poisson) * trE))
    centroid = (a + b + c) / 3.0
    lo, hi = x0[:, 0].min(), x0[:, 0].max()
    third = (hi - lo) / 3.0
    r = np.hypot(centroid[:, 1], centroid[:, 2])
    mid = (centroid[:, 0] >= lo + third) & (centroid[:, 0] <= hi - third) & (r > 0)
    e_theta = np.stack([np.zeros_like(r), -centroid[:, 2] / r, centroid[:, 1] / r], axis=1)
    e_x = np.tile([1.0, 0.0, 0.0], (len(r), 1))
    out = []
    for e in (e_theta, e_x):
        f = np.einsum("mki,mk->mi", F, e)        # F^T e
        out.append(float(np.mean((np.einsum("mi,mij,mj->m", f, S, f) / (J * lambda3))[mid])))
    return out[0], out[1]
