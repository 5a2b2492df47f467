"""The quasi-static membrane probe (cases/3d_membrane_smooth_*_fast.toml; docs/tradeoff.md, "The membrane probe").

The fast cases trade the time history for steps: a step near the critical one, short ramps, drag near the
first bending mode's critical damping, and fix settle/stop. What they must keep is the settled tip, the
figure the probe reads. References: the static elastica of the same discrete rod from the Newton solver
(postproc.newton, a second implementation that has no dynamics at all), and the fully dynamic probe's
tip deflection recorded by studies/fast_preset_study.py in results/fast_preset_results.json.
"""
from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest

from jamrod.case import cases, stability
from jamrod.deck import scene as decks
from jamrod.run import runner

REPO = Path(__file__).resolve().parent.parent
FAST = "3d_membrane_smooth_jammed_fast"
# The preset's stated accuracy (docs/tradeoff.md): the settled tip within 2 % of the dynamic reference's
# deflection (measured: 0.2-1.1 % over the study's settle settings; the reference's own distance from rest 0.44 %).
TOL = 0.02


def _newton_tip_y(p) -> float:
    """Static tip y (m) of the bare core of case p: the elastica of the same n_core-node rod."""
    from postproc.newton import solve
    from postproc.newton.case import problem_from_case

    prob = problem_from_case(p)
    sol = solve(prob.rod, **prob.kwargs)
    return float((sol.positions + prob.offset)[-1, 1])


def _tip(run_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    with open(Path(run_dir) / "tip.csv") as fh:
        rows = list(csv.reader(fh))
    data = np.array(rows[1:], dtype=float)
    return data[:, rows[0].index("time")], data[:, rows[0].index("y")]


def _settled(run_dir: Path) -> float:
    """Simulated time (s) of fix settle/stop's settling line in the log; fails when the run did not settle."""
    m = re.search(r"jamrod-status: settled at step \d+ time ([0-9.eE+-]+)", (Path(run_dir) / "log.liggghts").read_text())
    assert m, f"{run_dir}: the run did not settle (no 'jamrod-status: settled' line in log.liggghts)"
    return float(m.group(1))


@pytest.mark.parametrize("name", [FAST, "3d_membrane_smooth_unjammed_fast"])
def test_calibration_fast_deck_has_the_preset(name):
    """The rendered deck carries what the case file says: dt, ramps, drag, the settle fix and its run style."""
    p = cases.load_case(name)
    text = decks.render_case(p)
    for var, value in (("dt", 1.375e-4), ("vacuum_ramp_time", 0.2), ("tip_force_start", 0.3),
                       ("tip_force_ramp", 0.5), ("viscous_damping", 7.5e-4), ("settle_tip_speed_max", 5e-4),
                       ("settle_window", 18), ("settle_every", 100)):
        m = re.search(rf"^variable {var} index (\S+)", text, re.M)
        assert m and float(m.group(1)) == pytest.approx(value, rel=1e-9), f"{name}: variable {var}"
    assert re.search(r"^fix \S+ free settle/stop every \$\{settle_every\} window \$\{settle_window\} "
                     r"vmax \$\{settle_tip_speed_max\} tip tip after \$\{settle_after\} action stop", text, re.M)
    assert re.search(r"^run_style verlet/settle", text, re.M)
    # settle checks count from the end of the load ramp, 0.3 + 0.5 s
    assert float(re.search(r"^variable settle_after index (\S+)", text, re.M).group(1)) == pytest.approx(0.8)
    # the step stays under the scene's own estimate of the critical step
    assert p["dt"] <= p["stability_safety"] * stability.assess(p).dt_crit
    # the load ramp is shorter than the first bending period: the drag, not the ramp, keeps the response quiet
    assert p["tip_force_ramp"] < stability.first_mode_period(p)


@pytest.mark.liggghts
def test_fast_bare_core_settles_at_the_static_elastica(tmp_path):
    """The fast settings on the probe's bare core (no sleeve): the settled tip is the static elastica's.

    Reference: Newton's equilibrium of the same 41-node rod under the same tip load (no dynamics, no drag).
    Tolerance 2 % of the deflection, the preset's stated accuracy: at the settle bound (tip speed 5e-4 m/s
    held for 0.25 s) a swing of the bare core (period 2.1 s) can be at most 2 v / (omega^2 W) = 2.1 % of it.
    Drag only acts on a moving node, so a settled run carries no drag force: a wrong (stiffer) answer here
    would mean the fast path biases the static state.
    """
    p = cases.load_case(FAST, {"sleeve": False, "vacuum_model": "none", "core_surface": "spheres"})
    info = runner.run_case(p, run_dir=tmp_path / "core", quiet=True, plot=False, timeout=120)
    assert info["status"] == "ok", info["message"]
    assert _settled(tmp_path / "core") < p["duration"]
    _, y = _tip(tmp_path / "core")
    y_static = _newton_tip_y(p)
    assert abs(y[-1] - y_static) <= TOL * abs(y_static), (y[-1], y_static)


@pytest.mark.liggghts
def test_fast_membrane_probe_matches_the_dynamic_run(tmp_path):
    """The jammed fast probe's settled tip deflection against the fully dynamic case's (10 s, dt 2.5e-5 s).

    References: the dynamic run's deflection recorded in results/fast_preset_results.json (tag `ref`, tip y
    before the load minus the mean of the last 20 %), and the bare core's static elastica (Newton): on the
    core's smooth surface the sleeve adds < 0.5 % (docs/membrane.md, secant 1.003-1.009). Tolerance 2 %.
    The fast run must also stop well before its 10 s cap (the speed-up it exists for).
    """
    p = cases.load_case(FAST)
    info = runner.run_case(p, run_dir=tmp_path / "fast", quiet=True, plot=False, timeout=300)
    assert info["status"] == "ok", info["message"]
    t_settled = _settled(tmp_path / "fast")
    assert t_settled < 0.7 * p["duration"], t_settled
    t, y = _tip(tmp_path / "fast")
    pre = (t >= p["tip_force_start"] - 0.2 - 1e-9) & (t <= p["tip_force_start"] + 1e-9)
    defl = float(y[pre].mean() - y[-1])
    runs = json.loads((REPO / "results" / "fast_preset_results.json").read_text())["runs"]
    ref = next(r for r in runs if r["scene"] == "3d_membrane_smooth_jammed" and r["tag"] == "ref")
    assert abs(defl - ref["defl"]) <= TOL * ref["defl"], (defl, ref["defl"])
    # the pipeline's figure (summary.json, what sweeps and k_eff read): the frames of the passing settle
    # checks, against the dynamic run's mean over its last quarter
    tip_y = json.loads((tmp_path / "fast" / "summary.json").read_text())["tip_y_mean_last"]
    assert abs(tip_y - ref["tip_y_mean_last"]) <= TOL * abs(ref["tip_y_mean_last"]), (tip_y, ref["tip_y_mean_last"])
    y_static = _newton_tip_y(cases.load_case(FAST, {"sleeve": False, "vacuum_model": "none", "core_surface": "spheres"}))
    assert abs(defl + y_static) <= TOL * abs(y_static), (defl, y_static)


def test_settled_window_reads_the_passing_checks(tmp_path):
    """postproc.analysis.settled_window: the steps N - (W - 1) E .. N of fix settle/stop's line (docs/runs.md).

    Reference: the arithmetic of the line's own numbers; a note-only or unsettled log gives None, so those
    runs keep the last-quarter mean.
    """
    from postproc.analysis import settled_window

    log = tmp_path / "log.liggghts"
    log.write_text("jamrod-status: settled at step 37000 time 5.0875 (criteria tip speed 0.000344884 <= 0.0005 m/s; "
                   "18 passing checks every 100 steps, from time 0.8 s; fix settle, action stop)\n")
    assert settled_window(log) == (37000 - 17 * 100, 37000)
    log.write_text("jamrod-status: settled at step 165800 time 4.145 (criteria ke 7.6e-11 <= 1e-10 J; 20 passing checks "
                   "every 100 steps, from time 2 s; fix settle, action note)\n")
    assert settled_window(log) is None
    log.write_text("Loop time of 1.0 on 1 procs for 10 steps with 2 atoms\n")
    assert settled_window(log) is None
