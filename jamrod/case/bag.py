"""The sealed bag's geometry (vacuum.model = "bag") and the files a bag deck or a random sleeve's deck reads.

The bag's keys, checks and derived values are its feature module's (jamrod/case/features/bag.py); this
module has the geometry they use (node spacing, the packing's range, the septum, the chambers, the
mesh, the bead count of a draw) and packs the beads: ``bag_files(p)`` gives the texts of ``bag.data``
(core nodes, beads, bag nodes: LIGGGHTS ``read_data``) and ``bag.mesh`` (fix membrane/bag's triangles
and roles), ``random_sleeve_files(p)`` that of ``sleeve.data`` for a random sleeve without a bag. Atom IDs: core 1..n_core (node 1 at the clamp),
beads n_core+1..n_core+n_beads, then the bag's nodes, skin first, then the base cap, then the tip cap
(jamrod/case/bag_mesh.py numbers them by role).

Geometry (docs/bag.md): the skin's node centres lie on radius R = membrane_radius (0: the sleeve's
outer radius + the node radius r_n = h/2, h = skin_node_spacing or the bead radius), so the beads'
contact surface, r_n inside them, is the sleeve's outer radius. The beads fill the annulus from the
core's surface + sleeve_gap to that surface, axially from the base cap's node spheres to the tip
cap's (x = r_n + gap to L - r_n - gap).

Chambers (vacuum_profile = "half"): a septum, a rigid disc glued to the core node K nearest
vacuum_boundary_fraction L (fix membrane/bag's role ``disc K``), splits the bag at x_K, which
becomes the proximal/distal boundary (vacuum_boundary_x); each chamber is packed on its own, a
gap r_n + sleeve_gap from the septum's node spheres on either side (``chambers``).
"""
from __future__ import annotations

import math
import numpy as np

from jamcommon import names
from jamcommon.errors import UserError

from . import bag_mesh, bag_packing, data_file
from .packing import PackingError, core_positions


def node_spacing(p) -> float:
    """Edge length h of the skin's triangles (m): skin_node_spacing, or the bead radius."""
    return p["skin_node_spacing"] or p["bead_radius"]


def pack_range(p) -> tuple[float, float]:
    """Axial range (x0, x1) of the packing (m): between the caps' node spheres, a gap from each."""
    gap = p["sleeve_gap"]
    rn = 0.5 * node_spacing(p)
    return rn + gap, p["core_length"] - rn - gap


def septum(p) -> tuple[int, float] | None:
    """Half profile: (K, x_K), the core node nearest vacuum_boundary_fraction L (its atom ID; node i at
    (i - 1) L/(n_core - 1)) that carries the septum, and its x (m); None with one chamber."""
    if p["vacuum_profile"] != "half":
        return None
    n = p["n_core"]
    k = int(round(p["vacuum_boundary_fraction"] * (n - 1)))
    return k + 1, k * p["core_length"] / (n - 1)


def chambers(p) -> list[tuple[float, float, int]]:
    """(x0, x1, seed) of each chamber's packing (m): from the base cap's node spheres to the tip cap's
    (pack_range), split at the septum with a gap r_n + sleeve_gap on each side. The distal chamber
    draws with seed packing_seed + 1, so its beads are not the proximal chamber's draw repeated."""
    x0, x1 = pack_range(p)
    s = septum(p)
    if s is None:
        return [(x0, x1, p["packing_seed"])]
    gap = 0.5 * node_spacing(p) + p["sleeve_gap"]
    return [(x0, s[1] - gap, p["packing_seed"]), (s[1] + gap, x1, p["packing_seed"] + 1)]


def _mesh(p, radius: float | None = None) -> bag_mesh.BagMesh:
    """The bag's mesh: skin of radius ``radius`` (default the case's skin_radius), caps, a septum with chambers."""
    s = septum(p)
    return bag_mesh.bag_mesh(p["core_length"], p["skin_radius"] if radius is None else radius, node_spacing(p),
                             bead_radius=p["bead_radius"] * (1.0 - p["bead_size_spread"]),
                             septa=() if s is None else (s[1],), septum_carriers=None if s is None else (s[0],))


def _bead_radii(p, length: float, seed: int | None = None, inner: float | None = None,
                outer: float | None = None) -> np.ndarray:
    """The radii pack_annulus draws for this case (the same generator, seed and target volume): the bead
    count without packing. inner, outer: the annulus (default: the case's sleeve radii)."""
    rng = np.random.default_rng(p["packing_seed"] if seed is None else seed)
    inner = p["sleeve_inner_radius"] if inner is None else inner
    outer = p["sleeve_outer_radius"] if outer is None else outer
    target = p["packing_solid_fraction"] * bag_packing.annulus_volume(length, inner, outer)
    return bag_packing.draw_radii(rng, p["bead_radius"], p["bead_size_spread"], target)


def _pack(p, x0: float, x1: float, seed: int | None = None, count: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The case's random packing of the annulus over x0..x1 (centres shifted to x0), UserError if it fails.
    seed: packing_seed unless given; count: the bead count the case derived for it (n_beads unless given)."""
    seed = p["packing_seed"] if seed is None else seed
    count = p["n_beads"] if count is None else count
    try:
        centres, radii = bag_packing.pack_annulus(
            x1 - x0, p["sleeve_inner_radius"], p["sleeve_outer_radius"], p["bead_radius"],
            size_spread=p["bead_size_spread"], solid_fraction=p["packing_solid_fraction"], seed=seed)
    except PackingError as exc:
        raise UserError(f"{p['source']}: keys packing_solid_fraction/bead_size_spread: {exc}") from None
    centres[:, 0] += x0
    if len(radii) != count:
        raise AssertionError(f"packer gave {len(radii)} beads, the case derived {count}")
    return centres, radii


def random_sleeve_files(p) -> tuple[dict[str, str], dict]:
    """({sleeve.data: text}, the packing's figures) of a scene without a bag whose sleeve is a random packing."""
    x0, x1 = p["sleeve_gap"], p["core_length"] - p["sleeve_gap"]
    centres, radii = _pack(p, x0, x1)
    core = core_positions(p["n_core"], p["core_length"])
    atoms = data_file.bag_scene_atoms(core, p["core_radius"], p["core_density"], centres, radii, p["bead_density"])
    text = data_file.data_text(atoms, n_types=3)
    volume = math.pi * (p["sleeve_outer_radius"] ** 2 - p["sleeve_inner_radius"] ** 2) * (x1 - x0)
    return {names.SLEEVE_DATA_FILE: text}, {
        "n_beads": int(len(radii)), "solid_fraction_packed": float(np.sum(4.0 / 3.0 * math.pi * radii ** 3) / volume)}


def bag_files(p) -> tuple[dict[str, str], dict]:
    """({bag.data: text, bag.mesh: text}, the packing's figures): the sleeve packed chamber by chamber."""
    parts = [_pack(p, x0, x1, seed, len(_bead_radii(p, x1 - x0, seed))) for x0, x1, seed in chambers(p)]
    centres, radii = np.concatenate([c for c, _ in parts]), np.concatenate([r for _, r in parts])
    length = sum(x1 - x0 for x0, x1, _ in chambers(p))
    mesh = _mesh(p)
    core = core_positions(p["n_core"], p["core_length"])
    atoms = data_file.bag_scene_atoms(core, p["core_radius"], p["core_density"], centres, radii, p["bead_density"],
                                      mesh, p["skin_density"], p["skin_thickness"])
    first = p["n_core"] + p["n_beads"] + 1
    caps = np.flatnonzero(mesh.roles != "skin")  # the rigid end caps' nodes: the caps' own material
    atoms.types[first - 1 + caps] = names.CAP_TYPE
    files = {names.BAG_DATA_FILE: data_file.data_text(atoms, n_types=5),
             names.BAG_MESH_FILE: bag_mesh.mesh_text(
                 mesh, first_tag=first, description=f"{p['case']}: skin R {p['skin_radius']:.6g} m, L "
                                                    f"{p['core_length']:.6g} m, spacing {node_spacing(p):.6g} m")}
    volume = math.pi * (p["sleeve_outer_radius"] ** 2 - p["sleeve_inner_radius"] ** 2) * length
    return files, {"n_beads": int(len(radii)),
                   "solid_fraction_packed": float(np.sum(4.0 / 3.0 * math.pi * radii ** 3) / volume),
                   "n_membrane_nodes": int(len(mesh.nodes)), "n_triangles": int(len(mesh.triangles))}
