"""The case's description (a top-level key) and [scene]: the scene's dimension and gravity."""
from __future__ import annotations

from jamcommon.errors import UserError

from ..keys import Key

TABLES = {"": {"description": Key("str", "-", "what the scene shows")}, "scene": {
    "dim": Key("int", "-", "2 (x-y plane) or 3", choices=(2, 3), flat="dim"),
    "gravity": Key("vec3", "m/s^2", "gravitational acceleration", flat="gravity"),
}}
DERIVED: dict = {}


def check_plane(c, flat: str) -> None:
    """UserError when a vector key has a z component in a 2-D scene."""
    if c["dim"] == 2 and c[flat][2] != 0.0:
        raise UserError(f"{c.path}: key {c.label(flat)} has a z component {c[flat][2]} in a 2-D case")


def derive(c) -> dict:
    check_plane(c, "gravity")
    return {}
