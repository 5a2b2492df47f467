"""The sealed-bag probe's fast case (cases/3d_bag_probe_fast.toml; docs/tradeoff.md, "The bag probe") and the
protocol's end at the first loading's peak (case key load_end = "peak", docs/loading.md) it rests on.

References: the dynamic case's own deck (the fast deck differs from it in the run's length and the thermo rows'
count only), the protocol's arithmetic (duration), the full protocol's reading of the same samples, and a small
bag run through the whole protocol, against which the same run ended at the peak is held (seconds).
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from jamrod.case import cases, stability
from jamrod.deck import scene as decks
from postproc.errors import UserError
from jamrod.run import engine, runner
from postproc import loading

REPO = Path(__file__).resolve().parent.parent
FAST = "3d_bag_probe_fast"
RESULTS = REPO / "results" / "bag_fast_results.json"


def _var(text: str, name: str) -> float:
    m = re.search(rf"^variable {name} index (\S+)", text, re.M)
    assert m, f"variable {name} not in the deck"
    return float(m.group(1))


def test_fast_deck_carries_its_settings():
    """The rendered deck is the dynamic reference's (3d_bag_probe at v = 1, 7.5 mm/s) but for the run's length and
    the thermo rows' count, and the run ends at the first loading's peak with bag_v1's thermo rows (every 40 steps:
    studies/bag_probe_study.py's reading, thermo_count = 98,000 steps / 40)."""
    p = cases.load_case(FAST)
    ref = cases.load_case("3d_bag_probe", {"vacuum_level": 1.0, "load_rate": 7.5e-3, "thermo_count": 2450})
    text, ref_text = decks.render_case(p), decks.render_case(ref)
    for name, value in (("dt", 1.0e-6), ("vacuum_level", 1.0), ("vacuum_ramp_time", 0.004), ("load_start", 0.008),
                        ("load_max", 3.0e-4), ("load_rate", 7.5e-3)):
        assert _var(text, name) == pytest.approx(value, rel=1e-9), name
    # the run ends at the peak: start + load_max / load_rate = 8 ms + 40 ms (the protocol's arithmetic)
    assert _var(text, "steps") == round((0.008 + 3.0e-4 / 7.5e-3) / 1.0e-6) == 48000
    assert _var(text, "thermo_every") == 40 == _var(ref_text, "thermo_every")
    differ = {a.split("#")[0].split()[1] if a.startswith("variable") else a
              for a, b in zip(text.splitlines(), ref_text.splitlines()) if a != b and not a.startswith("#")}
    assert len(text.splitlines()) == len(ref_text.splitlines())
    assert differ == {"steps"}, differ  # thermo_every equal (both 40); everything else the same deck
    assert p["n_beads"] == ref["n_beads"] and p["n_membrane_nodes"] == ref["n_membrane_nodes"]
    assert p["dt"] <= p["stability_safety"] * stability.assess(p).dt_crit


def test_peak_end_sets_the_run_length_and_refuses_a_release():
    """load_end = "peak": duration = tip_force_start + load_max / load_rate; a hold or more cycles are refused."""
    ov = {"load_end": "peak", "load_hold": 0.0}
    p = cases.load_case("3d_bag_probe", ov)
    assert p["duration"] == pytest.approx(p["tip_force_start"] + p["load_max"] / p["load_rate"], rel=1e-12)
    assert p["load_end_time"] == pytest.approx(p["duration"], rel=1e-12)
    full = cases.load_case("3d_bag_probe")
    assert full["duration"] == pytest.approx(full["tip_force_start"] + 2 * full["load_max"] / full["load_rate"]
                                             + full["load_hold"], rel=1e-12)
    for bad in ({"load_hold": 0.01}, {"load_hold": 0.0, "load_cycles": 2}):
        with pytest.raises(UserError, match="load_end"):
            cases.load_case("3d_bag_probe", dict(ov, **bad))


def _curve(t: np.ndarray, start: float, phase: float, k0: float, f_yield: float, k1: float):
    """A cosine push to 1 mm and its release: F = k0 d up to f_yield, then the tangent k1; unloading elastic (k0)."""
    s = np.clip((t - start) / phase, 0.0, 2.0)
    d = np.where(s <= 1.0, 0.5e-3 * (1 - np.cos(np.pi * s)), 0.5e-3 * (1 + np.cos(np.pi * (s - 1.0))))
    d_y = f_yield / k0
    f_up = np.where(d <= d_y, k0 * d, f_yield + k1 * (d - d_y))
    f_peak = f_yield + k1 * (1e-3 - d_y)
    f_down = np.maximum(f_peak - k0 * (1e-3 - d), 0.0)
    return d, np.where(s <= 1.0, f_up, f_down)


def test_peak_reading_is_the_full_protocols_first_loading():
    """The figures of a run ended at the peak equal those the full protocol reads from the same first loading.

    Reference: loading.analyse on the full record (load, release, hold); the run ended at the peak is its
    samples up to the peak (the trajectory up to there is the same: nothing later acts on it). Equal to
    round-off (1e-12); residual and loop are None (no unloading), the full record's are not.
    """
    start, phase = 0.01, 0.04
    t = np.arange(0.0, start + 2 * phase + 0.01, 2e-5)
    d, f = _curve(t, start, phase, k0=2000.0, f_yield=0.2, k1=200.0)
    ke = np.full_like(t, 1e-9)
    full = loading.analyse(t, d, f, ke, loading.Protocol(start, phase, 1), initial_range=1e-4)
    cut = t <= start + phase + 1e-12
    peak = loading.analyse(t[cut], d[cut], f[cut], ke[cut], loading.Protocol(start, phase, 1, to_peak=True),
                           initial_range=1e-4)
    for key in ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "yield_force_N", "yield_deflection_m",
                "peak_deflection_m", "peak_force_N"):
        assert getattr(peak, key) == pytest.approx(getattr(full, key), rel=1e-12, abs=1e-15), key
    assert peak.initial_stiffness_N_per_m == pytest.approx(2000.0, rel=1e-6)  # the curve's own slope
    assert peak.residual_deflection_m is None and peak.hysteresis_J is None
    assert full.residual_deflection_m is not None and full.hysteresis_J > 0
    assert loading.Protocol.from_params({"load": {"protocol": True, "start": start, "phase_time": phase, "cycles": 1,
                                                  "end": "peak"}}).end == pytest.approx(start + phase)


# A 30 mm bag (9 core nodes at the probe's 3.75 mm) with a skin of 2 r_b, evacuated over 2 ms and pushed 30 um in
# 2 ms from 3 ms: a few seconds of run. What the test checks (the run ended at the peak is the whole run's first
# loading) holds for any settings; these only make the scene small.
SMALL = {"core_length": 0.03, "n_core": 9, "skin_node_spacing": 0.002, "vacuum_ramp_time": 0.002,
         "tip_force_start": 0.003, "load_max": 3.0e-5, "load_rate": 1.5e-2, "load_initial_range": 1.0e-5,
         "dump_interval": 0.001}


def _rows_every_25_steps(overrides: dict) -> dict:
    """overrides plus the thermo_count that puts a thermo row every 25 steps in both runs (the same rows)."""
    p = cases.load_case(FAST, dict(overrides, thermo_count=1))
    return dict(overrides, thermo_count=p["steps"] // 25)


@pytest.mark.liggghts
def test_small_bag_peak_run_reads_the_whole_protocols_first_loading(tmp_path):
    """The fast case on a small bag, ended at the peak, reads the first loading of the same run through the whole
    protocol (push and release).

    Reference: the whole-protocol run (load_end = "release", no hold), a second run through the launcher: the
    trajectory up to the peak is the same (nothing later acts on it), so k0, k_sec, the yield and the peak agree
    to round-off (1e-9), and the ended run has no residual and no loop.
    """
    engine.find_launcher()
    out = {}
    for end in ("peak", "release"):
        ov = _rows_every_25_steps(dict(SMALL, load_end=end, load_hold=0.0))
        info = runner.run_case(FAST, ov, run_dir=tmp_path / end, plot=False, quiet=True, force=True)
        assert info["status"] == "ok", info["message"]
        out[end] = json.loads((tmp_path / end / "summary.json").read_text())
    for key in ("initial_stiffness_N_per_m", "secant_stiffness_N_per_m", "peak_deflection_m", "peak_force_N"):
        assert out["peak"][key] is not None and out["peak"][key] > 0, key
        assert out["peak"][key] == pytest.approx(out["release"][key], rel=1e-9), key
    y_peak, y_full = out["peak"]["yield_force_N"], out["release"]["yield_force_N"]
    assert (y_peak is None and y_full is None) or y_peak == pytest.approx(y_full, rel=1e-9)
    assert out["peak"]["residual_deflection_m"] is None and out["peak"]["hysteresis_J"] is None
    assert out["release"]["residual_deflection_m"] is not None and out["release"]["hysteresis_J"] is not None
