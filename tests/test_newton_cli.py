"""`jamrod newton` and `jamrod calibrate` end to end (no LIGGGHTS needed).

References: the library solve of the same rod (the CLI must reproduce it exactly and
shift it into the DEM frame, clamp at dx/2), a synthetic DEM dump placed at known
offsets from that solution, and a sweep table built from a known law.
"""
import json

import numpy as np
import pandas as pd
import pytest

from jamrod.cli import main
from postproc.newton import Rod, solve


def test_newton_cli_matches_library_solve_and_overlays_dump(tmp_path):
    out = tmp_path / "out"
    sets = ["--set", "n_core=11", "--set", "tip_force=[0.0, -0.002, 0.0]", "--set", "dim=2"]
    assert main(["newton", "core_only", *sets, "-o", str(out)]) == 0
    result = json.loads((out / "newton.json").read_text())
    assert (out / "newton.png").stat().st_size > 1000
    assert result["status"] == "converged"
    # the same rod by hand: core_only is the seed core, L = 0.15 m from node 0 to the tip
    L, r, E = 0.15, 0.005, 5e4
    dx = L / 10
    rod = Rod.from_material(11, 9.5 * dx, r, 900.0, E, dim=2)
    sol = solve(rod, gravity=(0, -9.81, 0), tip_force=(0, -0.002, 0))
    assert np.allclose(result["tip"], sol.tip + [dx / 2, 0, 0], atol=1e-9)
    assert result["iterations"] == sol.iterations

    # a synthetic DEM run: the Newton shape shifted by 1 mm in y, as a custom dump
    run = tmp_path / "run"
    run.mkdir()
    x = sol.positions + [dx / 2, 0.001, 0]
    lines = []
    for step, pos in ((0, rod.reference_positions() + [dx / 2, 0, 0]), (100, x)):
        lines += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", "12",
                  "ITEM: BOX BOUNDS ff ff ff", "-1 1", "-1 1", "-1 1", "ITEM: ATOMS id type x y z radius"]
        lines += [f"{k + 1} 1 {p[0]:.12g} {p[1]:.12g} {p[2]:.12g} 0.005" for k, p in enumerate(pos)]
        lines += ["12 2 0.05 0.05 0 0.004"]  # a bead, not part of the core
    (run / "dump.atoms").write_text("\n".join(lines) + "\n")
    assert main(["newton", "core_only", *sets, "--run", str(run)]) == 0
    result = json.loads((run / "newton.json").read_text())
    assert result["dem"]["tip_distance"] == pytest.approx(0.001, rel=1e-6)
    assert result["dem"]["max_node_distance"] == pytest.approx(0.001, rel=1e-6)


def test_newton_cli_reports_bad_input(tmp_path, capsys):
    assert main(["newton", "no_such_case", "-o", str(tmp_path)]) == 1
    assert "not found" in capsys.readouterr().err
    assert main(["newton", "core_only", "--law", str(tmp_path / "missing.json"), "-o", str(tmp_path)]) == 1
    assert "--law" in capsys.readouterr().err


def test_calibrate_cli_fits_and_writes_the_law(tmp_path, capsys):
    v = np.linspace(0, 1, 6)
    csv = tmp_path / "sweep.csv"
    pd.DataFrame({"v": v, "k_eff": 0.02 * (1 + 8 * v), "tip_y_mean_last": -0.02 / (1 + 8 * v)}).to_csv(csv, index=False)
    law = tmp_path / "law.json"
    assert main(["calibrate", str(csv), "-o", str(law)]) == 0
    printed = capsys.readouterr().out
    assert "RMS relative fit error" in printed
    fit = json.loads(law.read_text())
    assert fit["law"]["gain"] == pytest.approx(8.0, rel=1e-5)
    assert fit["rms_relative_error"] < 1e-6
    # the written law drives `jamrod newton --law`
    out = tmp_path / "out"
    assert main(["newton", "core_only", "--set", "n_core=11", "--law", str(law), "-o", str(out)]) == 0
    assert json.loads((out / "newton.json").read_text())["model"]["law"]["gain"] == pytest.approx(8.0, rel=1e-5)
    assert main(["calibrate", str(tmp_path / "none.csv")]) == 1
