"""`jamrod run` and friends on a user's inputs: --var checked against the deck and the case, folders that
cannot be written, case files outside cases/, the examples that ask for a finer core, and the lines printed
after a run.

References: the deck's own variable definitions (which names exist, which are index or equal); the
stability check of the case with the value used; the run folder's summary.json for the printed figures;
the dump's frames for the last part's mean (its definition applied to the frames read back). Exact
comparisons: the figures are the same numbers written twice.
"""
from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from jamcommon.errors import UserError
from jamrod.case import cases, stability
from jamrod.cli import main
from jamrod.run import report, runner, variables


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("var, message", [
    ("stepz=100", r"--var stepz=100: the deck defines no variable 'stepz'; its inputs \(index variables\) are: dt, "
                  r"steps, "),
    ("n_core=41", r"--var n_core=41: n_core is baked into the deck \(an equal variable.*--set n_core=41 re-renders"),
    ("steps=abc", r"--var steps=abc: not a number$"),
    ("steps=2.5", r"--var steps=2.5: a whole number >= 1"),
    ("core_density=-5", r"--var core_density=-5: .*key 'core_density' = -5.0 out of range: must be > 0 \(kg/m\^3\)"),
])
def test_a_var_the_deck_or_the_case_refuses_is_one_line_and_no_run(var, message, tmp_path, capsys):
    assert main(["run", "core_only", "--var", var, "-o", str(tmp_path / "r")]) == 1
    assert re.search(message, _one_line_error(capsys))
    assert not (tmp_path / "r").exists()


def test_deck_variables_are_read_from_the_deck():
    from jamrod.deck import scene

    text = scene.render_case(cases.load_case("3d_half_jammed"))
    declared = variables.deck_variables(text)
    # every index line of the deck, and nothing else, is an input
    assert {n for n, s in declared.items() if s == "index"} == set(re.findall(r"^variable (\S+) index ", text, re.M))
    assert declared["dt"] == "index" and declared["n_core"] == "equal" and declared["kbond"] == "equal"
    values, keys = variables.check(text, {"steps": "200", "vacuum_level_distal": "0.5", "gravity_y": "-1"})
    assert values == {"steps": 200, "vacuum_level_distal": 0.5, "gravity_y": -1.0}
    assert keys == {"vacuum_level_distal": 0.5}  # a case key: its checks re-run on the value


@pytest.mark.liggghts
def test_a_var_dt_above_the_limit_is_refused_and_forced_it_is_recorded(tmp_path, launcher):
    p = cases.load_case("core_only")
    limit = stability.assess(p).safety * stability.assess(p).dt_crit
    dt = 1.5 * limit
    info = runner.run_case("core_only", run_dir=tmp_path / "r", variables={"dt": str(dt), "steps": "20"}, quiet=True)
    assert info["status"] == "refused" and "exceeds 0.5 x the critical step" in info["message"]
    assert info["dt"] == dt and not (tmp_path / "r" / "log.liggghts").exists()
    info = runner.run_case("core_only", run_dir=tmp_path / "f", force=True, variables={"dt": str(dt), "steps": "20"},
                           quiet=True, plot=False)
    summary = json.loads((tmp_path / "f" / "summary.json").read_text())
    assert info["status"] == "ok" and summary["dt"] == dt and summary["variables"] == {"dt": dt, "steps": 20}
    # LIGGGHTS ran with the dt recorded: its thermo time (8 significant digits) after 20 steps
    assert info["figures"]["time_final"] == pytest.approx(20 * dt, rel=1e-7)


@pytest.mark.parametrize("argv", [
    ["run", "core_only", "--var", "steps=10", "-o", "{f}/run"],
    ["render", "core_only", "-o", "{f}/deck"],
    ["sweep", "3d_vacuum_sweep", "--var", "steps=10", "-o", "{f}/sweep"],
    ["sweep", "3d_vacuum_sweep", "--emit", "commands", "{f}/emit"],
    ["newton", "core_only", "-o", "{f}/newton"],
])
def test_an_output_folder_that_cannot_be_written_is_one_line(argv, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main([a.replace("{f}", str(blocker)) for a in argv]) == 1
    assert str(blocker) in _one_line_error(capsys)


def test_plot_and_analyze_into_a_folder_that_cannot_be_written(tmp_path, capsys):
    from test_analysis import write_run

    d = write_run(tmp_path / "run")
    (tmp_path / "file").write_text("")
    assert main(["plot", str(d), "-o", str(tmp_path / "file" / "figs")]) == 1
    assert str(tmp_path / "file") in _one_line_error(capsys)
    d.chmod(0o555)
    try:  # as root a read-only folder is still writable: then analyze succeeds, which is fine
        code = main(["analyze", str(d)])
        assert code == 0 or "summary.json" in _one_line_error(capsys)
    finally:
        d.chmod(0o755)


def test_writable_refuses_a_folder_without_permission(tmp_path, monkeypatch):
    import os

    monkeypatch.setattr(os, "access", lambda path, mode: False)
    with pytest.raises(UserError, match=r"cannot write into .* \(permission denied\): choose another output folder"):
        runner.writable(tmp_path / "new" / "run")


def test_a_case_file_anywhere_runs_from_anywhere(tmp_path, monkeypatch, capsys):
    mine = tmp_path / "mine" / "bent.toml"
    mine.parent.mkdir()
    mine.write_text('base = "core_only"\n[core]\nyoungs_modulus = 6.0e4\n')  # its base: the project's cases/
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(mine), "-o", "out"]) == 0
    assert "variable core_youngs_modulus index 60000 " in (tmp_path / "out" / "in.deck").read_text()


def test_the_finer_core_examples_say_what_to_change(capsys):
    # 41 nodes with one bead ring per node do not fit: the message gives the --set that does
    assert main(["render", "3d_jammed", "--set", "n_core=41", "-o", "/nonexistent/never"]) == 1
    err = _one_line_error(capsys)
    rings = int(re.search(r"--set sleeve_rings=(\d+)$", err).group(1))
    p = cases.load_case("3d_jammed", {"n_core": 41, "sleeve_rings": rings})
    from jamrod.deck import scene

    assert scene.render_case(p).count("create_atoms 2 single") == 6 * rings
    assert stability.assess(p).ok  # and it runs at the case's dt
    # 31 nodes on the bare core: the refusal gives the dt that passes
    message = stability.assess(cases.load_case("core_only", {"n_core": 31})).message()
    dt = float(re.search(r"--set dt=([0-9.e-]+)\)", message).group(1))
    assert stability.assess(cases.load_case("core_only", {"n_core": 31, "dt": dt})).ok


def test_headline_figures_of_each_kind_of_scene():
    protocol = {"initial_stiffness_N_per_m": 1234.5, "peak_force_N": 0.5, "yield_force_N": [0.25, 0.3],
                "residual_deflection_m": 1e-4, "tip_y_mean_last": -0.01}
    assert report.headline(protocol) == ["k0 = 1234.5 N/m", "peak force = 0.5 N", "yield force = 0.25 N",
                                         "residual = 0.1 mm"]
    bag = dict(protocol, axial_force_cap_N=0.125, solid_fraction=0.61)
    assert report.headline(bag)[-2:] == ["cap force = 0.125 N", "solid fraction = 0.61"]
    tip = {"tip_y_mean_last": -0.0123456, "tip_final": [0.1, -0.0125, 0.0]}
    assert report.headline(tip) == ["tip y (mean of the last part) = -0.012346 m", "final tip y = -0.0125 m"]


@pytest.mark.liggghts
def test_the_end_of_run_line_is_summary_json(tmp_path, launcher, capsys):
    # a short displacement cycle of the bare core, faster than quasi-static (forced): the line gives k0,
    # the peak force and the residual as summary.json has them, the analysis' note, and the files there are
    ov = {"gravity": [0.0, 0.0, 0.0], "tip_force": [0.0, 0.0, 0.0], "load_mode": "displacement", "load_max": 0.002,
          "load_rate": 0.01, "tip_force_start": 0.05, "load_hold": 0.1, "load_shape": "triangle",
          "load_initial_range": 0.001, "dump_interval": 0.05}
    info = runner.run_case("core_only", ov, run_dir=tmp_path / "r", force=True, plot=False)
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert info["status"] == "ok"
    line = next(ln for ln in out.splitlines() if ln.startswith("core_only: ok"))
    assert f"k0 = {summary['initial_stiffness_N_per_m']:.5g} N/m" in line
    assert f"residual = {1e3 * summary['residual_deflection_m']:.5g} mm" in line
    assert "tip y" not in line
    for note in summary["notes"]:
        assert f"  note: {note}" in out
    assert any(n.startswith("not quasi-static") for n in summary["notes"])
    files = re.search(r"files: \S+ \((.*)\)", out).group(1).split(", ")
    assert files == [f for f in files if (tmp_path / "r" / f).is_file()] and "force_deflection.csv" in files
    assert "restart.0" not in files and not (tmp_path / "r" / "bag.data").exists()


@pytest.mark.liggghts
def test_the_last_part_is_one_figure_with_or_without_the_analysis(tmp_path, launcher):
    from postproc import read_dump
    from postproc.analysis import analyze_run

    ov = {"duration": 0.5, "dump_interval": 0.01}
    a = runner.run_case("core_only", ov, run_dir=tmp_path / "a", quiet=True, plot=False, analyze=False)
    summary = analyze_run(tmp_path / "a")
    assert a["figures"]["tip_y_mean_last"] == summary["tip_y_mean_last"]
    assert a["figures"]["bond_energy_mean_last"] == summary["bond_energy_mean_last"]
    b = runner.run_case("core_only", ov, run_dir=tmp_path / "b", quiet=True, plot=False)
    assert b["figures"]["tip_y_mean_last"] == json.loads((tmp_path / "b" / "summary.json").read_text())["tip_y_mean_last"]
    # the definition on the frames read back: the last keff_window (0.25) of the steps
    core = read_dump(tmp_path / "a" / "dump.atoms").select(type=1)
    steps = core.steps.astype(float)
    last = steps >= steps[0] + 0.75 * (steps[-1] - steps[0])
    assert summary["tip_y_mean_last"] == pytest.approx(float(np.mean(core.tip()[last, 1])), rel=1e-15)
    assert last.sum() == 13  # frames 38..50 of 51 (steps 0..2500, every 50)
