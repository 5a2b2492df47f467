"""The bag's skin: a closed triangulated cylinder with two flat end discs, and its mesh file.

Geometry (SI units, bag axis = +x):

* Cylinder: rings of ``n_theta = round(2 pi R / spacing)`` node centres on the circle of radius R,
  ``n_rings = round(L / h) + 1`` rings evenly from x = 0 to x = L, h ~ spacing sqrt(3)/2 (the
  height of an equilateral triangle of side ``spacing``); odd rings are turned by half an
  angular step, so each band between two rings is an antiprism of 2 n_theta near-equilateral
  triangles.
* End discs at x = 0 ("base") and x = L ("cap"): the end ring of the cylinder, then concentric
  rings of radius R (n_r - m) / n_r, m = 1 .. n_r - 1, n_r = max(1, round(R / h)), with
  max(3, round(2 pi r / spacing)) nodes each, then one node on the axis. Neighbouring rings are
  joined by merging their nodes in angular order (each step advances the ring whose next node
  comes first), the innermost ring by a fan to the axis node.

Every edge is shared by exactly two triangles (a closed surface), and every triangle
(x1, x2, x3) has its normal (x2 - x1) x (x3 - x1) pointing out of the bag.

Septa (optional): internal flat discs at given x, triangulated as the end discs on a ring of
the cylinder placed exactly there; their triangles are of kind "septum" (normal +x) and their
other nodes "skin" (a floppy disc), or, with a carrier (a core atom ID K per septum), "disc": a
rigid disc glued to core node K (fix membrane/bag's role ``disc K``), its rim ring still skin.
The skin's own triangles still close; a septum's rim edges each lie in one septum and two skin
triangles.

Node roles: the cylinder's end rings and the disc nodes are "base" (x = 0) and "cap" (x = L),
because the end caps are rigid bodies glued to the skin; the other cylinder nodes are "skin".
Nodes are numbered by role: the skin's first (ring by ring from the base), then the base's
(its end ring, then the disc from the rim to the axis), then the cap's, then the septa's rigid
discs (by x), so each role is one contiguous range of IDs (``role_ranges``).
The cylinder's and the end discs' triangles are of kind "skin".

Mesh file (read by fix membrane/bag), tags being the nodes' atom IDs in the data file::

    # jamrod membrane mesh: <description>
    nodes N
    triangles M
    Nodes
    TAG ROLE          (ROLE skin, base, cap or "disc K")
    ...
    Triangles
    T1 T2 T3 KIND
    ...
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROLES = ("skin", "base", "cap", "disc")


class MeshError(ValueError):
    """The requested skin mesh cannot be built or would let a bead through."""


@dataclass
class BagMesh:
    """A closed skin mesh: node centres (N, 3) m, roles (N,), triangles (M, 3) 0-based, kinds (M,)."""

    nodes: np.ndarray
    roles: np.ndarray
    triangles: np.ndarray
    kinds: np.ndarray
    length: float
    radius: float
    spacing: float
    node_radius: float
    n_theta: int
    n_rings: int
    ring_x: np.ndarray  # x of the cylinder's rings (m)
    carriers: np.ndarray | None = None  # (N,) core atom ID carrying each "disc" node, 0 for the others

    def role_labels(self) -> list[str]:
        """Each node's role as the mesh file writes it ("disc K" for a disc node)."""
        car = np.zeros(len(self.nodes), dtype=int) if self.carriers is None else self.carriers
        return [f"disc {k}" if r == "disc" else str(r) for r, k in zip(self.roles.tolist(), car.tolist())]

    def normals(self) -> np.ndarray:
        """(x2 - x1) x (x3 - x1) per triangle (M, 3), length twice its area (m^2)."""
        p = self.nodes[self.triangles]
        return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])

    def triangle_areas(self) -> np.ndarray:
        """(M,) m^2."""
        return 0.5 * np.linalg.norm(self.normals(), axis=1)

    def lumped_areas(self) -> np.ndarray:
        """Per-node area (N,) m^2: a third of the area of every adjacent triangle."""
        return np.bincount(self.triangles.ravel(), np.repeat(self.triangle_areas() / 3.0, 3),
                           minlength=len(self.nodes))

    def circumradii(self) -> np.ndarray:
        """(M,) m: a b c / (4 area); the largest is the widest hole between three node centres."""
        p = self.nodes[self.triangles]
        a = np.linalg.norm(p[:, 1] - p[:, 2], axis=1)
        b = np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
        c = np.linalg.norm(p[:, 0] - p[:, 1], axis=1)
        return a * b * c / (4.0 * self.triangle_areas())

    def edge_lengths(self) -> np.ndarray:
        """Length of every distinct edge (m)."""
        e = np.sort(self.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        e = np.unique(e, axis=0)
        return np.linalg.norm(self.nodes[e[:, 0]] - self.nodes[e[:, 1]], axis=1)


def _ring(radius: float, count: int, offset: float, x: float) -> np.ndarray:
    """`count` points on the circle of `radius` about the x axis at `x`, angles 2 pi (j + offset)/count."""
    a = 2.0 * math.pi * (np.arange(count) + offset) / count
    return np.column_stack([np.full(count, x), radius * np.cos(a), radius * np.sin(a)])


def _angles(points: np.ndarray) -> np.ndarray:
    return np.mod(np.arctan2(points[:, 2], points[:, 1]), 2.0 * math.pi)


def _staggered(prev: np.ndarray, count: int) -> float:
    """The offset (in angular steps) of a ring of `count` nodes whose nodes keep farthest, in
    angle, from the nodes of the ring outside it (angles `prev`): no radial edge, no right angle."""
    best, best_gap = 0.0, -1.0
    for t in np.linspace(0.0, 1.0, 64, endpoint=False):
        a = 2.0 * math.pi * (np.arange(count) + t) / count
        diff = np.abs(np.angle(np.exp(1j * (a[:, None] - prev[None, :]))))
        gap = float(diff.min())
        if gap > best_gap + 1e-12:
            best, best_gap = float(t), gap
    return best


def _zip_rings(outer: np.ndarray, inner: np.ndarray, pts: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangles filling the strip between two concentric rings (index arrays into `pts`).

    Both rings are walked once round in angular order from the inner node nearest the outer
    ring's first node; each step emits the triangle that takes the ring whose next node comes
    first in angle. len(outer) + len(inner) triangles, every strip edge used once.
    """
    a_ang = _angles(pts[outer])
    b_ang = _angles(pts[inner])
    oa = np.argsort(a_ang)
    outer, a_ang = outer[oa], a_ang[oa]
    ob = np.argsort(b_ang)
    inner, b_ang = inner[ob], b_ang[ob]
    start = int(np.argmin(np.abs(np.angle(np.exp(1j * (b_ang - a_ang[0]))))))
    inner = np.roll(inner, -start)
    b_ang = np.roll(b_ang, -start)
    # Unwrapped angles relative to the outer ring's first node, each ring closing at +2 pi.
    a_u = np.mod(a_ang - a_ang[0], 2 * math.pi)
    b_u = np.mod(b_ang - a_ang[0] + math.pi, 2 * math.pi) - math.pi
    b_u = b_u[0] + np.mod(b_u - b_u[0], 2 * math.pi)
    na, nb = len(outer), len(inner)
    a_u = np.append(a_u, a_u[0] + 2 * math.pi)
    b_u = np.append(b_u, b_u[0] + 2 * math.pi)
    pa = np.concatenate([pts[outer], pts[outer[:1]]])
    pb = np.concatenate([pts[inner], pts[inner[:1]]])
    tris = []
    ia = ib = 0
    while ia < na or ib < nb:
        # Advance the outer ring if its next node comes first in angle, unless the other
        # diagonal is shorter and the inner node is still ahead in angle of the outer one.
        take_outer = ib == nb or (ia < na and a_u[ia + 1] <= b_u[ib + 1])
        if ia < na and ib < nb:
            shorter_outer = np.sum((pa[ia + 1] - pb[ib]) ** 2) <= np.sum((pa[ia] - pb[ib + 1]) ** 2)
            if shorter_outer != take_outer and a_u[ia + 1] < b_u[ib + 1] + 2 * math.pi / nb \
                    and b_u[ib + 1] < a_u[ia + 1] + 2 * math.pi / na:
                take_outer = shorter_outer
        if take_outer:
            tris.append((outer[ia % na], outer[(ia + 1) % na], inner[ib % nb]))
            ia += 1
        else:
            tris.append((outer[ia % na], inner[(ib + 1) % nb], inner[ib % nb]))
            ib += 1
    return tris


def _ring_positions(L: float, h: float, septa: list[float]) -> np.ndarray:
    """Ring x positions: each stretch between the ends and the septa cut into round(length / h)
    (at least 1) equal bands, so a ring lies exactly on every septum."""
    cuts = [0.0, *septa, L]
    xs = [0.0]
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        bands = max(1, round((hi - lo) / h))
        xs += list(np.linspace(lo, hi, bands + 1)[1:])
    xs[-1] = L
    return np.asarray(xs)


def _disc(rim: np.ndarray, x: float, R: float, a: float, n_r: int, pts: list, count: int):
    """A flat disc at `x` inside the rim ring (indices `rim`): concentric rings, then the axis node.
    Returns (its triangles, the node count after its nodes were appended to `pts`)."""
    rings = [rim]
    prev = _angles(np.concatenate(pts)[rim])
    for m in range(1, n_r):
        rm = R * (n_r - m) / n_r
        nm = max(3, round(2.0 * math.pi * rm / a))
        pts.append(_ring(rm, nm, _staggered(prev, nm), x))
        prev = _angles(pts[-1])
        rings.append(np.arange(count, count + nm))
        count += nm
    pts.append(np.array([[x, 0.0, 0.0]]))
    centre = count
    count += 1
    allpts = np.concatenate(pts)
    tris = []
    for outer, inner in zip(rings[:-1], rings[1:]):
        tris += _zip_rings(outer, inner, allpts)
    last = rings[-1]
    tris += [(last[j], last[(j + 1) % len(last)], centre) for j in range(len(last))]
    return tris, count


def bag_mesh(length: float, radius: float, spacing: float, node_radius: float | None = None,
             bead_radius: float | None = None, septa=(), septum_carriers=None) -> BagMesh:
    """The closed skin of a bag of `length` and `radius` (node centres on it), node `spacing` (m).

    ``node_radius`` (m, default spacing/2: neighbouring nodes touch). With ``bead_radius`` (m),
    MeshError if a bead could pass between three nodes: the widest hole of a triangle is its
    circumradius (spacing/sqrt(3) when equilateral), and a bead is held if
    circumradius < bead_radius + node_radius. ``septa`` (m): x positions of internal flat discs
    (kind "septum", normal +x, rim on a skin ring, other nodes role "skin"), splitting the bag
    into chambers; each at least spacing sqrt(3)/2 from the ends and from the others.
    ``septum_carriers``: a core atom ID per septum (in the order of ``septa``): that septum's
    non-rim nodes are role "disc", carried by the core node (``carriers``).
    """
    L, R, a = float(length), float(radius), float(spacing)
    if not (L > 0 and R > 0 and a > 0):
        raise MeshError(f"bag_mesh: length {length!r}, radius {radius!r} and spacing {spacing!r} m must be > 0")
    node_radius = 0.5 * a if node_radius is None else float(node_radius)
    h = a * math.sqrt(3.0) / 2.0
    if septum_carriers is not None and len(septum_carriers) != len(septa):
        raise MeshError(f"bag_mesh: {len(septum_carriers)} septum carriers for {len(septa)} septa")
    carrier_of = dict(zip((float(x) for x in septa), septum_carriers or ()))
    septa = sorted(float(x) for x in septa)
    for x_s, gap in zip(septa, np.diff([0.0, *septa, L])):
        if not gap >= h:
            raise MeshError(f"bag_mesh: septum at x = {x_s!r} m is closer than spacing sqrt(3)/2 = {h:.4g} m "
                            f"to an end or another septum (septa {septa}, length {L!r} m)")
    if septa and not L - septa[-1] >= h:
        raise MeshError(f"bag_mesh: septum at x = {septa[-1]!r} m is closer than {h:.4g} m to the end x = {L!r} m")
    n_theta = max(3, round(2.0 * math.pi * R / a))
    xs = _ring_positions(L, h, septa)
    n_rings = len(xs)
    pts = [_ring(R, n_theta, 0.5 * (k % 2), xs[k]) for k in range(n_rings)]
    roles = [np.full(n_theta, "skin", dtype=object) for _ in range(n_rings)]
    roles[0][:] = "base"
    roles[-1][:] = "cap"
    ring_index = [np.arange(k * n_theta, (k + 1) * n_theta) for k in range(n_rings)]
    tris: list[tuple[int, int, int]] = []
    for k in range(n_rings - 1):
        lo, hi = ring_index[k], ring_index[k + 1]
        for j in range(n_theta):
            jn = (j + 1) % n_theta
            if k % 2 == 0:  # ring k+1 node j sits between ring k nodes j and j+1
                tris += [(lo[j], lo[jn], hi[j]), (lo[jn], hi[jn], hi[j])]
            else:           # ring k+1 node j+1 sits between ring k nodes j and j+1
                tris += [(lo[j], lo[jn], hi[jn]), (lo[j], hi[jn], hi[j])]
    count = n_rings * n_theta
    n_r = max(1, round(R / h))
    kinds = ["skin"] * len(tris)
    discs = [(0, "base", "skin"), (n_rings - 1, "cap", "skin")]
    discs += [(int(np.flatnonzero(xs == x_s)[0]), "disc" if x_s in carrier_of else "skin", "septum")
              for x_s in septa]
    carriers = [np.zeros(count, dtype=int)]
    for ring, role, kind in discs:
        first = count
        more, count = _disc(ring_index[ring], float(xs[ring]), R, a, n_r, pts, count)
        roles.append(np.full(count - first, role, dtype=object))
        carriers.append(np.full(count - first, carrier_of.get(float(xs[ring]), 0) if kind == "septum" else 0))
        tris += more
        kinds += [kind] * len(more)
    # Nodes grouped by role (skin, base, cap, disc; each in the order built), so each role is one ID range.
    role = np.concatenate(roles)
    order = np.concatenate([np.flatnonzero(role == r) for r in ROLES])
    new_index = np.empty_like(order)
    new_index[order] = np.arange(len(order))
    nodes = np.concatenate(pts)[order]
    tri = new_index[np.asarray(tris, dtype=np.int64)]
    mesh = BagMesh(nodes=nodes, roles=role[order], triangles=tri, kinds=np.asarray(kinds, dtype=object),
                   length=L, radius=R, spacing=a, node_radius=node_radius, n_theta=n_theta, n_rings=n_rings,
                   ring_x=xs, carriers=np.concatenate(carriers)[order])
    _orient_outward(mesh)
    if bead_radius is not None:
        hole = float(mesh.circumradii().max())
        if not hole < bead_radius + node_radius:
            raise MeshError(f"bag_mesh: spacing {a:.4g} m leaves holes of circumradius {hole:.4g} m, not "
                            f"below bead_radius + node_radius = {bead_radius:.4g} + {node_radius:.4g} m: "
                            f"a bead could pass; lower spacing or raise node_radius")
    return mesh


def _orient_outward(mesh: BagMesh) -> None:
    """Turn every triangle so that its normal points out: -x on the base disc, +x on the cap
    disc, away from the axis on the cylinder (the normal's radial part at the centroid); +x
    on a septum."""
    p = mesh.nodes[mesh.triangles]
    c = p.mean(axis=1)
    n = mesh.normals()
    flat = np.all(p[:, :, 0] == p[:, :1, 0], axis=1)  # end discs and septa (the cylinder has no flat triangle)
    on_base = flat & (p[:, 0, 0] == 0.0) & (mesh.kinds == "skin")
    outward = np.where(on_base, -n[:, 0], np.where(flat, n[:, 0], n[:, 1] * c[:, 1] + n[:, 2] * c[:, 2]))
    if np.any(outward == 0.0):
        raise MeshError("bag_mesh: a degenerate triangle (zero normal) in the skin mesh")
    flip = outward < 0
    mesh.triangles[flip] = mesh.triangles[flip][:, [0, 2, 1]]


def role_ranges(mesh: BagMesh, first_tag: int = 1) -> dict[str, tuple[int, int]]:
    """{role: (first tag, last tag)} of each role's nodes, tags from ``first_tag`` as in write_mesh."""
    out = {}
    for r in ROLES:
        idx = np.flatnonzero(mesh.roles == r)
        if len(idx):
            out[r] = (first_tag + int(idx[0]), first_tag + int(idx[-1]))
    return out


def mesh_text(mesh: BagMesh, first_tag: int = 1, description: str | None = None) -> str:
    """The mesh file's text; node i (0-based) gets tag ``first_tag + i`` (its atom ID in the data file)."""
    if description is None:
        description = (f"bag L {mesh.length:.6g} m, R {mesh.radius:.6g} m, spacing {mesh.spacing:.6g} m, "
                       f"{mesh.n_rings} rings of {mesh.n_theta}")
    if "\n" in description:
        raise MeshError("write_mesh: the description must be one line")
    tags = first_tag + np.arange(len(mesh.nodes))
    lines = [f"# jamrod membrane mesh: {description}", f"nodes {len(mesh.nodes)}",
             f"triangles {len(mesh.triangles)}", "Nodes"]
    lines += [f"{t} {r}" for t, r in zip(tags.tolist(), mesh.role_labels())]
    lines.append("Triangles")
    tt = (mesh.triangles + first_tag).tolist()
    lines += [f"{a} {b} {c} {k}" for (a, b, c), k in zip(tt, mesh.kinds.tolist())]
    return "\n".join(lines) + "\n"


def write_mesh(path: Path | str, mesh: BagMesh, first_tag: int = 1, description: str | None = None) -> Path:
    """Write the mesh file (mesh_text) to ``path``."""
    path = Path(path)
    path.write_text(mesh_text(mesh, first_tag, description))
    return path


def read_mesh(path: Path | str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(tags (N,), roles (N,), triangles as tags (M, 3), kinds (M,)) of a mesh file; MeshError naming the line.
    A disc node's role is "disc K" as written."""
    path = Path(path)
    lines = path.read_text().splitlines()

    def fail(i: int, what: str):
        raise MeshError(f"{path}:{i + 1}: {what}: {lines[i] if i < len(lines) else '<end of file>'!r}")

    if not lines or not lines[0].startswith("# jamrod membrane mesh:"):
        fail(0, "expected '# jamrod membrane mesh: ...'")
    counts = {}
    for i, key in ((1, "nodes"), (2, "triangles")):
        parts = lines[i].split() if i < len(lines) else []
        if len(parts) != 2 or parts[0] != key or not parts[1].isdigit():
            fail(i, f"expected '{key} COUNT'")
        counts[key] = int(parts[1])
    n, m = counts["nodes"], counts["triangles"]
    if len(lines) < 5 + n + m or lines[3].strip() != "Nodes" or lines[4 + n].strip() != "Triangles":
        fail(min(3, len(lines) - 1), f"expected 'Nodes', {n} node lines, 'Triangles', {m} triangle lines")
    node_rows = [ln.split() for ln in lines[4:4 + n]]
    tri_rows = [ln.split() for ln in lines[5 + n:5 + n + m]]
    for k, row in enumerate(node_rows):
        if not (len(row) == 2 or (len(row) == 3 and row[1] == "disc" and row[2].isdigit())):
            fail(4 + k, "expected 'TAG ROLE' or 'TAG disc K'")
    for k, row in enumerate(tri_rows):
        if len(row) != 4:
            fail(5 + n + k, "expected 'T1 T2 T3 KIND'")
    tags = np.array([int(r[0]) for r in node_rows])
    roles = np.array([" ".join(r[1:]) for r in node_rows], dtype=object)
    tri = np.array([[int(v) for v in r[:3]] for r in tri_rows]).reshape(-1, 3)
    kinds = np.array([r[3] for r in tri_rows], dtype=object)
    return tags, roles, tri, kinds
