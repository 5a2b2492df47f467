"""[vacuum.membrane]: fix vacuum/membrane, a tube of radius R_m around the core pressed on the sleeve by p = v p_max.

A penalty wall at R_m holds the beads in; the pressure acts on the outer beads' pi r^2; the reactions go to
the core (docs/membrane.md). fix vacuum/membrane repeats the checks below at set-up. Its deck block:
templates/blocks/membrane.j2.
"""
from __future__ import annotations

import math

from jamcommon import names
from jamcommon.errors import UserError

from ..keys import Key

MODELS = ("membrane", "both")
BLOCK = "blocks/membrane.j2"
SHARED_KEYS = ("membrane_pressure",)

TABLES = {"vacuum.membrane": {
    "radius": Key("float", "m", "membrane tube radius R_m around the core centreline; 0 = the sleeve's outer radius "
                  "(a bag: the skin's node centres, 0 = the sleeve's outer radius + the node radius)", min=0),
    "kwall": Key("float", "N/m", "membrane radial penalty stiffness", min=0, min_open=True),
    "cwall": Key("float", "N s/m", "membrane radial dashpot", min=0),
    "band": Key("float", "m", "drape depth H: beads whose outer surface is within H of R_m carry the pressure", min=0),
    "chambers": Key("bool", "-", "half profile: a septum at the boundary x = vacuum_boundary_x splits the sleeve into "
                    "separate proximal/distal chambers (fix vacuum/membrane septum; needs vacuum.profile half)"),
}}

DERIVED = {
    "membrane_radius": Key("float?", "m", "the membrane's radius: vacuum.membrane.radius, or when 0 the sleeve's "
                           "outer radius (None without a membrane)", resolves=True),
}


def active(c) -> bool:
    return c["vacuum_model"] in MODELS


def inactive_reason(c) -> str:
    return f"vacuum.model = {c['vacuum_model']!r} (fix vacuum/membrane's key)"



def derive(c) -> dict:
    if not c.has("membrane"):
        return {"membrane_radius": None}
    path = c.path
    if c["dim"] != 3:
        raise UserError(f"{path}: key {c.label('vacuum_model')} = {c['vacuum_model']!r}: the membrane is a 3-D tube "
                        f"(dim = 3)")
    if c["membrane_chambers"] and c["vacuum_profile"] != "half":
        raise UserError(f"{path}: key {c.label('membrane_chambers')} = true needs vacuum_profile = 'half' (the septum "
                        f"sits at the proximal/distal boundary)")
    radius = c.inputs["membrane_radius"] or c["sleeve_outer_radius"]
    inner = c["core_radius"] + 2 * c["bead_radius"]
    if radius <= inner:
        raise UserError(f"{path}: key {c.label('membrane_radius')} = {radius:.4g} m is inside the core: it must "
                        f"exceed core radius + bead diameter = {inner:.4g} m")
    if radius < c["sleeve_outer_radius"] - 1e-12:
        raise UserError(f"{path}: key {c.label('membrane_radius')} = {radius:.4g} m cuts the sleeve (outer radius "
                        f"{c['sleeve_outer_radius']:.4g} m): beads would start outside the membrane")
    return {"membrane_radius": radius}


def work_bound(c) -> float:
    """Bound of the pressure's work (guard): every bead pushed at p_max pi r^2 across the whole radial play."""
    return (c["n_beads"] * c["membrane_pressure"] * math.pi * c["bead_radius"] ** 2
            * (c["membrane_radius"] - c["core_radius"]))


def contact_loads(c) -> list[float]:
    """The steady contact load the pressure puts on a bead: p_max pi r^2 (N)."""
    return [c["membrane_pressure"] * math.pi * c["bead_radius"] ** 2]


def modes(c) -> list:
    """The wall spring, coupling a bead to its segment's nodes."""
    from ..stability import mode

    m_b, m_n = c["bead_mass"], c["core_node_mass"]
    m_eff = m_b * m_n / (m_b + m_n)
    return [mode("membrane", c["membrane_kwall"], m_eff, c["membrane_cwall"],
                 f"membrane wall: k = {c['membrane_kwall']:.4g} N/m, m* = {m_eff:.4g} kg")]


def thermo(c) -> list[str]:
    """Thermo keywords: the fix's wall energy and its diagnostics [2] [3] [4] [6]."""
    f = names.fix_output(names.MEMBRANE_FIX)
    return [f, f"{f}[2]", f"{f}[3]", f"{f}[4]", f"{f}[6]"]
