"""[vacuum]: the vacuum's levels over the sleeve and the model that confines it (vacuum.model).

vacuum.model chooses the confinement: each model is a feature module with its own sub-table
``[vacuum.<model>]`` (vacuum_contact: fix vacuum/contact's stiffness scaling; membrane: fix
vacuum/membrane's pressed tube; bag: fix membrane/bag's sealed skin) that lists the model names it
serves in ``MODELS`` ("both" is contact and membrane together); "none" has no vacuum fix. The levels
(uniform or half, their ramp, how a bead is tagged) are this module's, shared by every model.
"""
from __future__ import annotations

from jamcommon.errors import UserError

from ..keys import Key

TABLES = {"vacuum": {
    "model": Key("str", "-", "the confinement: contact: fix vacuum/contact (stiffness scaling); membrane: fix "
                 "vacuum/membrane (confining pressure); both; bag: a sealed elastic skin with end caps around a "
                 "multi-layer packing (fix membrane/bag, docs/bag.md); none: no vacuum fix"),  # choices: the models
    "profile": Key("str", "-", "uniform: one level; half: proximal/distal levels", choices=("uniform", "half")),
    "level": Key("float", "-", "uniform vacuum level v", min=0, max=1),
    "level_proximal": Key("float", "-", "level of beads with x < boundary (half profile)", min=0, max=1),
    "level_distal": Key("float", "-", "level of beads with x >= boundary (half profile)", min=0, max=1),
    "boundary_fraction": Key("float", "-", "proximal/distal boundary as a fraction of L", min=0, max=1),
    "mix": Key("str", "-", "level of a contact from its pair's levels (fix vacuum/contact)",
               choices=("max", "mean", "min")),
    "tag": Key("str", "-", "static: a bead keeps the level of its start position; dynamic: of its current one",
               choices=("static", "dynamic")),
    "ramp_time": Key("float", "s", "levels ramp linearly from 0 over this time; 0 = applied at t = 0", min=0),
    "pressure": Key("float", "Pa", "vacuum pressure p_max at level 1 (membrane and bag: p = v p_max)", min=0,
                    flat="membrane_pressure"),
}}

DERIVED = {
    "vacuum_level_max": Key("float", "-", "highest vacuum level of the scene (0 without a vacuum)"),
    "vacuum_boundary_x": Key("float", "m", "proximal/distal boundary x = boundary_fraction L (a bag's septum: the core "
                             "node nearest it)"),
}

SWITCHES = ("vacuum_model",)  # the key that turns the vacuum on is used whatever its value
SHARED = ("vacuum_mix", "membrane_pressure")  # keys used only by the models that name them in SHARED_KEYS


def active(c) -> bool:
    return c["vacuum_model"] != "none"


def inactive_reason(c) -> str:
    return "vacuum.model = \"none\""


def unused(c) -> dict:
    model = f"vacuum.model = {c['vacuum_model']!r}"
    out = {k: f"{model} (a key of the models that use it)" for k in SHARED
           if not any(k in getattr(m, "SHARED_KEYS", ()) for m in c.active_modules())}
    half = ("vacuum_level_proximal", "vacuum_level_distal", "vacuum_boundary_fraction")
    if c["vacuum_profile"] == "uniform":
        out.update({k: "vacuum.profile = \"uniform\" (the half profile's key)" for k in half})
    else:
        out["vacuum_level"] = "vacuum.profile = \"half\" (it uses level_proximal and level_distal)"
    return out


def levels(c) -> list[float]:
    if not c.has("vacuum"):
        return [0.0]
    if c["vacuum_profile"] == "uniform":
        return [c["vacuum_level"]]
    return [c["vacuum_level_proximal"], c["vacuum_level_distal"]]


def derive(c) -> dict:
    if c.has("vacuum") and not c["sleeve"]:
        raise UserError(f"{c.path}: key {c.label('vacuum_model')} = {c['vacuum_model']!r} needs a sleeve "
                        f"(sleeve = false): set vacuum_model = \"none\"")
    # a model may move the boundary (a bag's septum sits on a core node): the first that says so
    x = next((m.boundary_x(c) for m in c.active_modules() if hasattr(m, "boundary_x")), None)
    return {"vacuum_level_max": max(levels(c)),
            "vacuum_boundary_x": c["vacuum_boundary_fraction"] * c["core_length"] if x is None else x}
