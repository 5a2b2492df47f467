"""tests/mutants.toml stays runnable: `make mutants` builds each mutant from it (tests/mutants.py).

Checks, against the repository's own files: every mutant has its keys and a unique name, its `find` occurs
exactly once in its file (a `find` that no longer matches after src/ changed must be retargeted, not
dropped), every test it names exists (file and function), and every fix and run style the plugin registers
has mutants (a new fix comes with its own). The mutants themselves run in `make mutants`, not here.
"""
from __future__ import annotations

import ast
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MUTANTS = tomllib.loads((ROOT / "tests" / "mutants.toml").read_text())["mutant"]
KEYS = ("name", "file", "style", "find", "replace", "tests", "why")


def registered_styles() -> set[str]:
    """The fix styles (FixStyle(name, ...) in src/*.h) and run styles (add_integrate_style) of the plugin."""
    styles = set()
    for header in (ROOT / "src").glob("*.h"):
        styles |= set(re.findall(r"^FixStyle\(([\w/]+),", header.read_text(), re.M))
    for source in (ROOT / "src").glob("*.cpp"):
        styles |= set(re.findall(r'add_integrate_style\("([\w/]+)"', source.read_text()))
    return styles


def test_every_mutant_has_its_keys_and_a_unique_name():
    assert len(MUTANTS) >= 40
    for m in MUTANTS:
        missing = [k for k in KEYS if k not in m]
        assert not missing, f"mutant {m.get('name', '?')} lacks {missing}"
        assert m["find"] != m["replace"], m["name"]
    names = [m["name"] for m in MUTANTS]
    assert len(set(names)) == len(names)


@pytest.mark.parametrize("m", MUTANTS, ids=[m["name"] for m in MUTANTS])
def test_find_occurs_once_in_its_file(m):
    text = (ROOT / m["file"]).read_text()
    assert text.count(m["find"]) == 1, f"{m['name']}: `find` occurs {text.count(m['find'])} times in {m['file']}: " \
                                       "retarget it to today's src"


def test_every_named_test_exists():
    missing = []
    for m in MUTANTS:
        for spec in m["tests"]:
            path, _, function = spec.partition("::")
            f = ROOT / path
            if not f.is_file():
                missing.append(f"{m['name']}: no file {path}")
                continue
            names = {n.name for n in ast.walk(ast.parse(f.read_text())) if isinstance(n, ast.FunctionDef)}
            if function and function.split("[")[0] not in names:
                missing.append(f"{m['name']}: no test {function} in {path}")
    assert not missing, "\n".join(missing)


def test_every_style_of_the_plugin_has_mutants():
    styles = registered_styles()
    assert {"chain/kelvinvoigt", "membrane/bag", "verlet/settle"} <= styles  # the scan sees them
    covered = {m["style"] for m in MUTANTS}
    assert covered <= styles, f"mutants of styles the plugin does not register: {covered - styles}"
    assert styles <= covered, f"styles without mutants: {sorted(styles - covered)}"
