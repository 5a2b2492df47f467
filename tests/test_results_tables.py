"""The docs' tables of study results are the results files', to the last printed digit.

studies/tables.py builds each table from results/ alone; a page holds it between
`<!-- table NAME -->` and `<!-- /table -->`. Checked: every block names a table of tables.py and
equals it as built now from results/, every table appears in exactly one page (so none is quoted
stale or twice), and the results files agree with themselves where a study wrote a figure twice
(the membrane study's stored jammed/unjammed ratio against its own sweep rows, the bag study's
reference against the fast study's copy of it). Reference: the results files; no tolerance on the
text (a table is text), 1e-12 on the figures written twice.
"""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("tables", ROOT / "studies" / "tables.py")
tables = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tables)


def test_the_block_pattern_finds_a_block():
    text = "a\n<!-- table demo -->\n| x |\n| --- |\n<!-- /table -->\nb\n"
    assert tables.blocks(text) == [("demo", "| x |\n| --- |\n")]
    assert tables.blocks("<!-- table demo -->\nno end\n") == []


def test_every_block_equals_its_table_built_from_results():
    stale, seen = [], {}
    for path, text in tables.pages().items():
        for name, current in tables.blocks(text):
            assert name in tables.TABLES, f"{path.name}: block '{name}' is not a table of studies/tables.py"
            seen.setdefault(name, []).append(path.name)
            if current != tables.build(name):
                stale.append(f"{path.name}: {name}")
    assert not stale, "tables that differ from results/ (run `make tables`): " + ", ".join(stale)
    assert sorted(seen) == sorted(tables.TABLES), f"tables in no page: {sorted(set(tables.TABLES) - set(seen))}"
    twice = {name: where for name, where in seen.items() if len(where) > 1}
    assert not twice, f"tables quoted more than once: {twice}"


def test_each_table_names_only_existing_results_files():
    for name, (files, _) in tables.TABLES.items():
        for f in files:
            assert (ROOT / "results" / f).is_file(), f"table {name}: results/{f} does not exist"


def load(name: str) -> dict:
    return json.loads((ROOT / "results" / name).read_text())


def test_results_written_twice_agree():
    membrane = load("membrane_results.json")
    sweep = {r["v"]: r for r in membrane["sweep"]}
    assert membrane["ratio_jammed_unjammed"] == pytest.approx(sweep[1.0]["k_eff"] / sweep[0.0]["k_eff"], rel=1e-12)
    assert membrane["pressure_scan"][0]["k_eff"] == pytest.approx(sweep[1.0]["k_eff"], rel=1e-12)
    law, stored = load("membrane_law.json"), membrane["law_tip_y"]
    assert law["law"] == stored["law"] and law["rms_relative_error"] == stored["rms_relative_error"]
    probe, fast = load("bag_probe_results.json"), load("bag_fast_results.json")
    ref, dense = probe["runs"]["bag_v1"], fast["runs"]["ref_peak_dense"]  # the same trajectory, to the peak
    for figure in ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N"):
        assert dense[figure] == pytest.approx(ref[figure], rel=1e-12), figure
    loading = load("loading_results.json")
    assert loading["initial_stiffness_law"] == load("initial_stiffness_law.json")
