"""`jamrod newton CASE --section-law LAW.json` end to end (no LIGGGHTS needed).

References: the library's ``solve_protocol`` on the rod and protocol built from the same
resolved case (the command must reproduce it exactly and shift it into the DEM frame),
``postproc.loading``'s column names, and the named errors of bad input.
"""
import json

import numpy as np
import pandas as pd
import pytest

from jamrod.case.cases import load_case
from jamrod.cli import main
from postproc.newton import SectionLaw, section_law_from_backbones, solve_protocol
from postproc.newton.case import section_problem_from_case

SETS = {"n_core": 21, "dim": 2, "tip_force": [0.0, 0.0, 0.0], "load_max": 0.004, "load_cycles": 2,
        "load_rate": 0.004, "gravity": [0.0, 0.0, 0.0]}


def _sets(extra=None):
    out = []
    for key, value in {**SETS, **(extra or {})}.items():
        out += ["--set", f"{key}={json.dumps(value)}"]
    return out


def test_section_law_cli_writes_the_curve_and_the_dem_summary_figures(tmp_path):
    law = SectionLaw.bilinear(3e-4, 0.5, 0.1)
    law_path = law.write(tmp_path / "law.json")
    out = tmp_path / "out"
    assert main(["newton", "core_only", "--section-law", str(law_path), "--steps-per-phase", "30",
                 *_sets(), "-o", str(out)]) == 0
    result = json.loads((out / "newton.json").read_text())
    assert result["status"] == "converged"
    assert (out / "newton.png").stat().st_size > 1000
    curve = pd.read_csv(out / "force_deflection.csv")
    assert list(curve.columns) == ["time_s", "deflection_m", "force_N", "phase"]
    # the same problem through the library
    params = load_case("core_only", SETS)
    prob = section_problem_from_case(params, law, steps_per_phase=30)
    res = solve_protocol(prob.rod, law, prob.protocol, **prob.kwargs)
    assert np.array_equal(curve["force_N"].to_numpy(), res.force_N)
    assert np.allclose(curve["deflection_m"].to_numpy(), res.deflection_m, rtol=0, atol=1e-15)
    assert curve["phase"].tolist() == res.phase.tolist()
    figures = res.figures()
    for key in ("initial_stiffness_N_per_m", "peak_force_N", "yield_force_N", "residual_deflection_m",
                "hysteresis_J", "tip_deflection_max_m"):
        assert figures[key] is not None and result[key] == pytest.approx(figures[key], rel=1e-12, abs=1e-18), key
    assert result["force_at_deflection_N"] == pytest.approx(figures["force_at_deflection_N"], rel=1e-12)
    # the protocol is the case's: 4 phases of 30 equilibria, a hold, T = load_max / load_rate
    assert len(curve) == 1 + 4 * 30 + 1 and result["n_samples"] == len(curve)
    assert curve["time_s"].iloc[-1] == pytest.approx(params["tip_force_start"] + 4 * 1.0 + params["load_hold"])
    # positions in the DEM frame: the clamp at dx_dem / 2
    assert result["tip"] == pytest.approx((res.positions[-1, -1] + prob.offset).tolist(), abs=1e-15)
    assert result["model"]["section_law"]["source"] == str(law_path)


def test_section_law_cli_on_the_half_jammed_bag_uses_each_halfs_level(tmp_path):
    law = section_law_from_backbones([(0.0, [0.0, 1.0], [0.0, 1e-3]), (1.0, [0.0, 1.0, 4.0], [0.0, 0.1, 0.16])])
    law_path = law.write(tmp_path / "two_levels.json")
    extra = {"load_max": 0.001, "load_mode": "displacement", "tip_force_start": 0.02, "load_cycles": 1}
    args = ["newton", "3d_bag_half_jammed", "--section-law", str(law_path), "--steps-per-phase", "12"]
    sets = []
    for key, value in extra.items():
        sets += ["--set", f"{key}={json.dumps(value)}"]
    assert main([*args, *sets, "-o", str(tmp_path / "half")]) == 0
    result = json.loads((tmp_path / "half" / "newton.json").read_text())
    assert result["model"]["vacuum"].startswith("half: 0 for s <")
    params = load_case("3d_bag_half_jammed", extra)
    prob = section_problem_from_case(params, law, steps_per_phase=12)
    res = solve_protocol(prob.rod, law, prob.protocol, **prob.kwargs)
    s = prob.rod.s_nodes[1:-1]
    boundary = params["vacuum_boundary_x"] - prob.offset[0]
    # the proximal half carries the v = 0 curve, the distal half the v = 1 curve
    assert np.allclose(res.section.initial_slope, np.where(s < boundary, 1e-3, 0.1), rtol=1e-12)
    assert result["initial_stiffness_N_per_m"] == pytest.approx(res.figures()["initial_stiffness_N_per_m"], rel=1e-12)


def test_section_law_cli_names_bad_input(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"curves": [{"vacuum_level": 1.0, "curvature_1_per_m": [0, 2, 1],
                                           "moment_N_m": [0, 1, 2]}]}))
    assert main(["newton", "core_only", "--section-law", str(bad), *_sets(), "-o", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert str(bad) in err and "curves[0].curvature_1_per_m[2]" in err and "Traceback" not in err
    assert main(["newton", "core_only", "--section-law", str(tmp_path / "none.json"), "-o", str(tmp_path)]) == 1
    assert "none.json: cannot read it" in capsys.readouterr().err
    good = SectionLaw.bilinear(3e-4, 0.5, 0.1).write(tmp_path / "good.json")
    # a load out of the plane the section's history lives in, named by its key
    assert main(["newton", "core_only", "--section-law", str(good),
                 *_sets({"dim": 3, "load_direction": [0.0, -1.0, 1.0]}), "-o", str(tmp_path)]) == 1
    assert "load_direction" in capsys.readouterr().err
    # a law that does not cover the case's vacuum level
    upper = section_law_from_backbones([(0.5, [0, 1], [0, 1e-3]), (1.0, [0, 1], [0, 2e-3])]).write(tmp_path / "upper.json")
    assert main(["newton", "3d_bag_half_jammed", "--section-law", str(upper), "--set", "load_max=0.001",
                 "--set", 'load_mode="displacement"', "--set", "tip_force_start=0.02", "-o", str(tmp_path)]) == 1
    assert "upper.json: the curves cover vacuum levels 0.5 .. 1; vacuum level 0 is outside them" in capsys.readouterr().err
    assert main(["newton", "core_only", "--section-law", str(good), "--law", str(good), "-o", str(tmp_path)]) == 1
    assert "--law and --section-law" in capsys.readouterr().err


def test_without_a_protocol_a_linear_section_law_gives_the_elastic_command_s_tip(tmp_path):
    """load_max = 0: gravity and the constant tip force only; with the core's EI as a linear law the
    section-law solve is the elastic `jamrod newton` to round-off, and writes no force-deflection table."""
    sets = ["--set", "n_core=21", "--set", "dim=2", "--set", "tip_force=[0.0, -0.002, 0.0]"]
    assert main(["newton", "core_only", *sets, "-o", str(tmp_path / "elastic")]) == 0
    elastic = json.loads((tmp_path / "elastic" / "newton.json").read_text())
    law = SectionLaw.linear({1.0: elastic["model"]["EI"]}).write(tmp_path / "linear.json")
    assert main(["newton", "core_only", "--section-law", str(law), *sets, "-o", str(tmp_path / "section")]) == 0
    section = json.loads((tmp_path / "section" / "newton.json").read_text())
    assert section["tip"] == pytest.approx(elastic["tip"], abs=1e-12 * 0.15)
    assert section["tip_static"] == section["tip"]
    assert not (tmp_path / "section" / "force_deflection.csv").exists()
    assert section["peak_force_N"] is None and section["force_at_deflection_N"] == {}
