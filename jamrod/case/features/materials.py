"""[materials.<body>]: each body's material for Hertz-Mindlin contacts (contact.law = "hertz"), and the per-type lists.

Types: core, bead, ground (a material without atoms), and with a bag its skin and cap nodes. The pair of
materials sets each contact: restitution of a pair is that of the softer body (lower Young's modulus; the
mean of the two when equal), since the softer body takes most of the contact's strain energy and so its
losses set the rebound, as its modulus sets the stiffness. Friction is a property of the pair of surfaces:
bead-bead ``contact.friction``, bead-core ``materials.core.friction``, anything on the ground
``ground.friction``, bead-skin and bead-cap their materials'.
"""
from __future__ import annotations

from ..keys import Key

_NU = dict(min=0, max=0.5)
_E = dict(min=0, min_open=True)
_REST = dict(min=0, max=1, min_open=True)

TABLES = {
    "materials.bead": {
        "youngs_modulus": Key("float", "Pa", "bead Young's modulus (Hertz contacts)", **_E),
        "poisson_ratio": Key("float", "-", "bead Poisson ratio", **_NU),
        "restitution": Key("float", "-", "bead coefficient of restitution", **_REST),
    },
    "materials.core": {
        "poisson_ratio": Key("float", "-", "core Poisson ratio (its Young's modulus is core.youngs_modulus)", **_NU),
        "restitution": Key("float", "-", "core coefficient of restitution", **_REST),
        "friction": Key("float", "-", "Coulomb friction coefficient of a bead on the core (hertz; hooke uses "
                        "contact.friction for every pair)", min=0),
    },
    "materials.ground": {
        "youngs_modulus": Key("float", "Pa", "ground Young's modulus (Hertz contacts)", **_E),
        "poisson_ratio": Key("float", "-", "ground Poisson ratio", **_NU),
        "restitution": Key("float", "-", "ground coefficient of restitution", **_REST),
    },
    "materials.skin": {
        "youngs_modulus": Key("float", "Pa", "skin Young's modulus E_m (the bag's in-plane elasticity and bead contacts)",
                              **_E),
        "poisson_ratio": Key("float", "-", "skin Poisson ratio", **_NU),
        "density": Key("float", "kg/m^3", "skin density (node mass = rho t x its share of the skin's area)", **_E),
        "friction": Key("float", "-", "Coulomb friction coefficient of a bead on the skin", min=0),
        "restitution": Key("float", "-", "skin coefficient of restitution", **_REST),
    },
    "materials.cap": {
        "youngs_modulus": Key("float", "Pa", "Young's modulus of the bag's rigid end caps (their bead contacts)", **_E),
        "poisson_ratio": Key("float", "-", "end caps' Poisson ratio", **_NU),
        "friction": Key("float", "-", "Coulomb friction coefficient of a bead on an end cap", min=0),
        "restitution": Key("float", "-", "end caps' coefficient of restitution", **_REST),
    },
}

DERIVED = {
    "material_youngs_modulus": Key("list", "Pa", "Young's modulus per type (core, bead, ground; skin and cap nodes in "
                                   "a bag scene)"),
    "material_poisson_ratio": Key("list", "-", "Poisson ratio per type (core, bead, ground; skin and cap nodes in a "
                                  "bag scene)"),
    "material_restitution": Key("list", "-", "restitution per type pair (3x3, 5x5 in a bag scene): the softer body's"),
    "material_friction": Key("list", "-", "Coulomb coefficient per type pair (3x3, 5x5 in a bag scene; hertz decks)"),
}

HERTZ_ONLY = ("bead_youngs_modulus", "bead_poisson_ratio", "bead_restitution", "core_poisson_ratio",
              "core_restitution", "core_friction", "ground_youngs_modulus", "ground_poisson_ratio",
              "ground_restitution")
BAG_ONLY = ("skin_youngs_modulus", "skin_poisson_ratio", "skin_density", "skin_friction", "skin_restitution",
            "cap_youngs_modulus", "cap_poisson_ratio", "cap_friction", "cap_restitution")


def unused(c) -> dict:
    out = {}
    if not c.has("contact"):
        out.update({k: "sleeve.enabled = false and ground.enabled = false (no contacts)" for k in HERTZ_ONLY})
    elif c["contact_law"] == "hooke":
        out.update({k: "contact.law = \"hooke\" (materials are Hertz-Mindlin's)" for k in HERTZ_ONLY})
    if not c.has("bag"):
        out.update({k: f"vacuum.model = {c['vacuum_model']!r} (the bag's skin and caps)" for k in BAG_ONLY})
    return out


def derive(c) -> dict:
    """The per-type lists and pair matrices (module docstring)."""
    youngs = [c["core_youngs_modulus"], c["bead_youngs_modulus"], c["ground_youngs_modulus"]]
    poisson = [c["core_poisson_ratio"], c["bead_poisson_ratio"], c["ground_poisson_ratio"]]
    rest = [c["core_restitution"], c["bead_restitution"], c["ground_restitution"]]
    mu_g = c["ground_friction"]
    mu = [[c["friction"], c["core_friction"], mu_g], [c["core_friction"], c["friction"], mu_g], [mu_g, mu_g, mu_g]]
    if c.has("bag"):  # types 4 and 5: the skin's nodes and the end caps' nodes, each its material
        youngs += [c["skin_youngs_modulus"], c["cap_youngs_modulus"]]
        poisson += [c["skin_poisson_ratio"], c["cap_poisson_ratio"]]
        rest += [c["skin_restitution"], c["cap_restitution"]]
        mu = [row + [mu_g, mu_g] for row in mu] + [[mu_g] * 5, [mu_g] * 5]
        mu[1][3] = mu[3][1] = c["skin_friction"]
        mu[1][4] = mu[4][1] = c["cap_friction"]
    n = len(youngs)
    e = [[rest[i] if youngs[i] < youngs[j] else rest[j] if youngs[j] < youngs[i] else 0.5 * (rest[i] + rest[j])
          for j in range(n)] for i in range(n)]
    return {"material_youngs_modulus": youngs, "material_poisson_ratio": poisson,
            "material_restitution": e, "material_friction": mu}
