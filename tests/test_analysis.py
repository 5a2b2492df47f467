"""analyze_run / effective_stiffness on synthetic run folders whose answers are known in closed form."""
from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from postproc.analysis import (REQUIRED_SUMMARY_KEYS, analyze_run, distance_to_polyline, effective_stiffness,
                               last_quarter_mask)
from postproc.errors import UserError

H = 0.01       # rest length, m
R = 0.05       # arc radius of the deformed frames, m
N_CORE = 5
KBOND, EI = 500.0, 2e-5
STEPS = np.arange(5) * 100
DT = 1e-4
D_BEADS = (0.006, 0.009)  # bead offsets from the core along z, m


def core_frame(k):
    """Frame 0 straight; frame k > 0 an arc of radius R with chord H (1 + 0.01 k), bending down."""
    if k == 0:
        return np.stack([np.arange(N_CORE) * H, np.zeros(N_CORE), np.zeros(N_CORE)], axis=1)
    c = H * (1 + 0.01 * k)
    th = 2 * np.arcsin(c / (2 * R)) * np.arange(N_CORE)
    return np.stack([R * np.sin(th), -R * (1 - np.cos(th)), np.zeros(N_CORE)], axis=1)


def write_run(d, status="ok", nan_last=False, tip_force=(0.0, -0.1, 0.0), core=core_frame, log=True):
    d.mkdir(parents=True, exist_ok=True)
    params = {"case": d.name, "dim": 3, "n_core": N_CORE, "core_type": 1, "bead_type": 2, "kbond": KBOND,
              "cbond": 0.1, "bend_EI": EI, "rest_length": H, "core_length": H * (N_CORE - 1),
              "core_radius": 0.005, "bead_radius": 0.004, "dt": DT, "steps": int(STEPS[-1]), "dump_every": 100,
              "tip_force": list(tip_force),
              "vacuum": {"model": "contact", "level": 1.0, "profile": "uniform", "boundary_x": None},
              "ground_y": -0.03}
    (d / "params.json").write_text(json.dumps(params))
    (d / "run.json").write_text(json.dumps({"case": d.name, "status": status, "n_particles": N_CORE + 2, "dt": DT,
                                            "steps": int(STEPS[-1]), "wall_s": 1.5, "message": "boom" * (status != "ok")}))
    with open(d / "dump.atoms", "w") as fh:
        for k, step in enumerate(STEPS):
            x = core(k)
            beads = np.array([x[1] + [0, 0, D_BEADS[0]], x[3] - [0, 0, D_BEADS[1]]])
            rows = [(i + 1, 1, *x[i], 0.005) for i in range(N_CORE)] + \
                   [(N_CORE + 1 + j, 2, *beads[j], 0.004) for j in range(2)]
            rows = rows[::-1]  # ids out of order, as MPI dumps are
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\nITEM: BOX BOUNDS ff ff ff\n"
                     "-1 1\n-1 1\n-1 1\nITEM: ATOMS id type x y z radius f_extra\n")
            for r in rows:
                vals = ["nan" if nan_last and k == len(STEPS) - 1 and r[1] == 1 else repr(float(v)) for v in r[2:5]]
                fh.write(f"{r[0]} {r[1]} {' '.join(vals)} {r[5]} 0 \n")
    if log:
        lines = ["LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)", "Step Atoms KinEng vac core[1] core[2] core"]
        for s in range(0, int(STEPS[-1]) + 1, 50):
            lines.append(f"{s} 7 0.0 {1e-6 * s} {2e-6 * s} {3e-6 * s} {5e-6 * s}")
            if s == 200:
                lines.append("WARNING: something harmless (fix_vacuum_contact.cpp:1)")
        lines.append("Loop time of 0.1 on 1 procs for 400 steps with 7 atoms")
        (d / "log.liggghts").write_text("\n".join(lines) + "\n")
    return d


def expected_energy(k):
    if k == 0:
        return 0.0, 0.0
    c = H * (1 + 0.01 * k)
    stretch = (N_CORE - 1) * 0.5 * KBOND * (c - H) ** 2
    phi = 2 * np.arcsin(c / (2 * R))
    bend = (N_CORE - 2) * EI * (2 * np.tan(phi / 2)) ** 2 / (2 * H)
    return stretch, bend


def test_summary_has_required_keys_and_correct_values(tmp_path):
    d = write_run(tmp_path / "3d_jammed")
    s = analyze_run(d)
    on_disk = json.loads((d / "summary.json").read_text())
    assert on_disk == s
    for key in REQUIRED_SUMMARY_KEYS:
        assert key in on_disk, key
    assert s["case"] == "3d_jammed" and s["status"] == "ok" and s["n_particles"] == 7
    assert s["dt"] == DT and s["steps"] == 400 and s["wall_s"] == 1.5
    assert s["n_core"] == N_CORE and s["n_beads"] == 2 and s["n_frames"] == 5
    tips = np.array([core_frame(k)[-1] for k in range(5)])
    np.testing.assert_allclose(s["tip_final"], tips[-1], rtol=1e-14, atol=1e-15)
    assert s["tip_y_min"] == pytest.approx(tips[:, 1].min(), rel=1e-14)
    # last quarter: steps >= 300 -> frames 3 and 4
    assert s["tip_y_mean_last"] == pytest.approx(tips[3:, 1].mean(), rel=1e-14)
    st, be = expected_energy(4)
    assert s["bond_energy"]["stretch"] == pytest.approx(st, rel=1e-9)
    assert s["bond_energy"]["bend"] == pytest.approx(be, rel=1e-9)
    assert s["bond_energy"]["total"] == pytest.approx(st + be, rel=1e-9)
    c = H * 1.04
    kappa = 2 * np.tan(np.arcsin(c / (2 * R))) / H  # Voronoi length from the rest length H
    assert s["curvature_max"] == pytest.approx(kappa, rel=1e-12)
    assert s["bead_spread"]["mean"] == pytest.approx(np.mean(D_BEADS), rel=1e-12)
    assert s["bead_spread"]["max"] == pytest.approx(max(D_BEADS), rel=1e-12)
    assert s["bead_spread"]["initial_mean"] == pytest.approx(np.mean(D_BEADS), rel=1e-12)
    assert s["contact_energy_final"] == pytest.approx(1e-6 * 400)
    assert s["bond_energy_fix"] == {"stretch": pytest.approx(8e-4), "bend": pytest.approx(1.2e-3),
                                    "total": pytest.approx(2e-3), "step": 400}


def test_csv_tables(tmp_path):
    d = write_run(tmp_path / "run")
    analyze_run(d)
    tip = pd.read_csv(d / "tip.csv")
    assert list(tip.columns[:4]) == ["time", "x", "y", "z"]
    np.testing.assert_allclose(tip["time"], STEPS * DT, rtol=1e-14)
    np.testing.assert_allclose(tip["y"], [core_frame(k)[-1, 1] for k in range(5)], rtol=1e-14, atol=1e-16)
    en = pd.read_csv(d / "energy.csv")
    assert list(en.columns[:5]) == ["time", "stretch", "bend", "total", "contact"]
    want = np.array([expected_energy(k) for k in range(5)])
    np.testing.assert_allclose(en["stretch"], want[:, 0], rtol=1e-9, atol=1e-20)
    np.testing.assert_allclose(en["bend"], want[:, 1], rtol=1e-9, atol=1e-20)
    np.testing.assert_allclose(en["contact"], 1e-6 * STEPS, rtol=1e-12)
    cu = pd.read_csv(d / "curvature.csv")
    s_cols = [c for c in cu.columns if c.startswith("s_")]
    np.testing.assert_allclose([float(c[2:]) for c in s_cols], [H, 2 * H, 3 * H], rtol=1e-6)
    assert len(cu) == 5
    np.testing.assert_allclose(cu[s_cols].iloc[0], 0.0, atol=1e-12)
    cl = pd.read_csv(d / "centreline.csv")
    assert len(cl) == 5 * N_CORE
    np.testing.assert_allclose(cl[cl.step == 400][["x", "y", "z"]].to_numpy(), core_frame(4), atol=1e-15)


def test_failed_run_keeps_status_and_writes_valid_json(tmp_path):
    d = write_run(tmp_path / "blown", status="blew_up", nan_last=True)
    s = analyze_run(d)
    assert s["status"] == "blew_up" and s["message"] == "boom"
    assert s["tip_final"] == [None, None, None]
    assert s["tip_y_min"] == pytest.approx(min(core_frame(k)[-1, 1] for k in range(4)), rel=1e-14)
    json.loads((d / "summary.json").read_text())  # NaN written as null, file stays valid JSON
    # no dump at all: summary from run.json only
    (d / "dump.atoms").unlink()
    s = analyze_run(d)
    assert s["status"] == "blew_up" and s["tip_final"] is None


def test_missing_inputs_are_user_errors(tmp_path):
    with pytest.raises(UserError, match="no such run folder"):
        analyze_run(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(UserError, match=r"empty: not a run folder: it has none of params\.json, run\.json"):
        analyze_run(tmp_path / "empty")
    d = write_run(tmp_path / "nodump")
    (d / "dump.atoms").unlink()
    with pytest.raises(UserError, match="no dump.atoms"):
        analyze_run(d)


def test_effective_stiffness_from_two_loads(tmp_path):
    def flat(y):
        return lambda k: np.stack([np.arange(N_CORE) * H, np.linspace(0, y, N_CORE), np.zeros(N_CORE)], axis=1)
    lo = write_run(tmp_path / "lo", tip_force=(0, -0.1, 0), core=flat(-0.01))
    hi = write_run(tmp_path / "hi", tip_force=(0, -0.2, 0), core=flat(-0.03))
    assert effective_stiffness(lo, hi) == pytest.approx(0.1 / 0.02, rel=1e-9)
    with pytest.raises(UserError, match="same tip force"):
        effective_stiffness(lo, lo)


def test_helpers():
    nodes = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], dtype=float)
    pts = np.array([[0.5, 0.2, 0], [2, 0.5, 0], [-1, 0, 0], [1.5, 1.5, 0]])
    np.testing.assert_allclose(distance_to_polyline(pts, nodes), [0.2, 1.0, 1.0, np.sqrt(0.5)], rtol=1e-12)
    np.testing.assert_array_equal(last_quarter_mask(np.arange(9) * 10), [0] * 6 + [1] * 3)


@pytest.mark.parametrize("cut", ["between_lines", "inside_a_line", "inside_the_header"])
def test_a_dump_cut_mid_frame_is_analysed_without_that_frame_and_says_so(tmp_path, cut):
    """A run killed while LIGGGHTS wrote its last frame: the frame is dropped, the summary keeps its status
    and has a note naming the dump and the step. Reference: the uncut run's first four frames."""
    whole = write_run(tmp_path / "whole")
    d = write_run(tmp_path / "cut")
    text = (d / "dump.atoms").read_text()
    last = text.rfind("ITEM: TIMESTEP")
    at = {"between_lines": text.rfind("\n", 0, len(text) - 40) + 1, "inside_a_line": len(text) - 7,
          "inside_the_header": last + len("ITEM: TIMESTEP\n400\n")}[cut]
    (d / "dump.atoms").write_text(text[:at])
    (whole / "dump.atoms").write_text(text[:last])  # the reference: the same run with four frames
    with pytest.warns(UserWarning, match="truncated"):
        s = analyze_run(d)
    ref = analyze_run(whole)
    assert s["status"] == "ok" and s["n_frames"] == 4
    assert s["tip_final"] == ref["tip_final"] and s["tip_y_mean_last"] == ref["tip_y_mean_last"]
    notes = [n for n in s["notes"] if "truncated" in n]
    assert len(notes) == 1 and str(d / "dump.atoms") in notes[0], s["notes"]
    if cut != "inside_the_header":
        assert "step 400" in notes[0]
    assert json.loads((d / "summary.json").read_text())["notes"] == s["notes"]
