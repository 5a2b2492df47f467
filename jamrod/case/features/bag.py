"""[vacuum.bag]: fix membrane/bag, a sealed elastic skin with rigid end caps around a random packing (docs/bag.md).

The skin's node centres lie on radius R = vacuum.membrane.radius (0: the sleeve's outer radius + the node
radius r_n = h/2, h = node_spacing or the bead radius), so the beads' contact surface, r_n inside them, is
the sleeve's outer radius. Skin and caps are atoms of their own (types MEMBRANE_TYPE and CAP_TYPE, the
materials [materials.skin] and [materials.cap]); the vacuum presses the skin with p = v p_max. With the half
profile a septum on the core node nearest the boundary splits the bag into two chambers. The geometry and
the data files: jamrod/case/bag.py; the deck block: templates/blocks/bag.j2.
"""
from __future__ import annotations

import math

import numpy as np

from jamcommon import names
from jamcommon.errors import UserError

from ..keys import Key

MODELS = ("bag",)
BLOCK = "blocks/bag.j2"
SHARED_KEYS = ("membrane_pressure", "membrane_radius")
THERMO_AT_DUMPS = True  # the bag's analysis pairs each dump frame with its thermo row (postproc/bag_analysis.py)

TABLES = {"vacuum.bag": {
    "skin_thickness": Key("float", "m", "skin (bag membrane) thickness t", min=0, min_open=True, flat="skin_thickness"),
    "node_spacing": Key("float", "m", "edge length of the skin's triangles; 0 = the bead radius", min=0,
                        flat="skin_node_spacing"),
}}

DERIVED = {
    "skin_radius": Key("float?", "m", "radius of the skin's node centres (vacuum.membrane.radius, or the sleeve's "
                       "outer radius + the node radius); None without a bag"),
    "skin_node_radius": Key("float?", "m", "contact radius of a bag node, half the node spacing; None without a bag"),
    "n_membrane_nodes": Key("int", "-", "nodes of the skin and its caps (0 without a bag)"),
    "bag_skin_ids": Key("list?", "-", "first and last atom ID of the skin's free nodes"),
    "bag_base_ids": Key("list?", "-", "first and last atom ID of the base cap's nodes (held with the clamp)"),
    "bag_cap_ids": Key("list?", "-", "first and last atom ID of the tip cap's nodes (carried by the core's tip)"),
}

# What a bag needs of the rest of the scene, and why.
NEEDS = {"dim": (3, "the bag is a 3-D body"), "sleeve": (True, "the bag holds a bead sleeve"),
         "core_surface": ("smooth", "beads touch the core's smooth surface (fix core/contact), the bag's nodes do "
                                    "not touch the core"),
         "contact_law": ("hertz", "the bag's contacts are Hertz-Mindlin from each body's material")}


def active(c) -> bool:
    return c["vacuum_model"] in MODELS


def inactive_reason(c) -> str:
    return f"vacuum.model = {c['vacuum_model']!r} (fix membrane/bag's key)"


def boundary_x(c) -> float | None:
    """The half profile's boundary: x of the septum's core node (None with one chamber)."""
    from .. import bag

    s = bag.septum(c)
    return None if s is None else s[1]


def derive(c) -> dict:
    """The bag's checks and derived values (DERIVED, and n_beads: its chambers' draws)."""
    if not c.has("bag"):
        return {"skin_radius": None, "skin_node_radius": None, "n_membrane_nodes": 0, "bag_skin_ids": None,
                "bag_base_ids": None, "bag_cap_ids": None}
    from .. import bag, bag_mesh
    from ..packing import PackingError

    for key, (value, why) in NEEDS.items():
        if c[key] != value:
            raise UserError(f"{c.path}: key {c.label(key)} = {c[key]!r} with vacuum_model = 'bag': needs {value!r} "
                            f"({why})")
    rn = 0.5 * bag.node_spacing(c)
    outer = c["sleeve_outer_radius"]
    radius = c.inputs["membrane_radius"] or outer + rn
    if radius < outer + rn - 1e-12:
        raise UserError(f"{c.path}: key {c.label('membrane_radius')} = {radius:.4g} m puts the skin inside the sleeve: "
                        f"its node spheres (radius {rn:.4g} m) must clear the sleeve's outer radius {outer:.4g} m, so "
                        f"membrane_radius >= {outer + rn:.4g} m (or 0 for exactly that)")
    s = bag.septum(c)
    try:
        mesh = bag._mesh(c, radius)
        if s is not None:
            r_max = c["bead_radius"] * (1.0 + c["bead_size_spread"])
            for (x0, x1, _), name in zip(bag.chambers(c), ("proximal", "distal")):
                if x1 - x0 < 2.0 * r_max:
                    raise bag_mesh.MeshError(f"the {name} chamber packs {x0:.4g}..{x1:.4g} m, shorter than the "
                                             f"largest bead diameter {2.0 * r_max:.4g} m")
        radii = np.concatenate([bag._bead_radii(c, x1 - x0, seed) for x0, x1, seed in bag.chambers(c)])
    except (PackingError, bag_mesh.MeshError) as exc:
        keys = "bead_radius/bead_size_spread/packing_solid_fraction/skin_node_spacing"
        if s is not None:
            keys = (f"vacuum_boundary_fraction/n_core/core_length/{keys} (the septum on core node {s[0]} at x = "
                    f"{s[1]:.4g} m)")
        raise UserError(f"{c.path}: keys {keys}: {exc}") from None
    first = c["n_core"] + len(radii) + 1
    ranges = bag_mesh.role_ranges(mesh, first_tag=first)
    return {"skin_radius": radius, "skin_node_radius": rn, "n_beads": len(radii), "n_membrane_nodes": len(mesh.nodes),
            **{f"bag_{r}_ids": list(ranges[r]) for r in ("skin", "base", "cap")}}


def work_bound(c) -> float:
    """Bound of the pressure's work (guard): p_max times the volume the skin encloses."""
    return c["membrane_pressure"] * math.pi * c["skin_radius"] ** 2 * c["core_length"]


def contact_loads(c) -> list[float]:
    """The steady contact load the pressure puts on a bead: p_max pi r^2 (N)."""
    return [c["membrane_pressure"] * math.pi * c["bead_radius"] ** 2]


# Largest eigenvalue of the linear constant-strain-triangle stiffness of an equilateral lattice (any edge h):
# (8 / sqrt(3)) E t / (1 - nu^2), exact for every nu (docs/bag.md, "Time step"); an interior node's mass is
# rho t (sqrt(3) / 2) h^2, so the skin's fastest mode has omega = (4 / sqrt(3)) c / h, c the plate wave speed.
SKIN_STIFFNESS_FACTOR = 8.0 / math.sqrt(3.0)


def skin_node_mass(c) -> float:
    """Mass (kg) of an interior bag node: rho t times its hexagonal share (sqrt(3) / 2) h^2 of the skin."""
    h = 2.0 * c["skin_node_radius"]
    return c["skin_density"] * c["skin_thickness"] * math.sqrt(3.0) / 2.0 * h * h


def modes(c) -> list:
    """The skin's fastest in-plane mode and the Hertz contact of a bead on a bag node."""
    from ..stability import hertz_stiffness, mode, restitution_damping_ratio

    m_s = skin_node_mass(c)
    k_skin = SKIN_STIFFNESS_FACTOR * c["skin_youngs_modulus"] * c["skin_thickness"] / (1.0 - c["skin_poisson_ratio"] ** 2)
    out = [mode("skin", k_skin, m_s, 0.0, f"skin in-plane: (8/sqrt 3) E t / (1 - nu^2) = {k_skin:.4g} N/m on a "
                f"node of {m_s:.4g} kg")]
    E, nu, e = c["material_youngs_modulus"], c["material_poisson_ratio"], c["material_restitution"]
    bead, skin = names.BEAD_TYPE - 1, names.MEMBRANE_TYPE - 1
    rb, rn = c["bead_radius"], c["skin_node_radius"]
    area = math.sqrt(3.0) / 2.0 * (2.0 * rn) ** 2
    force = c["contact_force_scale"] * max(c["membrane_pressure"] * area, 1e-12)  # a node passes its pressure to a bead
    sn, kt, delta = hertz_stiffness(force, E[bead], nu[bead], E[skin], nu[skin], rb * rn / (rb + rn))
    m_eff = c["bead_mass"] * m_s / (c["bead_mass"] + m_s)
    zeta = restitution_damping_ratio(e[bead][skin])
    out.append(mode("hertz bead-skin", sn, m_eff, 2.0 * zeta * math.sqrt(sn * m_eff),
                    f"Hertz bead-skin contact at {force:.3g} N (overlap {delta:.3g} m): Sn = {sn:.4g} N/m, "
                    f"m* = {m_eff:.4g} kg"))
    return out


def extra_bending(c) -> tuple[float, float]:
    """(EI, line mass) the skin adds to the segment's first bending mode: a thin tube E_m t pi R^3, rho t 2 pi R."""
    r, t = c["skin_radius"], c["skin_thickness"]
    return c["skin_youngs_modulus"] * t * math.pi * r ** 3, c["skin_density"] * t * 2.0 * math.pi * r


def thermo_late(c) -> list[str]:
    """Thermo keywords after the core contact's: skin energy, cap forces, pressure work, stresses, strain; with
    chambers the septum's force [8]."""
    f = names.fix_output(names.BAG_FIX)
    cols = [f] + [f"{f}[{k}]" for k in (1, 2, 3, 5, 6, 7)]
    return cols + ([f"{f}[8]"] if c["vacuum_profile"] == "half" else [])
