"""The small sealed-bag scene run through the launcher: the tip cap's statics, the cap's pressure force from the
mesh, the packing's Love-Weber mean stress, containment, the bead-core Hertz law, 1 vs 2 ranks, the pipeline.

One run of 3d_bag_jammed at 30 mm (9 core nodes, 947 beads, 2,960 bag nodes; 8 ms, vacuum ramped in over 4 ms,
at rest from ~5 ms) through `run_case` is shared by the module; the 1-vs-2-rank check runs its own 300 steps.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from jamrod.case import bag_mesh, cases
from jamrod.deck import scene as decks
from jamrod.run import engine, runner
from postproc import bag_analysis, names
from postproc.dump import read_dump

OVERRIDES = {"core_length": 0.03, "n_core": 9, "vacuum_ramp_time": 0.004, "duration": 0.008, "dump_interval": 0.001}
SUMMARY_KEYS = ("n_beads", "n_membrane_nodes", "solid_fraction", "coordination_number", "pressure_Pa",
                "axial_force_cap_N")


@pytest.fixture(scope="module")
def bag_run(tmp_path_factory):
    engine.find_launcher()  # a UserError naming the launcher when it is not built
    run_dir = tmp_path_factory.mktemp("bag") / "run"
    info = runner.run_case("3d_bag_jammed", OVERRIDES, run_dir=run_dir, plot=False, quiet=True)
    if info["status"] != "ok":
        pytest.fail(f"bag run {info['status']}: {info['message']}")
    summary = json.loads((run_dir / "summary.json").read_text())
    params = bag_analysis.case_params(json.loads((run_dir / "params.json").read_text()))
    traj = read_dump(run_dir / "dump.atoms")
    return {"dir": run_dir, "info": info, "summary": summary, "p": params, "traj": traj,
            "thermo": bag_analysis.thermo_row(run_dir / "log.liggghts", int(traj.steps[-1]))}


def test_pipeline_reports_the_bag_figures(bag_run):
    """`run_case` end to end: status ok, the bag keys in summary.json, the counts equal to the rendered case's."""
    s, p = bag_run["summary"], bag_run["p"]
    assert s["status"] == "ok" and "analysis" not in bag_run["info"], bag_run["info"].get("analysis")
    missing = [k for k in SUMMARY_KEYS if s.get(k) is None]
    assert not missing, f"summary.json lacks {missing}"
    assert (s["n_beads"], s["n_membrane_nodes"]) == (p["n_beads"], p["n_membrane_nodes"])
    print(f"\nsolid fraction {s['solid_fraction']:.4f}, Z {s['coordination_number']:.3f} (all contacts "
          f"{s['coordination_number_all']:.3f}), rattlers {s['rattler_fraction']:.4f}")


def test_tip_cap_statics(bag_run):
    """Beads + core - skin tension = pressure force on the cap, to 2 %.

    The skin's tension is the middle third's mean axial Cauchy stress f_bag[6] times the reference thickness and
    circumference; at the cap it differs by the beads' friction on the outer thirds of the skin (mu 0.8) and by the
    thickness's change under a strain of a few per cent: a few per cent of a term that is 5 % of the balance."""
    s = bag_run["summary"]
    assert abs(s["cap_statics_residual"]) < 0.02, s
    alone = s["axial_force_cap_N"] / s["cap_pressure_force_N"] - 1.0
    print(f"\ncap statics: beads {s['cap_beads_force_N']:.4f} N + core {s['core_compression_force_N']:.4f} N - skin "
          f"{s['skin_axial_force_N']:.4f} N vs pressure {s['cap_pressure_force_N']:.4f} N: residual "
          f"{s['cap_statics_residual']:+.4f}; beads + core alone {alone:+.4f} of p x the cap's projected area, "
          f"{s['cap_area_force_ratio'] - 1:+.4f} of p pi R^2")


def test_cap_pressure_force_is_p_times_the_faceted_projected_area(bag_run):
    """-f_bag[2] = p v sum over triangles of (A n) . t x (its cap nodes) / 3, from the dumped nodes and the mesh
    file (t the core's last segment). 1e-6 relative: the thermo line prints 8 digits."""
    run, p = bag_run, bag_run["p"]
    traj = run["traj"]
    tags, roles, tris, _ = bag_mesh.read_mesh(run["dir"] / names.BAG_MESH_FILE)
    where = {int(t): k for k, t in enumerate(traj.ids)}
    X = traj.positions[-1]
    cap = set(tags[roles == "cap"].tolist())
    idx = np.vectorize(where.get)(tris)
    a, b, c = X[idx[:, 0]], X[idx[:, 1]], X[idx[:, 2]]
    area_n = 0.5 * np.cross(b - a, c - a)
    share = np.isin(tris, list(cap)).sum(axis=1) / 3.0
    core = X[traj.types == p["core_type"]]
    t = (core[-1] - core[-2]) / np.linalg.norm(core[-1] - core[-2])
    force = -run["summary"]["pressure_Pa"] * (share[:, None] * area_n).sum(axis=0) @ t
    assert force == pytest.approx(run["thermo"][names.fix_output(names.BAG_FIX, 2)], rel=1e-6)


def test_love_weber_mean_stress(bag_run):
    """sigma_mean = (1/3V) sum_beads sum_contacts |r_branch| F_n against its boundary-traction estimate, 8 %.

    The mean stress of a packing at rest is (1/3V) sum over its boundary's contacts of x . f (Love-Weber with
    every bead in equilibrium). The estimate takes the boundary loads from the fixes, not the contact dump: the
    skin's pressure p on the node-centre cylinder (mean radius R_n, length L_g between the caps' inner faces)
    acting at the contact radius R_n - r_n, the beads' push on the tip cap -f_bag[1] over L_g, the core's normal
    force f_cc[4] at r_c. It leaves out the friction the skin (mu 0.8), the caps and the core put on the packing
    (their x . f_t) and puts the skin's whole pressure onto the packing at one radius, where the skin's own tension
    carries part of it near the caps: the 8 % band. sigma_mean / p is reported, not asserted: it is not 1. A
    hydrostatic p would give skin 2 R_o^2 / (3 (R_o^2 - r_c^2)), caps 1/3, core -2 r_c^2 / (3 (R_o^2 - r_c^2)); the
    caps press the packing with the pressure on their whole area pi R^2 over the packing's smaller section, the
    core carrying a tenth of it, and the shielded core pushes back with well under p (summary love_weber_parts_Pa)."""
    s, p, traj = bag_run["summary"], bag_run["p"], bag_run["traj"]
    X, ids, types = traj.positions[-1], traj.ids, traj.types
    core = X[types == p["core_type"]]
    _, _, _, d = bag_analysis.polyline_coords(X[types == p["membrane_type"]], core)
    r_n, r_c = p["skin_node_radius"], p["core_radius"]
    base = (ids >= p["bag_base_ids"][0]) & (ids <= p["bag_base_ids"][1])
    tip = (ids >= p["bag_cap_ids"][0]) & (ids <= p["bag_cap_ids"][1])
    length = X[tip, 0].mean() - X[base, 0].mean() - 2.0 * r_n
    R_n = float(np.mean(d))
    boundary = (s["pressure_Pa"] * 2.0 * math.pi * R_n * length * (R_n - r_n) + s["cap_beads_force_N"] * length
                - bag_run["thermo"][names.fix_output(names.CORE_CONTACT_FIX, 4)] * r_c)
    estimate = boundary / (3.0 * s["granular_volume_m3"])
    sigma = s["love_weber_mean_stress_Pa"]
    print(f"\nLove-Weber mean stress {sigma:.1f} Pa = {sigma / s['pressure_Pa']:.4f} p; boundary estimate "
          f"{estimate:.1f} Pa (ratio {sigma / estimate:.4f}); core pressure "
          f"{s['core_contact_force_N'] / (2 * math.pi * r_c * length) / s['pressure_Pa']:.3f} p; parts / p "
          + ", ".join(f"{k} {v / s['pressure_Pa']:+.4f}" for k, v in s["love_weber_parts_Pa"].items()))
    assert sigma == pytest.approx(estimate, rel=0.08)


def test_no_bead_leaves_the_bag(bag_run):
    """In every frame each bead's distance from the core's axis + r_i <= the local skin radius (the mean distance of
    its 3 nearest cylinder nodes), and it lies between the caps' node planes.

    Tolerance 0: a bead resting in a hole of the triangulation touches three node spheres and its surface stays
    sqrt((r_b + r_n)^2 - rho_h^2) - r_b inside their centres (rho_h the hole's circumradius, h / sqrt(3) = 0.58 mm:
    0.38 mm inside); it reaches the centres' surface only once a hole has stretched to rho_h = sqrt(r_n^2 + 2 r_b
    r_n) (1.94 x), long before a bead can pass (docs/bag.md, containment)."""
    p, traj = bag_run["p"], bag_run["traj"]
    ids, types = traj.ids, traj.types
    X0 = traj.positions[0]
    bag = np.isin(types, (p["membrane_type"], p["cap_type"]))
    cyl = bag & (np.abs(np.hypot(X0[:, 1], X0[:, 2]) - p["skin_radius"]) < 1e-9)
    base = (ids >= p["bag_base_ids"][0]) & (ids <= p["bag_base_ids"][1])
    tip = (ids >= p["bag_cap_ids"][0]) & (ids <= p["bag_cap_ids"][1])
    beads = types == p["bead_type"]
    r = traj["radius"][0][beads]
    for k, step in enumerate(traj.steps):
        X = traj.positions[k]
        core = X[types == p["core_type"]]
        _, near = cKDTree(X[cyl]).query(X[beads], k=3)
        _, _, _, d_nodes = bag_analysis.polyline_coords(X[cyl], core)
        _, _, _, d_beads = bag_analysis.polyline_coords(X[beads], core)
        radial = d_beads + r - d_nodes[near].mean(axis=1)
        assert radial.max() <= 0.0, f"step {step}: bead {ids[beads][np.argmax(radial)]} {radial.max():.3g} m out"
        assert (X[beads, 0] - r).min() >= X[base, 0].max(), f"step {step}: a bead behind the base cap"
        assert (X[beads, 0] + r).max() <= X[tip, 0].min(), f"step {step}: a bead beyond the tip cap"


def test_core_contact_hertz_matches_the_fix(bag_run):
    """Sum of the bead-core normal forces by the Hertz law from the dumped geometry and velocities
    (bag_analysis.core_contacts, docs/core_contact.md) = fix core/contact's f_cc[4], 1e-6 relative (8 printed
    digits; the dashpot's share, from end-of-step rather than half-step velocities, is 1e-5 of the sum)."""
    s = bag_run["summary"]
    assert s["core_contacts"] > 0
    assert s["core_contact_force_N"] == pytest.approx(s["core_contact_force_fix_N"], rel=1e-6)


def test_one_and_two_ranks_agree(tmp_path):
    """300 steps of the same deck on 1 and 2 ranks (LIGGGHTS splits the box 2 x 1 x 1 along x: both ranks own
    beads and bag nodes): tip and bead positions within 1e-10 m. Only the summation order differs; over 300
    steps its round-off grows to far below that."""
    p = cases.load_case("3d_bag_jammed", OVERRIDES)
    final = {}
    for n in (1, 2):
        cwd = tmp_path / f"np{n}"
        cwd.mkdir()
        decks.write_case(p, cwd)
        proc = engine.run_liggghts("in.deck", cwd, np=n, variables={"steps": 300, "dump_every": 300})
        assert proc.returncode == 0, engine.error_message(cwd, proc, "log.liggghts")
        if n == 2:
            log = (cwd / "log.liggghts").read_text()
            assert "2 by 1 by 1 MPI processor grid" in log, "expected the box split along x"
        traj = read_dump(cwd / "dump.atoms")
        assert int(traj.steps[-1]) == 300
        if n == 2:  # the split plane: the box's mid-x (an even split of a shrink-wrapped box)
            mid = traj.box[-1, 0].mean()
            for t in (names.BEAD_TYPE, names.MEMBRANE_TYPE):
                x = traj.positions[-1][traj.types == t, 0]
                assert x.min() < mid < x.max(), f"type {t} atoms on one rank only"
        final[n] = traj
    one, two = final[1], final[2]
    assert np.array_equal(one.ids, two.ids)
    X1, X2 = one.positions[-1], two.positions[-1]
    keep = np.isin(one.types, (names.CORE_TYPE, names.BEAD_TYPE))
    diff = np.abs(X1[keep] - X2[keep]).max()
    moved = np.abs(X1[keep] - one.positions[0][keep]).max()
    print(f"\n1 vs 2 ranks after 300 steps: largest core/bead position difference {diff:.3g} m "
          f"(largest displacement {moved:.3g} m)")
    assert diff < 1e-10
