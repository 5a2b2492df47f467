"""[contact]: the pair contacts of beads with beads, the core and the ground (pair gran), their law and dashpots."""
from __future__ import annotations

from ..keys import Key

TABLES = {"contact": {
    "law": Key("str", "-", "hooke: hooke/stiffness with k_base and absolute dashpots (the seed scenes; fix "
               "vacuum/contact corrects it); hertz: Hertz-Mindlin from each body's materials (Young's modulus, Poisson "
               "ratio, restitution, friction: [materials.*])", choices=("hooke", "hertz")),
    "k_base": Key("float", "N/m", "normal contact stiffness at v = 0 (bead-bead and bead-core)", min=0, min_open=True),
    "damping_normal": Key("float", "N s/m", "normal dashpot (absolute)", min=0),
    "damping_tangential": Key("float", "N s/m", "tangential dashpot (absolute), capped by Coulomb", min=0),
    "friction": Key("float", "-", "Coulomb friction coefficient (bead-bead; every pair with law hooke)", min=0,
                    flat="friction"),
    "tangential": Key("str", "-", "tangential law of the pair: no_history (viscous, capped by Coulomb: no static "
                      "friction) or history (tangential spring kt = k_base, capped by Coulomb: static friction; not "
                      "with fix vacuum/contact)", choices=("no_history", "history")),
    "force_scale": Key("float", "-", "hertz: the stability estimate takes contacts at this x the largest steady "
                       "contact load (membrane pressure on a bead, its weight, the tip load)", min=1),
}}
DERIVED: dict = {}


def active(c) -> bool:
    return c["sleeve"] or c["ground"]


def inactive_reason(c) -> str:
    return "sleeve.enabled = false and ground.enabled = false (no contacts)"


def unused(c) -> dict:
    if c["contact_law"] == "hooke":
        return {"contact_force_scale": "contact.law = \"hooke\" (the Hertz contacts' step estimate)"}
    return {}


def derive(c) -> dict:
    return {}
