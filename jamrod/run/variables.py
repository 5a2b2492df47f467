"""`--var NAME=VALUE`: LIGGGHTS -var overrides of a deck's inputs, checked against the deck and the case.

A deck's inputs are ``index`` variables (``-var`` overrides them); its geometry and derived values are
``equal`` variables, baked into the atom positions, which LIGGGHTS refuses to redefine. So a ``--var``
is refused, naming the reason, when

- the deck defines no variable of that name (``--var stepz=100``: the names it does define are listed);
- the variable is an ``equal`` one (``--var n_core=41``: a --set re-renders the deck with it);
- the value is not a number (``--var steps=abc``), or ``steps`` not a whole number >= 1;
- the variable is a case key (``dt``, ``vacuum_level``, ``contact_k_base``...) and the case with that
  value fails its checks: the key's range, and the runner's stability check re-runs on it (``--var
  dt=0.01`` is refused as ``--set dt=0.01`` would be, unless --force). The run records the values
  used (run.json and summary.json: ``dt`` and ``variables``).
"""
from __future__ import annotations

import math
import re

from jamcommon.errors import UserError

_DECLARED = re.compile(r"^variable\s+(\S+)\s+(index|equal)\b", re.M)
INTEGER_INPUTS = ("steps", "dump_every", "thermo_every", "restart_every", "guard_every", "settle_every",
                  "settle_window", "load_cycles")


def deck_variables(deck_text: str) -> dict[str, str]:
    """{name: "index" | "equal"} of the deck's variables (the first definition of each)."""
    out: dict[str, str] = {}
    for name, style in _DECLARED.findall(deck_text):
        out.setdefault(name, style)
    return out


def _number(name: str, text: str):
    """The value as an int (whole-number inputs) or a finite float; UserError naming the variable."""
    try:
        value = float(text)
    except ValueError:
        raise UserError(f"--var {name}={text}: not a number") from None
    if not math.isfinite(value):
        raise UserError(f"--var {name}={text}: not a finite number")
    if name in INTEGER_INPUTS:
        if not value.is_integer() or value < 1:
            raise UserError(f"--var {name}={text}: a whole number >= 1 (steps of the run)")
        return int(value)
    return value


def check(deck_text: str, variables: dict) -> tuple[dict, dict]:
    """(the variables as numbers, the ones that are case keys as --set-style overrides); UserError otherwise."""
    from ..case import schema

    declared = deck_variables(deck_text)
    values, keys = {}, {}
    for name, text in (variables or {}).items():
        style = declared.get(name)
        if style is None:
            inputs = ", ".join(n for n, s in declared.items() if s == "index")
            raise UserError(f"--var {name}={text}: the deck defines no variable {name!r}; its inputs (index "
                            f"variables) are: {inputs}")
        if style == "equal":
            raise UserError(f"--var {name}={text}: {name} is baked into the deck (an equal variable: the geometry and "
                            f"derived values set the atoms' positions and masses), so LIGGGHTS cannot redefine it; "
                            f"--set {name}={text} re-renders the deck with it" + ("" if schema.lookup(name) else
                                                                                  " (through the keys it derives from)"))
        values[name] = _number(name, str(text))
        if schema.lookup(name) is not None:
            keys[name] = values[name]
    return values, keys
