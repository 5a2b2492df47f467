"""Case files: finding them, reading their tables (or old flat keys) and following their ``base`` chain.

A case file is TOML: ``base = "other_case"`` (the case it inherits; ``defaults`` when absent, the
root), ``description``, then one table per concern (``[core]``, ``[vacuum]``, ``[vacuum.membrane]``,
``[materials.bead]``...; jamrod/case/features/ has them all, docs/cases.md lists them). A case states
only what differs from its base. A file of the older flat layout (``n_core = 21`` at the top level) is
read through the flat-name mapping (``schema.FLAT_TO_TABLE``); a file may mix both.

``base`` is looked up beside the file first, then in the project's cases/ folder, so a case file
copied anywhere still finds ``defaults`` and the project's cases.
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from jamcommon.errors import UserError

from ..paths import CASES_DIR
from . import schema
from .keys import check_value, label

DEFAULTS = "defaults"


def case_path(name_or_path: str | Path) -> Path:
    """cases/<name>.toml for a bare name, else the path itself; UserError if missing."""
    p = Path(name_or_path)
    path = p if (p.suffix == ".toml" or p.parent != Path(".")) else CASES_DIR / f"{p}.toml"
    if not path.is_file():
        known = ", ".join(sorted(list_cases())) or "none"
        raise UserError(f"case file {path} not found (cases in {CASES_DIR}: {known})")
    return path


def list_cases(cases_dir: Path = CASES_DIR) -> list[str]:
    """Names of the case files in cases/ (sweep files and defaults excluded)."""
    names = []
    for p in sorted(Path(cases_dir).glob("*.toml")):
        if p.stem == DEFAULTS:
            continue
        try:
            data = tomllib.loads(p.read_text())
        except (tomllib.TOMLDecodeError, OSError):
            names.append(p.stem)
            continue
        if "sweep" not in data:
            names.append(p.stem)
    return names


def read_toml(path: Path) -> dict:
    try:
        return tomllib.loads(Path(path).read_text())
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{path}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read ({exc.strerror})") from None


def base_path(path: Path, base: str) -> Path:
    """The file ``base`` names: beside ``path``, else in the project's cases/; UserError naming both places."""
    here = path.parent / f"{base}.toml"
    if here.is_file():
        return here
    project = CASES_DIR / f"{base}.toml"
    if project.is_file():
        return project
    where = f"{here}" if here.resolve() == project.resolve() else f"{here} nor {project}"
    raise UserError(f"{path}: key 'base' names {base!r}, but there is no {where}")


def check_entry(source: str, name: str, value: Any) -> tuple[str, Any]:
    """(flat name, value checked against its key) of an entry ``name`` (flat or table.key); UserError otherwise."""
    flat = schema.lookup(name)
    if flat is None:
        close = schema.similar(name)
        hint = f" (similar keys: {', '.join(close)})" if close else ""
        raise UserError(f"{source}: unknown key '{name}'{hint}")
    key = schema.KEYS[flat]
    return flat, check_value(f"{source}: key {label(flat, key.dotted, name)}", key, value)


def entries(path: Path, data: dict) -> list[tuple[str, str, Any]]:
    """(name as written: flat or table.key, its table path, value) of every entry of a file's TOML."""
    out = []

    def walk(table: str, items: dict):
        for key, value in items.items():
            name = f"{table}.{key}" if table else key
            if isinstance(value, dict):
                if name not in schema.TABLE_OWNER and not any(t.startswith(name + ".") for t in schema.TABLES):
                    known = ", ".join(f"[{t}]" for t in schema.TABLES if t)
                    raise UserError(f"{path}: unknown table [{name}] (tables: {known})")
                walk(name, value)
            elif table and table not in schema.TABLE_OWNER:
                raise UserError(f"{path}: unknown key '{name}': [{table}] holds tables only")
            else:
                out.append((name, table, value))

    walk("", data)
    return out


def load_chain(path: Path, seen: tuple = ()) -> tuple[dict, dict]:
    """({flat: value}, {flat: spelling}) of the file over its base's (recursively), checked key by key."""
    if path.resolve() in seen:
        raise UserError(f"{path}: 'base' chain loops back onto itself")
    data = read_toml(path)
    base = data.pop("base", None if path.stem == DEFAULTS else DEFAULTS)
    if "sweep" in data:
        raise UserError(f"{path} is a sweep file, not a case: run it with `jamrod sweep {path.stem}`")
    values, spelled = {}, {}
    if base is not None:
        if not isinstance(base, str):
            raise UserError(f"{path}: key 'base' must be a case name, got {base!r}")
        bv, bs = load_chain(base_path(path, base), seen + (path.resolve(),))
        values.update(bv)
        spelled.update(bs)
    for name, _table, value in entries(path, data):
        flat, checked = check_entry(str(path), name, value)
        values[flat], spelled[flat] = checked, name
    return values, spelled
