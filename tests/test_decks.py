"""Rendered decks: every case renders, matches the checked-in deck and its data files, and runs from its folder.

The reference of the drift checks is a fresh rendering of the case file (deck text, params.json and the
data files a deck reads: a bag's bag.data and bag.mesh, a random sleeve's sleeve.data), compared byte by
byte. Every checked-in deck then runs a few steps with the launcher from a copy of its folder, as a user
would run it (`build/liggghts-jamrod -in in.deck` in decks/<case>/): LIGGGHTS' own end of run ("Loop
time") is the reference that the deck and its data files are whole.
"""
from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from jamcommon import jsonio
from jamcommon.run_folder import RunFolder
from jamrod.case import cases
from jamrod.paths import DECKS_DIR
from jamrod.deck import scene as decks
from jamrod.run import engine
from jamrod.cli import main as cli_main

SCENES = ["2d_unjammed", "2d_jammed", "3d_unjammed", "3d_jammed", "3d_half_jammed", "core_only"]
MEMBRANE_SCENES = ["3d_membrane_unjammed", "3d_membrane_jammed", "3d_membrane_half_jammed", "3d_membrane_load_cycle",
                   "3d_membrane_smooth_unjammed", "3d_membrane_smooth_jammed", "3d_membrane_smooth_unjammed_fast",
                   "3d_membrane_smooth_jammed_fast"]
# params.json: the case once, by flat names (postproc.params); the keys the analysis reads
PARAMS_KEYS = {"case", "features", "dim", "n_core", "core_type", "bead_type", "kbond", "bend_EI", "rest_length",
               "core_length", "core_radius", "bead_radius", "dt", "steps", "dump_every", "tip_force", "ground_y",
               "keff_window", "vacuum_model", "vacuum_level", "vacuum_profile", "vacuum_level_proximal",
               "vacuum_level_distal", "vacuum_boundary_x", "load_protocol", "tip_force_start"}


def _launcher_or_skip():
    # `make test` builds the launcher first: a missing one is a failure, not a skip.
    return engine.find_launcher()


CHECKED_IN = cases.list_cases()
DATA_FILES = (RunFolder.BAG_DATA, RunFolder.BAG_MESH, RunFolder.SLEEVE_DATA)


def test_every_case_has_its_checked_in_deck():
    assert set(SCENES + MEMBRANE_SCENES) <= set(CHECKED_IN)
    assert sorted(p.name for p in DECKS_DIR.iterdir() if p.is_dir()) == sorted(CHECKED_IN)


@pytest.mark.parametrize("name", CHECKED_IN)
def test_checked_in_deck_matches_template_and_case(name, tmp_path):
    p = cases.load_case(name)
    folder = decks.checked_in_dir(name)
    assert (folder / "in.deck").read_text() == decks.render_case(p), \
        f"decks/{name}/in.deck drifted from its case file/templates: run `make decks`"
    assert (folder / "params.json").read_text() == decks.params_json_text(p)
    decks.write_case(p, tmp_path)
    wanted = [f for f in DATA_FILES if (tmp_path / f).is_file()]
    assert [f for f in DATA_FILES if (folder / f).is_file()] == wanted, f"decks/{name}: data files missing or extra"
    for f in wanted:  # the deck reads them: they are checked in beside it
        assert (folder / f).read_bytes() == (tmp_path / f).read_bytes(), \
            f"decks/{name}/{f} drifted from its case file: run `make decks`"
        assert f"read_data {f}" in (folder / "in.deck").read_text() or f"mesh {f}" in (folder / "in.deck").read_text()


@pytest.mark.liggghts
@pytest.mark.parametrize("name", CHECKED_IN)
def test_checked_in_deck_runs_from_its_folder(name, tmp_path, launcher):
    # A copy of decks/<name>/ run as a user runs it there: `build/liggghts-jamrod -in in.deck`, a few steps.
    shutil.copytree(decks.checked_in_dir(name), tmp_path / name)
    proc = engine.run_liggghts("in.deck", tmp_path / name, variables={"steps": 20}, timeout=600)
    log = (tmp_path / name / "log.liggghts").read_text(errors="replace")
    assert proc.returncode == 0, engine.error_message(tmp_path / name, proc)
    from postproc.log import thermo

    assert "Loop time" in log and int(thermo(tmp_path / name / "log.liggghts")["Step"].iloc[-1]) == 20


@pytest.mark.parametrize("name", SCENES)
def test_deck_structure(name):
    p = cases.load_case(name)
    text = decks.render_case(p)
    params = json.loads(decks.params_json_text(p))
    assert PARAMS_KEYS <= set(params) and "parameters" not in params
    # each value once: every input's resolved value and every derived one, as the resolved case gives them
    types = {"core_type", "bead_type", "membrane_type", "cap_type"}  # the atom types, beside the case
    assert {k: v for k, v in params.items() if k not in types} == json.loads(jsonio.dumps(dict(p.items())))
    assert text.count("create_atoms 1 single") == p["n_core"]
    assert text.count("create_atoms 2 single") == p["n_beads"]
    # inputs are index variables, nothing numeric hides in a fix line
    assert re.search(r"^variable dt index ", text, re.M) and re.search(r"^variable steps index ", text, re.M)
    assert "chain/kelvinvoigt" in text and "fix nve/sphere" not in text
    assert ("vacuum/contact" in text) == (p["vacuum_model"] == "contact")
    assert ("pair_style gran" in text) == p["sleeve"]
    assert ("neigh_modify" in text) == p["sleeve"]
    assert ("wall/gran" in text) == p["ground"]
    if p["dim"] == 2:
        assert "dimension 2" in text
        fixes = [ln for ln in text.splitlines() if ln.startswith("fix ")]
        assert fixes[-1].split()[3] == "enforce2d", "enforce2d must be the last fix"
        assert "gravity_z" not in text and "tip_force_z" not in text
    assert ("cbend" in text) == p["bend"]
    assert re.search(r"^group clamp id 1 2\b" if p["bend"] else r"^group clamp id 1\b", text, re.M)


def test_bend_false_is_the_seed_chain():
    text = decks.render_case(cases.load_case("3d_unjammed", {"bend": False}))
    assert "variable bend_EI equal 0" in text and "cbend" not in text
    assert re.search(r"^group clamp id 1\s", text, re.M)


def test_set_override_reaches_the_deck(tmp_path):
    assert cli_main(["render", "3d_half_jammed", "--set", "vacuum_level_distal=0.7",
                     "--set", "contact_k_base=400", "--set", "ground_k=400", "-o", str(tmp_path)]) == 0
    text = (tmp_path / "in.deck").read_text()
    assert re.search(r"^variable vacuum_level_distal index 0.7\s", text, re.M)
    assert re.search(r"^variable contact_k_base index 400\s", text, re.M)
    params = json.loads((tmp_path / "params.json").read_text())
    assert params["vacuum_level_distal"] == 0.7


def test_vacuum_ramp_renders_a_variable_level():
    text = decks.render_case(cases.load_case("3d_jammed", {"vacuum_ramp_time": 0.1}))
    assert "variable vacuum_now equal ${vacuum_level}*0.5*(1.0+time/${vacuum_ramp_time}-abs(time/${vacuum_ramp_time}-1.0))" in text
    assert "level v_vacuum_now" in text


@pytest.mark.liggghts
@pytest.mark.parametrize("name", SCENES)
def test_rendered_deck_runs_a_few_hundred_steps(name, run_deck):
    _launcher_or_skip()
    p = cases.load_case(name)
    run = run_deck(decks.render_case(p), variables={"steps": 300, "thermo_every": 100})
    assert "Loop time" in run.log
    dump = run.path("dump.atoms").read_text()
    assert dump.count("ITEM: TIMESTEP") == 300 // p["dump_every"] + 1
    header = re.search(r"ITEM: ATOMS (.*)", dump).group(1).split()
    assert header[:9] == ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]
    assert ("f_vac" in header) == (p["vacuum_model"] == "contact")
    last = dump.split("ITEM: ATOMS")[-1].strip().splitlines()[1:]
    assert len(last) == p["n_core"] + p["n_beads"]
    rows = [list(map(float, ln.split())) for ln in last]
    clamp = [r for r in rows if int(r[0]) in p["clamped_ids"]]
    assert all(r[2:5] == [0.0, 0.0, 0.0] or r[2] == pytest.approx((int(r[0]) - 1) * p["rest_length"])
               for r in clamp)
    if p["dim"] == 2:
        assert all(r[4] == 0.0 and r[7] == 0.0 for r in rows), "2-D: z and vz stay zero"


@pytest.mark.liggghts
@pytest.mark.parametrize("name", ["2d_jammed", "3d_half_jammed"])
def test_core_sections_compose_with_every_scene_block(name, run_deck):
    # core_nodes = "sections" in scenes with the contact fix, the ground wall and (2-D) enforce2d:
    # the chain fix must come after every fix that adds torques (it refuses otherwise) and the
    # nodes' spin is set from their edges: in 2-D about z only (exactly), and not all zero.
    _launcher_or_skip()
    p = cases.load_case(name, {"core_nodes": "sections"})
    text = decks.render_case(p).replace("dump.atoms id type x y z vx vy vz radius",
                                        "dump.atoms id type x y z vx vy vz radius omegax omegay omegaz")
    run = run_deck(text, variables={"steps": 300, "thermo_every": 100})
    assert "Loop time" in run.log
    from postproc import read_dump

    traj = read_dump(run.path("dump.atoms")).select(type=1)
    w = np.stack([traj["omegax"][-1], traj["omegay"][-1], traj["omegaz"][-1]], axis=-1)
    assert np.abs(w).max() > 0.0
    if p["dim"] == 2:
        assert np.abs(w[:, :2]).max() == 0.0


@pytest.mark.liggghts
def test_var_override_reaches_the_run(run_deck):
    _launcher_or_skip()
    text = decks.render_case(cases.load_case("core_only"))
    run = run_deck(text, variables={"steps": 120, "dump_every": 40, "tip_force_y": -0.05})
    assert run.path("dump.atoms").read_text().count("ITEM: TIMESTEP") == 4
    assert re.search(r"fix tip_load tip addforce 0 -0.05 ", run.log)
    # geometry is baked: overriding it must fail loudly, not mismatch the positions
    bad = run_deck(text, variables={"steps": 10, "core_length": 0.3}, expect_ok=False)
    assert bad.returncode != 0 and "variable" in bad.error.lower()


@pytest.mark.liggghts
def test_vtk_option_writes_paraview_files(run_deck):
    _launcher_or_skip()
    text = decks.render_case(cases.load_case("3d_unjammed", {"vtk": True}))
    run = run_deck(text, variables={"steps": 200})
    vtk = sorted(f for f in run.cwd.glob("atoms_*.vtk") if "boundingBox" not in f.name)
    assert len(vtk) == 200 // 100 + 1
    assert "POINTS 147" in vtk[-1].read_text(errors="replace")
