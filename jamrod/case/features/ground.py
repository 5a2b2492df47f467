"""[ground]: a ground plane y = ground.y (fix wall/gran, material type 3, not vacuum-scaled)."""
from __future__ import annotations

from ..keys import Key

TABLES = {"ground": {
    "enabled": Key("bool", "-", "the scene has a ground plane y = ground.y", flat="ground"),
    "y": Key("float", "m", "ground plane height"),
    "k": Key("float", "N/m", "ground normal stiffness (contact.law = \"hooke\"; not vacuum-scaled)", min=0,
             min_open=True),
    "damping_normal": Key("float", "N s/m", "ground normal dashpot (absolute)", min=0),
    "damping_tangential": Key("float", "N s/m", "ground tangential dashpot (absolute)", min=0),
    "friction": Key("float", "-", "ground Coulomb friction coefficient (with law hertz also that of the type pairs "
                    "that never touch)", min=0),
}}

DERIVED = {
    "ground_y": Key("float?", "m", "the scene's ground height: ground.y, None without a ground", resolves=True),
}


def unused(c) -> dict:
    if c["ground"]:
        return {}
    why = "ground.enabled = false (no ground)"
    out = {k: why for k in ("ground_y", "ground_k", "ground_damping_normal", "ground_damping_tangential")}
    if not (c.has("contact") and c["contact_law"] == "hertz"):
        out["ground_friction"] = why
    return out


def derive(c) -> dict:
    return {"ground_y": c.inputs["ground_y"] if c["ground"] else None}
