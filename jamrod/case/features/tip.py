"""[tip]: the constant tip force (the seed's probe), its start and ramp, and the k_eff twin's extra force."""
from __future__ import annotations

from ..keys import Key
from .scene import check_plane

TABLES = {"tip": {
    "force": Key("vec3", "N", "constant force on the tip node"),
    "force_start": Key("float", "s", "the tip force is applied from this time on (0: from the start); with a "
                       "loading protocol, when the protocol starts", min=0),
    "force_ramp": Key("float", "s", "the tip force ramps linearly to full over this time after force_start", min=0),
    "force_delta": Key("vec3", "N", "extra tip force of the second run of a k_eff pair (sweeps)"),
}}
DERIVED: dict = {}


def unused(c) -> dict:
    if c["load_max"] > 0:
        return {"tip_force_ramp": "a loading protocol (load.max > 0) drives the tip instead of the constant force"}
    return {}


def derive(c) -> dict:
    for flat in ("tip_force", "tip_force_delta"):
        check_plane(c, flat)
    return {}
