"""The sealed-bag scene (vacuum_model = "bag"): its derived geometry and the two files its deck reads.

``derive(p, path)`` checks the bag's keys and fills in the derived values (skin radius, node radius,
counts and atom-ID ranges) of a resolved case dict; ``write_files(p, out_dir)`` packs the sleeve and
writes ``bag.data`` (core nodes, beads, bag nodes: LIGGGHTS ``read_data``) and ``bag.mesh`` (fix
membrane/bag's triangles and roles) beside the deck. Atom IDs: core 1..n_core (node 1 at the clamp),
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
from pathlib import Path

import numpy as np

from postproc import names
from postproc.errors import UserError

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


def _mesh(p) -> bag_mesh.BagMesh:
    s = septum(p)
    return bag_mesh.bag_mesh(p["core_length"], p["skin_radius"], node_spacing(p),
                             bead_radius=p["bead_radius"] * (1.0 - p["bead_size_spread"]),
                             septa=() if s is None else (s[1],), septum_carriers=None if s is None else (s[0],))


def _bead_radii(p, length: float, seed: int | None = None) -> np.ndarray:
    """The radii pack_annulus draws for this case (the same generator, seed and target volume): the bead
    count without packing."""
    rng = np.random.default_rng(p["packing_seed"] if seed is None else seed)
    target = p["packing_solid_fraction"] * bag_packing.annulus_volume(length, p["sleeve_inner_radius"],
                                                                      p["sleeve_outer_radius"])
    return bag_packing.draw_radii(rng, p["bead_radius"], p["bead_size_spread"], target)


def derive(p: dict, path) -> None:
    """Checks and derived values of a bag scene, in place (see cases.DERIVED: skin_*, bag_*, n_*)."""
    need = {"dim": 3, "sleeve": True, "core_surface": "smooth", "contact_law": "hertz"}
    for key, value in need.items():
        if p[key] != value:
            why = {"dim": "the bag is a 3-D body", "sleeve": "the bag holds a bead sleeve",
                   "core_surface": "beads touch the core's smooth surface (fix core/contact), the bag's nodes do not "
                                   "touch the core",
                   "contact_law": "the bag's contacts are Hertz-Mindlin from each body's material"}[key]
            raise UserError(f"{path}: key '{key}' = {p[key]!r} with vacuum_model = 'bag': needs {value!r} ({why})")
    h = node_spacing(p)
    rn = 0.5 * h
    p["skin_node_radius"] = rn
    outer = p["sleeve_outer_radius"]
    radius = p["membrane_radius"] or outer + rn
    if radius < outer + rn - 1e-12:
        raise UserError(f"{path}: key 'membrane_radius' = {radius:.4g} m puts the skin inside the sleeve: its node "
                        f"spheres (radius {rn:.4g} m) must clear the sleeve's outer radius {outer:.4g} m, so "
                        f"membrane_radius >= {outer + rn:.4g} m (or 0 for exactly that)")
    p["skin_radius"] = radius
    s = septum(p)
    try:
        mesh = _mesh(p)
        if s is not None:
            p["vacuum_boundary_x"] = s[1]  # the boundary moves onto the septum's core node
            r_max = p["bead_radius"] * (1.0 + p["bead_size_spread"])
            for (x0, x1, _), name in zip(chambers(p), ("proximal", "distal")):
                if x1 - x0 < 2.0 * r_max:
                    raise bag_mesh.MeshError(f"the {name} chamber packs {x0:.4g}..{x1:.4g} m, shorter than the "
                                             f"largest bead diameter {2.0 * r_max:.4g} m")
        radii = np.concatenate([_bead_radii(p, x1 - x0, seed) for x0, x1, seed in chambers(p)])
    except (PackingError, bag_mesh.MeshError) as exc:
        keys = "bead_radius/bead_size_spread/packing_solid_fraction/skin_node_spacing"
        if s is not None:
            keys = (f"vacuum_boundary_fraction/n_core/core_length/{keys} (the septum on core node {s[0]} at x = "
                    f"{s[1]:.4g} m)")
        raise UserError(f"{path}: keys {keys}: {exc}") from None
    p["n_beads"] = len(radii)
    p["n_membrane_nodes"] = len(mesh.nodes)
    first = p["n_core"] + p["n_beads"] + 1
    ranges = bag_mesh.role_ranges(mesh, first_tag=first)
    p["bag_skin_ids"], p["bag_base_ids"], p["bag_cap_ids"] = (list(ranges[r]) for r in ("skin", "base", "cap"))
    # Bound of the pressure's work (guard): p_max times the volume the skin encloses.
    p["membrane_work_bound"] = p["membrane_pressure"] * math.pi * radius ** 2 * p["core_length"]


def derive_random_sleeve(p: dict, path) -> None:
    """A scene without a bag whose sleeve is the bag's random multi-layer packing (sleeve_packing = "random"):
    the bead count, in place. The beads fill the annulus over x = sleeve_gap .. L - sleeve_gap."""
    if p["dim"] != 3 or not p["sleeve"]:
        raise UserError(f"{path}: key 'sleeve_packing' = 'random' needs a 3-D scene with a sleeve (dim = 3, sleeve = "
                        f"true)")
    try:
        radii = _bead_radii(p, p["core_length"] - 2.0 * p["sleeve_gap"])
    except PackingError as exc:
        raise UserError(f"{path}: keys bead_radius/bead_size_spread/packing_solid_fraction: {exc}") from None
    p["n_beads"] = len(radii)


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


def write_random_sleeve(p, out_dir: Path | str) -> dict:
    """sleeve.data (core nodes and the random packing) for a scene without a bag; returns the packing's figures."""
    x0, x1 = p["sleeve_gap"], p["core_length"] - p["sleeve_gap"]
    centres, radii = _pack(p, x0, x1)
    core = core_positions(p["n_core"], p["core_length"])
    atoms = data_file.bag_scene_atoms(core, p["core_radius"], p["core_density"], centres, radii, p["bead_density"])
    data_file.write_data(Path(out_dir) / names.SLEEVE_DATA_FILE, atoms, n_types=3)
    volume = math.pi * (p["sleeve_outer_radius"] ** 2 - p["sleeve_inner_radius"] ** 2) * (x1 - x0)
    return {"n_beads": int(len(radii)), "solid_fraction_packed": float(np.sum(4.0 / 3.0 * math.pi * radii ** 3) / volume)}


def write_files(p, out_dir: Path | str) -> dict:
    """Pack the sleeve and write bag.data and bag.mesh into out_dir; returns the packing's figures."""
    out = Path(out_dir)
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
    data_file.write_data(out / names.BAG_DATA_FILE, atoms, n_types=5)
    bag_mesh.write_mesh(out / names.BAG_MESH_FILE, mesh, first_tag=first,
                        description=f"{p['case']}: skin R {p['skin_radius']:.6g} m, L {p['core_length']:.6g} m, "
                                    f"spacing {node_spacing(p):.6g} m")
    volume = math.pi * (p["sleeve_outer_radius"] ** 2 - p["sleeve_inner_radius"] ** 2) * length
    return {"n_beads": int(len(radii)), "solid_fraction_packed": float(np.sum(4.0 / 3.0 * math.pi * radii ** 3) / volume),
            "n_membrane_nodes": int(len(mesh.nodes)), "n_triangles": int(len(mesh.triangles))}
