"""[sleeve]: the bead sleeve around the core, and the one place that decides how its beads are laid out.

``bead_layout`` (derived) is ``rings`` (beads_per_node beads on a ring around each node, placed by
jamrod/case/packing.py and written into the deck), ``random`` (a random multi-layer packing of the
annulus, jamrod/case/bag_packing.py, read from sleeve.data) or ``bag`` (the same packing inside a
sealed bag, read from bag.data with the bag's nodes; set by the bag feature). Everything that places
atoms or renders them asks ``bead_layout``.
"""
from __future__ import annotations

import math

from jamcommon.errors import UserError

from ..keys import Key

TABLES = {"sleeve": {
    "enabled": Key("bool", "-", "the scene has a bead sleeve", flat="sleeve"),
    "bead_radius": Key("float", "m", "bead radius (the mean radius with size_spread)", min=0, min_open=True,
                       flat="bead_radius"),
    "bead_density": Key("float", "kg/m^3", "bead density", min=0, min_open=True, flat="bead_density"),
    "beads_per_node": Key("int", "-", "rings: beads placed around each core node", min=1, max=64,
                          flat="beads_per_node"),
    "gap": Key("float", "m", "clearance between core surface and innermost bead surface", min=0),
    "outer_beads": Key("float", "bead radii", "outer radius of the sleeve = r_c + this x r_bead", min=2),
    "packing": Key("str", "-", "rings: beads_per_node beads on a ring around each node (jamrod/case/packing.py, the "
                   "seed's); random: a random multi-layer packing of the annulus at solid_fraction "
                   "(jamrod/case/bag_packing.py, read from a data file; 3-D; a bag scene is always random)",
                   choices=("rings", "random")),
    "seed": Key("int", "-", "seed of the bead packing's random draws", min=0, flat="packing_seed"),
    "jitter": Key("float", "-", "rings: jitter of bead positions around their nominal ring sites (0 = exact rings, "
                  "1 = full cell)", min=0, max=1, flat="packing_jitter"),
    "rings": Key("int", "-", "rings: bead rings along the core, beads_per_node each; 0 = one ring per core node",
                 min=0, max=100000),
    "size_spread": Key("float", "-", "random packing: bead radii uniform in r_b (1 +- this)", min=0, max=0.5,
                       flat="bead_size_spread"),
    "solid_fraction": Key("float", "-", "random packing: bead volume / annulus volume as packed (before the vacuum "
                          "compacts it)", min=0.05, max=0.62, flat="packing_solid_fraction"),
}}

DERIVED = {
    "bead_layout": Key("str", "-", "rings | random | bag: how the beads are placed (module docstring); none without "
                       "a sleeve"),
    "sleeve_ring_count": Key("int", "-", "bead rings along the core (sleeve.rings, or n_core when 0)"),
    "bead_mass": Key("float", "kg", "bead mass rho 4/3 pi r^3 (a sphere in 2-D too)"),
    "n_beads": Key("int", "-", "number of beads (rings: rings x beads_per_node; random and bag: the packing's draw)"),
    "sleeve_inner_radius": Key("float?", "m", "annulus inner radius r_c + gap (None without a sleeve)"),
    "sleeve_outer_radius": Key("float?", "m", "annulus outer radius r_c + outer_beads r_b (None without a sleeve)"),
}

RINGS_ONLY = ("beads_per_node", "packing_jitter", "sleeve_rings")
RANDOM_ONLY = ("bead_size_spread", "packing_solid_fraction")


def unused(c) -> dict:
    if not c["sleeve"]:
        why = "sleeve.enabled = false (no beads)"
        from .. import schema

        keys = [k for k in schema.table_flats("sleeve") if k != "sleeve" and not (k == "bead_density" and c["ground"])]
        return {k: why for k in keys}
    layout = layout_of(c)
    if layout == "rings":
        return {k: "sleeve.packing = \"rings\" (the random packing's keys)" for k in RANDOM_ONLY}
    out = {k: f"beads packed at random (bead layout {layout!r}): the ring layout's keys" for k in RINGS_ONLY}
    if layout == "bag":
        out["sleeve_packing"] = "a bag's sleeve is always a random packing"
    return out


def layout_of(c) -> str:
    """rings | random | bag | none: the bead layout (module docstring), from the inputs and the features."""
    if not c["sleeve"]:
        return "none"
    if c.has("bag"):
        return "bag"
    return c["sleeve_packing"]


def derive(c) -> dict:
    rc, rb = c["core_radius"], c["bead_radius"]
    layout = layout_of(c)
    out = {"bead_layout": layout, "sleeve_ring_count": c["sleeve_rings"] or c["n_core"],
           "bead_mass": c["bead_density"] * 4.0 / 3.0 * math.pi * rb ** 3}
    if layout == "none":
        if c["core_surface"] == "smooth":
            raise UserError(f"{c.path}: key {c.label('core_surface')} = 'smooth' needs a sleeve (sleeve = false): "
                            f"there are no beads to touch the core")
        return dict(out, n_beads=0, sleeve_inner_radius=None, sleeve_outer_radius=None)
    inner, outer = rc + c["sleeve_gap"], rc + c["sleeve_outer_beads"] * rb
    if outer - inner < 2 * rb:
        raise UserError(f"{c.path}: keys {c.label('sleeve_gap')}/{c.label('sleeve_outer_beads')}: the annulus "
                        f"({inner:.4g} to {outer:.4g} m) is thinner than a bead diameter {2 * rb:.4g} m")
    out.update(sleeve_inner_radius=inner, sleeve_outer_radius=outer)
    if layout == "rings":
        out["n_beads"] = out["sleeve_ring_count"] * c["beads_per_node"]
    elif layout == "random":
        out["n_beads"] = _random_count(c, inner, outer)
    return out  # the bag derives its n_beads (its packing lies between its caps)


def _random_count(c, inner: float, outer: float) -> int:
    """The bead count of a random sleeve without a bag: the packer's draw over x = gap .. L - gap."""
    from .. import bag  # late: the packer imports numpy and scipy
    from ..packing import PackingError

    if c["dim"] != 3:
        raise UserError(f"{c.path}: key {c.label('sleeve_packing')} = 'random' needs a 3-D scene (dim = 3)")
    try:
        radii = bag._bead_radii(c, c["core_length"] - 2.0 * c["sleeve_gap"], inner=inner, outer=outer)
    except PackingError as exc:
        raise UserError(f"{c.path}: keys bead_radius/bead_size_spread/packing_solid_fraction: {exc}") from None
    return len(radii)
