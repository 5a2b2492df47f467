"""load_case: a case file (and its base chain), the fidelity preset and --set values, resolved to a Case.

    case = load_case("3d_half_jammed", {"vacuum_level_distal": 0.7})   # flat names or table.key

The inputs are checked key by key (type, range, choices: errors name file, key, value, range and
unit), every feature module derives its values in turn (jamrod/case/features/, checks of key
combinations naming the keys), and a ``--set`` of a key the scene does not use is refused with the
reason (``refuse_unused``): it would leave the rendered deck as it is while the run folder is named as
if it changed.
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from jamcommon.errors import UserError

from ..paths import REPO_ROOT
from . import fidelity, files, schema
from .case import Case, View
from .features import FEATURES, is_active, name_of
from .keys import with_table_names


def parse_override(text: str) -> tuple[str, Any]:
    """'key=value' (key flat or table.key; value in TOML syntax, bare words taken as strings) -> (key, value)."""
    if "=" not in text:
        raise UserError(f"--set {text!r}: expected key=value")
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def load_case(name_or_path: str | Path, overrides: dict | None = None, refuse_unused: bool = True) -> Case:
    """Read, check and resolve a case: a ``Case`` in SI units (module docstring).

    ``overrides`` ({key: value}, flat names or table.key, e.g. from ``--set``) are checked like file
    values and win over them. Raises UserError naming the file and key for an unknown key, a wrong
    type, a value out of range, an inconsistent combination or (refuse_unused) an override the scene
    does not use.
    """
    try:
        return _load(name_or_path, overrides, refuse_unused)
    except UserError as exc:
        raise UserError(with_table_names(str(exc), schema.KEYS)) from None


def _load(name_or_path, overrides: dict | None, refuse_unused: bool) -> Case:
    path = files.case_path(name_or_path)
    values, spelled = files.load_chain(path)
    given = {}
    for key, value in (overrides or {}).items():
        flat, checked = files.check_entry("--set", key, value)
        values[flat], spelled[flat], given[flat] = checked, key, checked
    missing = [k for k in schema.KEYS if k not in values]
    if missing:
        raise UserError(f"{path}: missing keys {', '.join(schema.KEYS[k].dotted for k in missing)} (and not in "
                        f"{files.DEFAULTS}.toml)")
    preset = None
    if values["fidelity"] != "custom":
        values, preset = fidelity.apply(values, given, lambda v: resolve(v, path, given, spelled))
    case = resolve(values, path, given, spelled, preset)
    if refuse_unused and given:
        check_used(case, given)
    return case


def _shown(path: Path) -> str:
    """The case file's path as params.json records it: relative to the repository for the project's own
    cases (so a checked-in params.json does not depend on where the checkout lives), else absolute."""
    resolved = Path(path).resolve()
    try:
        return resolved.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(resolved)


def source_path(source: str) -> Path:
    """The case file a resolved case's ``source`` names (the inverse of ``_shown``)."""
    path = Path(source)
    return path if path.is_absolute() else REPO_ROOT / path


def resolve(values: dict, path: Path, overrides: dict, spelled: dict, preset: dict | None = None) -> Case:
    """The Case of checked inputs: every feature module's derived values in turn (none may set a value twice)."""
    probe = View(values, {}, (), path, overrides, spelled)
    features = tuple(name_of(m) for m in FEATURES if is_active(m, probe))
    derived = {"case": path.stem, "source": _shown(path), "overrides": dict(overrides), "features": list(features),
               "fidelity_preset": preset}
    for module in FEATURES:
        out = module.derive(View(values, derived, features, path, overrides, spelled))
        twice = [k for k in out if k in derived]
        undeclared = [k for k in out if k not in schema.DERIVED]
        if twice or undeclared:
            raise AssertionError(f"{name_of(module)}.derive sets {twice or undeclared}: "
                                 f"{'already derived' if twice else 'not declared in any DERIVED'}")
        derived.update(out)
    missing = [k for k in schema.DERIVED if k not in derived]
    if missing:
        raise AssertionError(f"derived values nobody set: {missing}")
    return Case(values, derived, features, path, overrides, spelled)


def check_used(case: Case, overrides: dict) -> None:
    """UserError naming every override of a key the scene does not use, and why."""
    unused = case.unused_keys()
    bad = [f"{case.label(k)} has no effect with {unused[k]}" for k in overrides if k in unused]
    if bad:
        raise UserError(f"--set on case {case['case']}: " + "; ".join(bad) + ": the rendered deck would be the same "
                        "(drop the --set, or change the key that turns its feature on)")
