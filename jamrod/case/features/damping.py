"""[damping]: drag on every free particle (fix viscous, fix damping/local)."""
from __future__ import annotations

from ..keys import Key

TABLES = {"damping": {
    "viscous": Key("float", "N s/m", "global viscous drag on every free particle (fix viscous); 0 = none", min=0,
                   flat="viscous_damping"),
    "local": Key("float", "-", "Cundall's local damping on every free particle (fix damping/local): each force "
                 "component reduced by this fraction of itself against the motion; 0 = none", min=0, max=0.99,
                 flat="local_damping"),
}}
DERIVED: dict = {}


def derive(c) -> dict:
    return {}
