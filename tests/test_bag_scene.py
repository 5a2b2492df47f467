"""The small sealed-bag scene run through the launcher: the tip cap's statics, the cap's pressure force from the
mesh, the packing's Love-Weber mean stress, containment, the bead-core Hertz law, 1 vs 2 ranks, the pipeline.

One run of 3d_bag_jammed at 30 mm (9 core nodes, 947 beads, 2,960 bag nodes; 8 ms, vacuum ramped in over 4 ms,
at rest from ~5 ms) through `run_case` is shared by the module; the 1-vs-2-rank check runs its own 300 steps.
"""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from scipy.spatial import cKDTree

import bagkit as bk

from jamrod.case import bag_mesh, cases
from jamrod.deck import scene as decks
from jamrod.run import engine, runner
from postproc import bag_analysis, names
from postproc.dump import read_dump

pytestmark = pytest.mark.liggghts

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


# the contact dump's columns with force_tangential (LIGGGHTS' order: pos, id, force_normal, force_tangential,
# delta, contactPoint)
FRICTION_COLUMNS = names.CONTACT_COLUMNS[:12] + ("ftx", "fty", "ftz") + names.CONTACT_COLUMNS[12:]
assert names.CONTACT_COLUMNS[9:13] == ("fx", "fy", "fz", "delta")


@pytest.fixture(scope="module")
def friction_run(bag_run, tmp_path_factory):
    """The module's deck again, its contact dump with the tangential forces too (compute pair/gran/local
    allows one instance: force_tangential joins force_normal, and LIGGGHTS writes it right after it:
    FRICTION_COLUMNS). A compute changes nothing of the motion: the last frame is the module run's to the
    bit (checked). Returns the last frame's contact rows."""
    p = cases.load_case("3d_bag_jammed", OVERRIDES)
    cwd = tmp_path_factory.mktemp("bag_friction")
    deck = decks.write_case(p, cwd)
    text = deck.read_text()
    old = "pair/gran/local pos id force_normal delta contactPoint"
    assert old in text
    text = text.replace(old, "pair/gran/local pos id force_normal force_tangential delta contactPoint")
    ncol = len(names.CONTACT_COLUMNS)
    text = re.sub(r"(dump \S+ all local \S+ dump\.contacts(?: c_\w+\[\d+\])+)",
                  lambda m: m.group(1) + "".join(f" c_contacts[{k}]" for k in range(ncol + 1, ncol + 4)), text)
    text = text.replace('format "' + " ".join(["%.17g"] * ncol), 'format "' + " ".join(["%.17g"] * (ncol + 3)))
    deck.write_text(text)
    proc = engine.run_liggghts("in.deck", cwd, np=1)
    assert proc.returncode == 0, engine.error_message(cwd, proc, "log.liggghts")
    traj = read_dump(cwd / "dump.atoms")
    assert np.array_equal(traj.positions[-1], bag_run["traj"].positions[-1])
    _, _, rows = bag_analysis.read_local_dump(cwd / names.CONTACT_DUMP_FILE, int(traj.steps[-1]))
    assert rows.shape[1] == ncol + 3
    return rows


def love_weber_parts(bag_run, friction_run):
    """sigma / p, its parts and remainder (/ p), and the parts' estimates (/ p): the docstring of
    test_love_weber_parts_each_against_its_own_estimate says which and how."""
    s, p, traj, row = bag_run["summary"], bag_run["p"], bag_run["traj"], bag_run["thermo"]
    pressure, volume, sigma = s["pressure_Pa"], s["granular_volume_m3"], s["love_weber_mean_stress_Pa"]
    per_p = -1.0 / (3.0 * volume * pressure)           # a virial sum (N m) -> its share of sigma / p
    X, X0, ids, types = traj.positions[-1], traj.positions[0], traj.ids, traj.types
    rows = friction_run
    col = {c: k for k, c in enumerate(FRICTION_COLUMNS)}
    id1, id2 = rows[:, col["id1"]].astype(np.int64), rows[:, col["id2"]].astype(np.int64)
    _, first = np.unique(np.stack([np.minimum(id1, id2), np.maximum(id1, id2)], axis=1), axis=0, return_index=True)
    rows, id1, id2 = rows[first], id1[first], id2[first]    # a pair across two ranks is listed by both
    i1, i2 = np.searchsorted(ids, id1), np.searchsorted(ids, id2)
    fn, ft = rows[:, [col["fx"], col["fy"], col["fz"]]], rows[:, [col["ftx"], col["fty"], col["ftz"]]]
    cp = rows[:, [col["cx"], col["cy"], col["cz"]]]

    def boundary(kind_mask, force, component=slice(None)):
        """sum x_c . f_c over the beads' contacts with atoms of kind_mask (f on the bead)."""
        total = 0.0
        for side, other, sign in ((i1, i2, 1.0), (i2, i1, -1.0)):
            m = (types[side] == p["bead_type"]) & kind_mask[other]
            total += float(np.sum(cp[m][:, component] * sign * force[m][:, component]))
        return total

    tags, roles, tris, _ = bag_mesh.read_mesh(bag_run["dir"] / names.BAG_MESH_FILE)
    skin_role = np.isin(ids, tags[roles == "skin"])
    caps = types == p["cap_type"]
    parts = {"skin_normal": boundary(skin_role, fn) * per_p, "skin_friction": boundary(skin_role, ft) * per_p,
             "caps_axial": boundary(caps, fn + ft, 0) * per_p,
             "caps_in_plane": boundary(caps, fn + ft, slice(1, 3)) * per_p,
             "core_normal": s["love_weber_parts_Pa"]["core"] / pressure}
    # the dump's normal parts are the analysis' own (the same contacts)
    assert parts["skin_normal"] == pytest.approx(s["love_weber_parts_Pa"]["skin"] / pressure, rel=1e-9)
    rest = sigma / pressure - sum(parts.values())

    # skin: the nodes' equilibrium
    index = np.searchsorted(ids, tris)
    assert np.array_equal(ids[index], tris)
    tri_roles = roles[np.searchsorted(tags, tris)]
    elastic = (tri_roles == "skin").any(axis=1)
    f_skin = (bk.pressure_forces(X, index, pressure)
              + bk.svk_forces(X0, X, index[elastic], p["skin_youngs_modulus"], p["skin_thickness"],
                              p["skin_poisson_ratio"]))
    offset = 0.0
    for side, other, sign in ((i1, i2, 1.0), (i2, i1, -1.0)):
        m = (types[side] == p["bead_type"]) & skin_role[other]
        offset += float(np.sum(np.einsum("ij,ij->i", cp[m] - X[other[m]], -sign * (fn[m] + ft[m]))))
    skin_estimate = (float(np.sum(np.einsum("ij,ij->i", X[skin_role], f_skin[skin_role]))) - offset) * per_p
    # core: fix core/contact's normal force sum at the lever r_c
    core_estimate = p["core_radius"] * row[names.fix_output(names.CORE_CONTACT_FIX, 4)] * per_p
    # caps: the tip cap's pair force (fix membrane/bag) at its face
    tip = (ids >= p["bag_cap_ids"][0]) & (ids <= p["bag_cap_ids"][1])
    x_face = X[tip, 0].mean() - p["skin_node_radius"]
    caps_estimate = x_face * row[names.fix_output(names.BAG_FIX, 1)] * per_p
    estimates = {"skin": skin_estimate, "core_normal": core_estimate, "caps_axial": caps_estimate}
    return sigma / pressure, parts, rest, estimates


def test_love_weber_parts_each_against_its_own_estimate(bag_run, friction_run):
    """The packing's mean stress, sigma = (1/3V) sum_beads sum_contacts (x_c - x_b) . f_c, is at rest (every
    bead's forces balance) the boundary's sum (1/3V) sum x_c . f_c over the beads' contacts with the skin, the
    caps and the core, each with its normal and friction force (compressive positive; the origin on the axis
    at the clamp). Each part against an estimate of its own:

    - skin, normal + friction: the skin nodes' equilibrium. On a node at rest the beads' forces balance the
      pressure and the skin's tension, both formed here with numpy from the dumped positions and the mesh
      (bagkit.pressure_forces, bagkit.svk_forces), so sum x_c . f_c(on beads) = sum_nodes x_i . (f_p + f_e)
      - sum_c (x_c - x_i) . f_c(on the node) (the last term from the dump's contact points: the node's
      radius, 5 % of the part). Tolerance 1e-3: the skin nodes' residual motion (measured 2e-5);
    - core, normal: -r_c f_cc[4] / (3V) from fix core/contact's own sum of the normal forces, at the lever
      r_c of a straight core on the axis. The contact point lies at R_C - delta/2: tolerance 2 % (measured
      0.85 %, half the overlap over r_c);
    - caps, the axial part: x_face (-f_bag[1]) / (3V), the tip cap's pair force from fix membrane/bag at
      its nodes' plane less their radius; the base's own push at x = r_n adds r_n / L of it: tolerance 3 %
      (measured 1.5 %). Their in-plane part (the beads' push across the caps' node spheres) is reported;
    - what is left, the core's friction and the beads' inertia: within 0.03 p (measured -0.008 p).
    The skin's friction is 0.18 p here: an estimate that leaves it out is off by that much."""
    sigma, parts, rest, est = love_weber_parts(bag_run, friction_run)
    print("\nLove-Weber sigma / p = " + f"{sigma:.4f} = " + " + ".join(f"{k} {v:+.4f}" for k, v in parts.items())
          + f" + rest {rest:+.4f}; estimates: " + ", ".join(f"{k} {v:+.4f}" for k, v in est.items()))
    assert parts["skin_normal"] + parts["skin_friction"] == pytest.approx(est["skin"], rel=1e-3)
    assert parts["core_normal"] == pytest.approx(est["core_normal"], rel=0.02)
    assert parts["caps_axial"] == pytest.approx(est["caps_axial"], rel=0.03)
    assert abs(rest) < 0.03
    assert parts["skin_friction"] > 0.1  # the friction an estimate from the normal forces alone would miss


def test_love_weber_mean_stress(bag_run, friction_run):
    """The packing's mean stress (1/3V) sum_beads sum_contacts |r_branch| F_n (postproc.bag_analysis, normal forces
    and branch vectors only) against the boundary's loads from the fixes and the skin's equilibrium: the sum of
    the three estimates of test_love_weber_parts_each_against_its_own_estimate, plus the caps' in-plane part
    (measured, -0.025 p here), within 3 %: what the estimates leave out, the core's friction and the beads'
    inertia, is -0.008 p (0.7 %), the caps' estimate's own error 1.5 % of 0.42 p. sigma / p is 1.12: not 1
    (printed)."""
    sigma, parts, rest, est = love_weber_parts(bag_run, friction_run)
    total = est["skin"] + est["core_normal"] + est["caps_axial"] + parts["caps_in_plane"]
    print(f"\nLove-Weber mean stress {sigma:.4f} p against the boundary's {total:.4f} p")
    assert sigma == pytest.approx(total, rel=0.03)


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


@pytest.mark.mpi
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


def canonical_contacts(rows: np.ndarray) -> np.ndarray:
    """Contact rows (names.CONTACT_COLUMNS) with the lower atom ID first (positions swapped, the force on it
    reversed), sorted by the ID pair: a neighbour list built anew may list a pair the other way round."""
    col = {c: k for k, c in enumerate(names.CONTACT_COLUMNS)}
    rows = rows.copy()
    flip = rows[:, col["id1"]] > rows[:, col["id2"]]
    first, second = [col[c] for c in ("x1", "y1", "z1")], [col[c] for c in ("x2", "y2", "z2")]
    rows[np.ix_(flip, first + second)] = rows[np.ix_(flip, second + first)]
    rows[np.ix_(flip, [col["id1"], col["id2"]])] = rows[np.ix_(flip, [col["id2"], col["id1"]])]
    rows[np.ix_(flip, [col["fx"], col["fy"], col["fz"]])] *= -1.0
    return rows[np.lexsort((rows[:, col["id2"]], rows[:, col["id1"]]))]


def test_pipeline_resume_of_a_killed_bag_run_continues_it(bag_run, tmp_path):
    """`jamrod run` of the module's case killed (SIGKILL, the whole process group) past its restart file of
    step 5000, then `jamrod run --resume`: the last frame's atoms, the contact dump's last frame and the summary's
    figures equal the uninterrupted module run's: up to the restart's step bit for bit, after it to 1e-12 m
    (measured 2e-14 m at the end: fix restart/verlet and the fixes' restart state continue the same operations,
    the set-up's new neighbour list sums the pair's forces in another order), the contacts' columns to 1e-9 of
    their largest value (measured 1e-11) and the summary's figures to 1e-9 relative."""
    import subprocess
    import sys

    from test_resume import _kill_when, _set
    cut = tmp_path / "cut"
    cmd = [sys.executable, "-m", "jamrod", "run", "3d_bag_jammed", *_set(OVERRIDES), "-o", str(cut)]
    _kill_when(cmd, cut, step=5200, timeout=600)
    assert (cut / "restart.5000").is_file()
    done = subprocess.run([sys.executable, "-m", "jamrod", "run", "3d_bag_jammed", "--resume", str(cut)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    info = json.loads((cut / "run.json").read_text())
    assert info["status"] == "ok" and info["resumed_from"], info
    ref, got = read_dump(bag_run["dir"] / "dump.atoms"), read_dump(cut / "dump.atoms")
    assert list(got.steps) == list(ref.steps)
    before = ref.steps <= 5000
    assert np.array_equal(got.positions[before], ref.positions[before])
    assert np.abs(got.positions - ref.positions).max() < 1e-12
    assert np.abs(got.positions[-1] - got.positions[before][-1]).max() > 1e-5, "it moved after the resume"
    step = int(ref.steps[-1])
    _, _, a = bag_analysis.read_local_dump(bag_run["dir"] / names.CONTACT_DUMP_FILE, step)
    _, _, b = bag_analysis.read_local_dump(cut / names.CONTACT_DUMP_FILE, step)
    a, b = canonical_contacts(a), canonical_contacts(b)
    assert a.shape == b.shape and np.array_equal(a[:, 6:8], b[:, 6:8])
    assert np.all(np.abs(a - b) <= 1e-9 * np.abs(a).max(axis=0))  # each column to 1e-9 of its largest value
    s = json.loads((cut / "summary.json").read_text())
    for name in ("love_weber_mean_stress_Pa", "axial_force_cap_N", "solid_fraction"):
        assert s[name] == pytest.approx(bag_run["summary"][name], rel=1e-9), name
