"""The Python API (jamrod.run_case, sweep, open_run; docs/api.md), `jamrod list` and `jamrod --version`.

References: the run folder's own files (run.json, summary.json, params.json, the dump) read
directly, exact; pyproject.toml's version; the case files in cases/, read with tomllib.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import jamrod
from jamrod.cli import main
from postproc.dump import read_dump
from postproc.errors import UserError

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def core_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("api") / "core"
    return jamrod.run_case("core_only", overrides={"tip_force": [0.0, -0.02, 0.0]}, variables={"steps": 2000},
                           run_dir=folder)


@pytest.mark.liggghts
def test_run_case_returns_the_run_folder_as_an_object(core_run):
    run = core_run
    folder = run.folder
    assert run.ok and run.status == "ok" and run.case == "core_only"
    assert run.info == json.loads((folder / "run.json").read_text())
    assert run.summary == json.loads((folder / "summary.json").read_text())
    params = json.loads((folder / "params.json").read_text())
    assert run.params["n_core"] == params["n_core"] == 21
    assert run.params["tip_force"] == [0.0, -0.02, 0.0]
    traj = read_dump(folder / "dump.atoms")
    assert isinstance(run.tip, pd.DataFrame) and list(run.tip["step"]) == list(traj.steps)
    np.testing.assert_allclose(run.tip["y"].iloc[-1], traj.positions[-1, -1, 1], rtol=1e-15)
    assert run.force_deflection is None  # no loading protocol
    assert run.figures == []  # plot=False by default
    drawn = run.plot()
    assert folder / "tip_y.png" in drawn and drawn == run.figures


@pytest.mark.liggghts
def test_open_run_reads_a_folder_and_analyses_it_when_needed(core_run, tmp_path):
    again = jamrod.open_run(core_run.folder)
    assert again.summary == core_run.summary and again.params == core_run.params
    bare = tmp_path / "bare"
    bare.mkdir()
    for name in ("params.json", "run.json", "dump.atoms", "log.liggghts"):
        (bare / name).write_bytes((core_run.folder / name).read_bytes())
    run = jamrod.open_run(bare)
    pd.testing.assert_frame_equal(run.tip, core_run.tip)  # tip.csv made by the analysis on first use
    assert (bare / "summary.json").is_file()
    assert run.summary["tip_y_mean_last"] == core_run.summary["tip_y_mean_last"]


def test_a_force_deflection_table_is_read_as_written(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "params.json").write_text(json.dumps({"case": "x", "parameters": {"case": "x"}}))
    (folder / "summary.json").write_text(json.dumps({"status": "ok", "files": ["force_deflection.csv"]}))
    table = pd.DataFrame({"time_s": [0.0, 0.1], "deflection_m": [0.0, 1e-3], "force_N": [0.0, 0.2],
                          "phase": ["load 1", "load 1"]})
    table.to_csv(folder / "force_deflection.csv", index=False)
    pd.testing.assert_frame_equal(jamrod.open_run(folder).force_deflection, table)


def test_errors_are_user_errors_naming_the_culprit(tmp_path):
    assert jamrod.UserError is UserError
    with pytest.raises(UserError, match="no such run folder"):
        jamrod.open_run(tmp_path / "nothing")
    with pytest.raises(UserError, match="not a run folder"):
        jamrod.open_run(tmp_path)
    with pytest.raises(UserError, match="np = 0"):
        jamrod.run_case("core_only", np=0)
    with pytest.raises(UserError, match="no_such_key"):
        jamrod.run_case("core_only", overrides={"no_such_key": 1}, run_dir=tmp_path / "r")
    with pytest.raises(UserError, match="not a sweep folder"):
        jamrod.open_sweep(tmp_path)


@pytest.mark.liggghts
def test_sweep_returns_its_table_and_runs(tmp_path):
    sweep_file = tmp_path / "tip_sweep.toml"
    sweep_file.write_text('sweep = "tip_force"\nbase = "core_only"\nvalues = [[0.0, -0.01, 0.0], [0.0, -0.03, 0.0]]\n')
    sw = jamrod.sweep(sweep_file, jobs=2, variables={"steps": 1000}, out_dir=tmp_path / "out", plot=False)
    table = sw.table
    assert list(table["status"]) == ["ok", "ok"]
    assert sorted(sw.runs) == sorted(p["name"] for p in sw.record["points"]) and len(sw.runs) == 2
    assert all(run.ok for run in sw.runs.values())
    tips = sorted(run.summary["tip_y_mean_last"] for run in sw.runs.values())
    np.testing.assert_allclose(sorted(table["tip_y_mean_last"]), tips, rtol=1e-9)  # sweep.csv: 10 digits
    assert jamrod.open_sweep(tmp_path / "out").record == sw.record


def test_version_is_the_package_metadata(capsys):
    expected = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    out = subprocess.run([sys.executable, "-m", "jamrod", "--version"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0 and out.stdout.strip() == f"jamrod {expected}"
    assert jamrod.__version__ == expected


def test_list_names_every_case_and_sweep_with_its_description(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    cases_part, sweeps_part = out.split("sweeps (jamrod sweep NAME):")
    for path in sorted((ROOT / "cases").glob("*.toml")):
        data = tomllib.loads(path.read_text())
        if path.stem == "defaults":
            assert "defaults" not in out.split()
            continue
        part = sweeps_part if "sweep" in data else cases_part
        line = next((ln for ln in part.splitlines() if ln.split()[:1] == [path.stem]), None)
        assert line is not None, path.stem
        assert str(data.get("description", "")) in line
