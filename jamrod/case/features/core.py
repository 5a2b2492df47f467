"""[core]: the core rod, a Kelvin-Voigt chain of nodes with bending (fix chain/kelvinvoigt), and how beads touch it."""
from __future__ import annotations

import math

from ..keys import Key

TABLES = {"core": {
    "n_nodes": Key("int", "-", "number of core nodes", min=3, max=100000, flat="n_core"),
    "length": Key("float", "m", "core length L", min=0, min_open=True),
    "radius": Key("float", "m", "core radius r_c", min=0, min_open=True),
    "density": Key("float", "kg/m^3", "core density", min=0, min_open=True),
    "youngs_modulus": Key("float", "Pa", "core Young's modulus E (the rod's elasticity and, with contact.law = "
                          "\"hertz\", its contacts)", min=0, min_open=True),
    "bend": Key("bool", "-", "core has bending stiffness EI = E pi r^4 / 4 (false: the seed's pure chain)", flat="bend"),
    "nodes": Key("str", "-", "spheres: core nodes are free-spinning spheres (nve/sphere, the seed's); sections: they are "
                 "the rod's cross-sections (fix chain/kelvinvoigt sections yes): contact torques bend the rod and the "
                 "nodes spin with its bending rate, so beads grip the surface instead of rolling on it (membrane scenes)",
                 choices=("spheres", "sections")),
    "bond_damping": Key("float", "N s/m", "axial dashpot c_bond of each bond", min=0, flat="bond_damping"),
    "bend_damping": Key("float", "N m^2 s", "bending dashpot cbend", min=0, flat="bend_damping"),
    "surface": Key("str", "-", "spheres: beads touch the core's node spheres through the pair style (the seed's); "
                   "smooth: fix core/contact on the capsule of radius r_c around the core's centreline (no grooves "
                   "between nodes; node spheres excluded from the pair)", choices=("spheres", "smooth")),
}}

DERIVED = {
    "rest_length": Key("float", "m", "rest spacing dx = L / (n_core - 1)"),
    "core_area": Key("float", "m^2", "core cross-section A = pi r_c^2"),
    "kbond": Key("float", "N/m", "axial bond stiffness E A / dx"),
    "bend_EI": Key("float", "N m^2", "bending stiffness E pi r_c^4 / 4 (0 when bend is false)"),
    "core_node_mass": Key("float", "kg", "lumped node mass rho A dx (the seed's m_i = rho A dx)"),
    "clamped_ids": Key("list", "-", "atom IDs held by the clamp (1 and 2 with bending, else 1)"),
    "tip_id": Key("int", "-", "atom ID of the tip node (n_core)"),
    "free_length": Key("float", "m", "free length of the cantilever: (n_core - 1.5) dx with bending (the clamp at the "
                       "midpoint of the held first edge), (n_core - 1) dx without"),
}


def unused(c) -> dict:
    return {} if c["bend"] else {"bend_damping": "core.bend = false (no bending, no bending dashpot)"}


def derive(c) -> dict:
    n, rc = c["n_core"], c["core_radius"]
    dx = c["core_length"] / (n - 1)
    area = math.pi * rc ** 2
    return {
        "rest_length": dx,
        "core_area": area,
        "kbond": c["core_youngs_modulus"] * area / dx,
        "bend_EI": c["core_youngs_modulus"] * math.pi * rc ** 4 / 4 if c["bend"] else 0.0,
        "core_node_mass": c["core_density"] * area * dx,
        "clamped_ids": [1, 2] if c["bend"] else [1],
        "tip_id": n,
        "free_length": (n - 1.5) * dx if c["bend"] else (n - 1) * dx,
    }


def thermo_late(c) -> list[str]:
    """Thermo keywords of fix core/contact (core.surface = "smooth"): its elastic energy, beads on the core, largest
    delta/r, dissipated energy, sum of normal forces."""
    if c["core_surface"] != "smooth":
        return []
    from jamcommon import names

    f = names.fix_output(names.CORE_CONTACT_FIX)
    return [f] + [f"{f}[{k}]" for k in (1, 2, 3, 4)]
