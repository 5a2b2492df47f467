"""The packages' floor: jamcommon is shared, postproc imports nothing from jamrod, RunFolder names the files.

References: the sources' own import statements (read with ast, not by running them), and a run folder
built by hand for RunFolder. Exact: an import or a name either is or is not there.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from jamcommon.errors import UserError
from jamcommon.run_folder import RunFolder

ROOT = Path(__file__).resolve().parents[1]


def _imports(package: str) -> dict[str, set[str]]:
    """{file: modules it imports} for every .py file of a package folder."""
    out = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        mods = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                mods |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods.add(node.module)
        out[str(path.relative_to(ROOT))] = mods
    return out


def test_postproc_and_jamcommon_import_nothing_from_jamrod():
    for package in ("postproc", "jamcommon"):
        for name, mods in _imports(package).items():
            assert not [m for m in mods if m == "jamrod" or m.startswith("jamrod.")], name
    for name, mods in _imports("jamcommon").items():
        assert not [m for m in mods if m.startswith("postproc")], name


def test_jamrod_takes_errors_names_and_json_from_the_floor():
    # the analysis is postproc's; the names, UserError and the JSON writer are jamcommon's
    bad = {name: sorted(m for m in mods if m in ("postproc.errors", "postproc.names", "postproc.jsonio"))
           for name, mods in _imports("jamrod").items()}
    assert not {k: v for k, v in bad.items() if v}
    assert sum("jamcommon.errors" in mods for mods in _imports("jamrod").values()) > 10


def test_run_folder_knows_its_files(tmp_path):
    run = RunFolder(tmp_path / "r")
    with pytest.raises(UserError, match=r"r: no such run folder"):
        run.check()
    run.dir.mkdir()
    with pytest.raises(UserError, match=r"not a run folder: it has none of params\.json, run\.json, summary\.json"):
        run.check()
    assert len(set(RunFolder.KNOWN)) == len(RunFolder.KNOWN)
    for name in (RunFolder.PARAMS, RunFolder.DECK, RunFolder.DUMP_GZ, RunFolder.TIP, "restart.200", "restart.40",
                 "restart.x"):
        run.path(name).write_text("{}")
    assert run.check() is run and run.is_run_folder() and run.dump == run.path(RunFolder.DUMP_GZ)
    assert run.existing() == [RunFolder.DECK, RunFolder.PARAMS, RunFolder.DUMP_GZ, RunFolder.TIP]
    assert list(run.restart_files()) == [40, 200]
    assert run.params() == {} and run.summary() == {}
    run.path(RunFolder.SUMMARY).write_text("[1]")
    with pytest.raises(UserError, match=r"summary\.json: expected a JSON object"):
        run.summary()
