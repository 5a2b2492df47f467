"""[vacuum.contact]: fix vacuum/contact, the vacuum as a stiffer contact: k(v) = k_base (1 + gain v).

The fix scales the normal stiffness of a hooke/stiffness pair (no_history) on contacts involving beads,
at each contact's level (vacuum.mix of its pair's). Its deck block: templates/blocks/vacuum.j2.
"""
from __future__ import annotations

from jamcommon import names
from jamcommon.errors import UserError

from ..keys import Key

MODELS = ("contact", "both")
BLOCK = "blocks/vacuum.j2"
SHARED_KEYS = ("vacuum_mix",)

TABLES = {"vacuum.contact": {
    "gain": Key("float", "-", "gamma in k(v) = k_base (1 + gamma v)", min=0, flat="vacuum_gain"),
    "safety": Key("float", "-", "fix vacuum/contact refuses dt above this fraction of the contact's critical step",
                  min=0, max=1, min_open=True, flat="vacuum_safety"),
}}
DERIVED: dict = {}


def active(c) -> bool:
    return c["vacuum_model"] in MODELS


def inactive_reason(c) -> str:
    return f"vacuum.model = {c['vacuum_model']!r} (fix vacuum/contact's key)"


def derive(c) -> dict:
    if not c.has("vacuum_contact"):
        return {}
    path, model = c.path, c["vacuum_model"]
    if c["contact_law"] == "hertz":
        raise UserError(f"{path}: key {c.label('contact_law')} = 'hertz' with vacuum_model = {model!r}: fix "
                        f"vacuum/contact scales a hooke/stiffness pair only (use contact_law = 'hooke', or "
                        f"vacuum_model 'membrane' or 'none')")
    if c["core_surface"] == "smooth" and c["sleeve"]:
        raise UserError(f"{path}: key {c.label('core_surface')} = 'smooth' with vacuum_model = {model!r}: fix "
                        f"vacuum/contact does not scale fix core/contact's bead-core contacts (use "
                        f"core_surface = 'spheres', or vacuum_model 'membrane' or 'none')")
    if c["contact_tangential"] == "history":
        raise UserError(f"{path}: key {c.label('contact_tangential')} = 'history' with vacuum_model = {model!r}: "
                        f"fix vacuum/contact corrects a no_history pair only (use 'membrane' or 'no_history')")
    return {}


def contact_stiffness_factor(c) -> float:
    """k(v_max) / k_base of the stiffest contact: 1 + gain v_max."""
    return 1.0 + c["vacuum_gain"] * c["vacuum_level_max"]


def thermo(c) -> list[str]:
    """Thermo keywords: the fix's contact energy and [1..3] diagnostics."""
    f = names.fix_output(names.CONTACT_FIX)
    return [f, f"{f}[1]", f"{f}[2]", f"{f}[3]"]


def dump_columns(c) -> list[str]:
    """Per-atom dump columns: each bead's level."""
    return [names.fix_output(names.CONTACT_FIX)]
