"""Command-line values shared by the subcommands that run LIGGGHTS (run, sweep)."""
from __future__ import annotations

from jamcommon.errors import UserError


def parse_variables(items) -> dict:
    """--var NAME=VALUE strings -> {NAME: VALUE} (LIGGGHTS -var values, kept as text)."""
    out = {}
    for text in items:
        if "=" not in text:
            raise UserError(f"--var {text!r}: expected NAME=VALUE")
        key, value = text.split("=", 1)
        out[key.strip()] = value.strip()
    return out
