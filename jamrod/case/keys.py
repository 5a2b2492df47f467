"""A case key: its type, unit, range and meaning, written once, and the check of a value against it.

Every key lives in one table of a feature module (``jamrod/case/features/``) and has two names: its
table name ``table.key`` (``vacuum.level``), which the case files use, and its flat name
(``vacuum_level``), which older flat case files, ``--set`` and the resolved case's attributes use
(``case.vacuum_level``). Errors name the key as the user wrote it and end with both names of every
key they mention: ``--set: key 'vacuum_level' = 1.5 out of range: must be <= 1 (-) (flat names:
vacuum_level = vacuum.level)``.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

from jamcommon.errors import UserError


@dataclass(frozen=True)
class Key:
    """One case key (inputs) or derived value: type, unit, meaning and, for inputs, the allowed values.

    type: "int" "float" "bool" "str" "vec3" (inputs); derived values also "list" "dict" and "?" for
    may-be-None. flat: the flat name when it is not the default ``<last table part>_<key>``.
    resolves: a derived value that gives the scene's value of the input of the same flat name (the
    input itself stays as given, in ``case.inputs``).
    """

    type: str
    unit: str
    doc: str
    min: float | None = None
    max: float | None = None
    choices: tuple = ()
    min_open: bool = False       # min is exclusive
    flat: str | None = None
    resolves: bool = False
    # filled in by the registry (jamrod.case.schema): the table and the key's name in it
    table: str = field(default="", compare=False)
    name: str = field(default="", compare=False)

    @property
    def dotted(self) -> str:
        """``table.key``."""
        return f"{self.table}.{self.name}" if self.table else self.name


def label(flat: str, dotted: str, spelled: str | None) -> str:
    """How an error names a key: as the user wrote it (flat or table.key; table.key when not written)."""
    return f"'{spelled or dotted}'"


_QUOTED = re.compile(r"'([a-z][A-Za-z0-9_.]*)'")
_COMPOUND = re.compile(r"(?<![\w.'])([a-z][a-z0-9]*(?:_[A-Za-z0-9]+)+)(?![\w.'])")


def with_table_names(message: str, keys: dict) -> str:
    """``message`` with both names of every key it mentions (quoted, or a flat name with an underscore) whose
    other name it lacks: ``... (flat names: load_max = load.max)``. ``keys``: {flat name: Key}."""
    dotted = {k.dotted: flat for flat, k in keys.items()}
    found = []
    for name in _QUOTED.findall(message) + _COMPOUND.findall(message):
        flat = name if name in keys else dotted.get(name)
        if flat is None or flat == keys[flat].dotted or flat in found:
            continue
        other = keys[flat].dotted if name == flat else flat
        if not _mentions(message, other):
            found.append(flat)
    if not found:
        return message
    return message + " (flat names: " + ", ".join(f"{f} = {keys[f].dotted}" for f in found) + ")"


def _mentions(message: str, name: str) -> bool:
    return re.search(r"(?<![\w.])" + re.escape(name) + r"(?![\w.])", message) is not None


def check_value(where: str, spec: Key, value: Any) -> Any:
    """The value converted to its key's type; UserError naming ``where`` (file and key) otherwise."""
    t = spec.type
    if t == "bool":
        if not isinstance(value, bool):
            raise UserError(f"{where} must be true or false, got {value!r}")
        return value
    if t == "str":
        if not isinstance(value, str):
            raise UserError(f"{where} must be a string, got {value!r}")
    elif t == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise UserError(f"{where} must be an integer, got {value!r}")
    elif t == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise UserError(f"{where} must be a number ({spec.unit}), got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise UserError(f"{where} must be finite, got {value!r}")
    elif t == "vec3":
        if (not isinstance(value, (list, tuple)) or len(value) != 3
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            raise UserError(f"{where} must be a list of 3 numbers ({spec.unit}), got {value!r}")
        return [float(v) for v in value]
    if spec.choices and value not in spec.choices:
        raise UserError(f"{where} must be one of {', '.join(map(str, spec.choices))}, got {value!r}")
    if spec.min is not None and (value < spec.min or (spec.min_open and value == spec.min)):
        op = ">" if spec.min_open else ">="
        raise UserError(f"{where} = {value!r} out of range: must be {op} {spec.min} ({spec.unit})")
    if spec.max is not None and value > spec.max:
        raise UserError(f"{where} = {value!r} out of range: must be <= {spec.max} ({spec.unit})")
    return value
