"""A sweep survives points that fail during the run, not only points refused before it.

Three points of 3d_jammed over the core's Young's modulus, each with its F + dF twin:
5e4 Pa runs; 6e4 Pa's LIGGGHTS process is killed by signal mid-run (a crash: a wrapper around
the launcher lifts the step count so the run cannot finish, then sends SIGKILL after 1 s);
1e9 Pa blows up (its stiffness is far above what dt = 5e-5 s can integrate; --force skips
jamrod's own refusal) and fix guard/blowup stops it. Reference: the status rules of
jamrod.run.runner (a non-zero exit is never "ok"; a guard stop is "unstable"), exact.
"""
from __future__ import annotations

import csv
import json
import math
import stat

import pytest

from jamrod.run import engine, sweeps

pytestmark = pytest.mark.liggghts


def crash_wrapper(tmp_path, real) -> str:
    script = tmp_path / "crashing-launcher"
    script.write_text(
        "#!/bin/sh\n"
        "# the 6e4 Pa points crash: run far longer than asked, killed after 1 s\n"
        'case "$PWD" in\n'
        "  *60000*)\n"
        '    for a in "$@"; do shift; if [ "$prev" = steps ]; then a=100000000; fi; set -- "$@" "$a"; '
        'prev=$a; done\n'
        f'    timeout -s KILL 1 "{real}" "$@"; exit $? ;;\n'
        "esac\n"
        f'exec "{real}" "$@"\n')
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return str(script)


def test_sweep_completes_around_a_crash_and_a_blow_up(tmp_path, monkeypatch, launcher):
    monkeypatch.setenv("JAMROD_LAUNCHER", crash_wrapper(tmp_path, engine.find_launcher()))
    sweep_file = tmp_path / "fragile_sweep.toml"
    sweep_file.write_text('sweep = "core_youngs_modulus"\nbase = "3d_jammed"\nvalues = [5e4, 6e4, 1e9]\n'
                          "keff = true\n")
    csv_path = sweeps.run_sweep(sweep_file, jobs=2, out_root=tmp_path / "out", force=True,
                                variables={"steps": 200}, analyze=False, quiet=True)
    rows = list(csv.DictReader(open(csv_path)))
    assert [r["status"] for r in rows] == ["ok", "failed", "unstable"], rows
    assert math.isfinite(float(rows[0]["tip_y_mean_last"])) and float(rows[0]["k_eff"]) > 0
    for row in rows[1:]:
        assert math.isnan(float(row["tip_y_mean_last"])) and math.isnan(float(row["k_eff"]))
    out = tmp_path / "out"
    crashed = json.loads(next(out.glob("*60000")).joinpath("run.json").read_text())
    assert crashed["status"] == "failed" and crashed["returncode"] != 0
    blown = json.loads(next(out.glob("*1e+09")).joinpath("run.json").read_text())
    assert blown["status"] == "unstable" and "blew up" in blown["message"], blown["message"]
    assert (out / "sweep.png").is_file()
