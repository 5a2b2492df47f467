"""Fit of the effective-stiffness law to vacuum-sweep tables.

References: tables generated from known parameters (the fit must return them), and a
sweep computed with the Newton solver itself in the linear regime, where k_eff = P/delta
is exactly proportional to EI (so the fit must recover the law the rod was built with).
"""
import numpy as np
import pandas as pd
import pytest

from postproc.newton import Rod, StiffnessLaw, fit_law, solve


def test_fit_recovers_known_parameters_from_a_csv(tmp_path):
    v = np.linspace(0, 1, 11)
    k = 0.3 * (1 + 12.0 * v**1.5)
    path = tmp_path / "sweep.csv"
    pd.DataFrame({"v": v, "tip_y_mean_last": -0.01 / (1 + 12 * v**1.5), "k_eff": k,
                  "other": 1.0}).to_csv(path, index=False)
    fit = fit_law(path)
    assert fit.law.gain == pytest.approx(12.0, rel=1e-6)
    assert fit.law.exponent == pytest.approx(1.5, rel=1e-6)
    assert fit.scale == pytest.approx(0.3, rel=1e-6)
    assert fit.rms_relative_error < 1e-8
    fit_y = fit_law(path, quantity="tip_y")
    assert fit_y.law.gain == pytest.approx(12.0, rel=1e-6)
    assert fit_y.scale == pytest.approx(0.01, rel=1e-6)


def test_fit_reports_its_error_on_noisy_data():
    rng = np.random.default_rng(3)
    v = np.linspace(0, 1, 21)
    noise = rng.normal(scale=0.02, size=v.size)
    df = pd.DataFrame({"v": v, "k_eff": 2.0 * (1 + 5 * v) * (1 + noise)})
    fit = fit_law(df)
    # the RMS relative error of the best fit cannot exceed that of the true law
    true_rms = np.sqrt(np.mean((1 / (1 + noise) - 1) ** 2))
    assert 0.5 * true_rms < fit.rms_relative_error <= true_rms
    assert fit.law.gain == pytest.approx(5.0, rel=0.2)


def test_fit_recovers_the_law_of_a_newton_sweep():
    law = StiffnessLaw(gain=20.0, exponent=1.0)
    rod = Rod(n_nodes=21, length=0.15, EA=1e3, EI=2.45e-5, line_density=0.0)
    P = 1e-3 * 2.45e-5 / 0.15**2  # alpha = 1e-3: linear regime
    rows = []
    for v in np.linspace(0, 1, 6):
        sol = solve(rod, gravity=(0, 0, 0), tip_force=(0, -P, 0), v_profile=v, stiffness_law=law)
        rows.append({"v": v, "k_eff": P / -sol.tip[1], "tip_y_mean_last": sol.tip[1]})
    fit = fit_law(pd.DataFrame(rows))
    assert fit.law.gain == pytest.approx(20.0, rel=1e-3)
    assert fit.law.exponent == pytest.approx(1.0, rel=1e-3)
    assert fit.scale == pytest.approx(3 * 2.45e-5 / 0.15**3, rel=5e-3)  # 3 EI / L^3
    assert fit.rms_relative_error < 1e-3


def test_fit_leaves_out_failed_and_undefined_rows(tmp_path):
    # the format `jamrod sweep` writes: failed runs and tips resting on the floor (k_eff inf)
    path = tmp_path / "sweep.csv"
    path.write_text("v,tip_y_mean_last,k_eff,bond_energy_total,status\n"
                    "0,-0.1,0.5,1e-3,ok\n0.25,-0.05,1.0,1e-3,ok\n0.5,nan,nan,nan,failed\n"
                    "0.75,-0.03,inf,1e-3,ok\n1,-0.025,2.5,1e-3,ok\n0.9,-0.02,99.0,1e-3,unstable\n")
    fit = fit_law(path, fit_exponent=False)
    assert fit.n_points == 3 and fit.n_dropped == 3
    assert fit.law.gain == pytest.approx(4.0, rel=1e-6)  # 0.5 (1 + 4 v) through the ok rows


def test_fit_rejects_bad_tables(tmp_path):
    with pytest.raises(ValueError, match="k_eff"):
        fit_law(pd.DataFrame({"v": [0, 1], "tip_y_mean_last": [-0.1, -0.05]}))
    with pytest.raises(ValueError, match="two distinct"):
        fit_law(pd.DataFrame({"v": [0.5, 0.5], "k_eff": [1.0, 1.1]}))
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        fit_law(pd.DataFrame({"v": [0, 2], "k_eff": [1.0, 1.1]}))


def test_law_round_trips_through_json(tmp_path):
    import json
    law = StiffnessLaw(gain=7.0, exponent=0.8, axial_gain=0.5)
    path = tmp_path / "law.json"
    path.write_text(json.dumps({"law": law.to_dict()}))
    assert StiffnessLaw.load(path) == law
    with pytest.raises(ValueError):
        StiffnessLaw(gain=-1.0)
