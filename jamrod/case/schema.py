"""Every case key by its two names, gathered from the feature modules (jamrod/case/features/).

``KEYS`` maps each flat name (``vacuum_level``) to its Key, whose ``table`` and ``name`` say where it
lives (``[vacuum] level``); ``DOTTED`` maps ``table.key`` back to the flat name; ``FLAT_TO_TABLE`` is
the documented mapping of old flat case files (docs/cases.md). ``DERIVED`` has every derived value.
"""
from __future__ import annotations

from dataclasses import replace

from .features import BY_NAME, FEATURES, MODEL_NAMES, name_of
from .keys import Key

META_KEYS = ("base",)   # a case file's own key: the case it inherits from


def flat_name(table: str, name: str) -> str:
    """A key's flat name: its explicit ``flat``, else ``<last part of the table>_<key>`` (``description``: itself)."""
    key = _TABLE_KEYS[table][name]
    if key.flat:
        return key.flat
    return f"{table.rsplit('.', 1)[-1]}_{name}" if table else name


def _build():
    keys, dotted, owner, tables, derived, derived_owner = {}, {}, {}, {}, {}, {}
    for module in FEATURES:
        for table, entries in module.TABLES.items():
            tables[table] = module
            for name, key in entries.items():
                if table == "vacuum" and name == "model":
                    key = replace(key, choices=MODEL_NAMES)
                flat = key.flat or (f"{table.rsplit('.', 1)[-1]}_{name}" if table else name)
                full = replace(key, table=table, name=name, flat=flat)
                if flat in keys or full.dotted in dotted:
                    raise AssertionError(f"case key {flat} ({full.dotted}) is declared twice")
                keys[flat], dotted[full.dotted], owner[flat] = full, flat, name_of(module)
        for name, key in module.DERIVED.items():
            if name in derived or (name in keys and not key.resolves):
                raise AssertionError(f"derived value {name} is declared twice (or shadows an input unannounced)")
            derived[name], derived_owner[name] = replace(key, name=name), name_of(module)
    return keys, dotted, owner, tables, derived, derived_owner


KEYS, DOTTED, OWNER, TABLE_OWNER, DERIVED, DERIVED_OWNER = _build()
_TABLE_KEYS = {t: m.TABLES[t] for t, m in TABLE_OWNER.items()}
TABLES = tuple(TABLE_OWNER)                                  # in the feature modules' order
FLAT_TO_TABLE = {flat: key.dotted for flat, key in KEYS.items()}

# Values the loader sets beside the features' derived ones.
IDENTITY = {
    "case": Key("str", "-", "case name: the case file's stem"),
    "source": Key("str", "-", "path of the case file"),
    "overrides": Key("dict", "-", "the --set values applied over the file's (flat names)"),
    "features": Key("list", "-", "the feature modules the scene has (jamrod/case/features/), in derivation order"),
    "fidelity_preset": Key("dict?", "-", "the preset's n_core, dt fraction and resulting dt (None for custom)"),
}


def table_flats(table: str) -> list[str]:
    """The flat names of a table's keys, in the table's order."""
    return [flat_name(table, name) for name in _TABLE_KEYS[table]]


def lookup(name: str) -> str | None:
    """The flat name of key ``name`` given flat or as ``table.key``; None when it is no case key."""
    if name in KEYS:
        return name
    return DOTTED.get(name)


def similar(name: str, limit: int = 6) -> list[str]:
    """Keys that look like ``name`` (same first word, flat or in the same table), as table.key."""
    head = name.replace(".", "_").split("_")[0]
    table = name.rsplit(".", 1)[0] if "." in name else None
    out = [k.dotted for flat, k in KEYS.items() if flat.split("_")[0] == head or (table and k.table == table)]
    return out[:limit]


def describe(name: str) -> str:
    """'meaning (unit)' of a key or derived value (flat name)."""
    key = KEYS.get(name) or DERIVED.get(name) or IDENTITY[name]
    return f"{key.doc} ({key.unit})"


def module(name: str):
    return BY_NAME[name]
