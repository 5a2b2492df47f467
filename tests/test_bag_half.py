"""The half-jammed bag (3d_bag_half_jammed, small): two chambers split by a septum glued to the core.

One run at 30 mm (9 core nodes; the septum on core node 5 at x = 15 mm; 8 ms, the distal chamber's vacuum
ramped in over 4 ms) through `run_case` is shared by the module. packing_solid_fraction 0.5: the two 13.8 mm
chambers (7 bead diameters) have end walls on both sides, which lower the attainable random fraction below the
default 0.55 (the full-length case packs 75 mm chambers at 0.55). References: the septum's plane from the core's
dumped nodes (a bead on the wrong side has crossed it), the pressure force from the dumped positions and the mesh
(fix membrane/bag's septum rule evaluated with numpy), the chambers' volumes from the dumped skin (divergence
theorem), and the mesh's own septum-spacing rule for the errors.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from jamrod.case import bag, bag_mesh, cases
from jamrod.run import engine, runner
from postproc import names
from postproc.dump import read_dump
from postproc.errors import UserError

CASE = "3d_bag_half_jammed"
OVERRIDES = {"core_length": 0.03, "n_core": 9, "vacuum_ramp_time": 0.004, "duration": 0.008,
             "packing_solid_fraction": 0.5}


def thermo_at(log_path, step: int) -> dict:
    """The last thermo table's row at `step`, keyed by the header's names (f_bag[8] printed as bag[8])."""
    lines = log_path.read_text().splitlines()
    head = [i for i, line in enumerate(lines) if line.split()[:1] == ["Step"]][-1]
    cols = lines[head].split()
    for line in lines[head + 1:]:
        w = line.split()
        if w and w[0] == str(step):
            return {c: float(v) for c, v in zip(cols, w)}
    raise AssertionError(f"{log_path}: no thermo row at step {step}")


@pytest.fixture(scope="module")
def half_run(tmp_path_factory):
    engine.find_launcher()
    run_dir = tmp_path_factory.mktemp("half") / "run"
    info = runner.run_case(CASE, OVERRIDES, run_dir=run_dir, plot=False, quiet=True)
    if info["status"] != "ok":
        pytest.fail(f"half-jammed run {info['status']}: {info['message']}")
    params = json.loads((run_dir / "params.json").read_text())
    traj = read_dump(run_dir / "dump.atoms")
    tags, roles, tris, kinds = bag_mesh.read_mesh(run_dir / names.BAG_MESH_FILE)
    disc = np.array([r.startswith("disc ") for r in roles])
    K = {int(r.split()[1]) for r in roles[disc]}
    assert len(K) == 1, K
    where = {int(t): k for k, t in enumerate(traj.ids)}
    core = np.array([where[i] for i in range(1, OVERRIDES["n_core"] + 1)])
    return {"dir": run_dir, "params": params, "case": cases.load_case(CASE, OVERRIDES), "traj": traj, "tags": tags, "roles": roles, "tris": tris,
            "kinds": kinds, "disc": disc, "K": K.pop(), "where": where, "core": core,
            "beads": np.flatnonzero(traj.types == names.BEAD_TYPE)}


def septum_plane(run, X):
    """(point, unit normal) of the septum's plane: core node K and its centred tangent x_{K+1} - x_{K-1}
    (the frame fix membrane/bag carries the disc in)."""
    c, k = run["core"], run["K"] - 1
    t = X[c[k + 1]] - X[c[k - 1]]
    return X[c[k]], t / np.linalg.norm(t)


@pytest.mark.liggghts
def test_septum_sits_on_the_core_node_at_the_boundary(half_run):
    """The rendered case: K is the core node nearest L/2 (node 5 of 9, exactly L/2), vacuum_boundary_x is its x,
    every disc node lies in its plane at the start, and the two chambers hold the bead counts the case derives
    from each chamber's own draw (seeds packing_seed and packing_seed + 1). Exact (integers; x to 1e-15 m)."""
    run = half_run
    X0 = run["traj"].positions[0]
    assert run["K"] == 5
    x_s = run["params"]["vacuum_boundary_x"]
    assert x_s == pytest.approx(0.015, abs=1e-15)
    disc_x = X0[[run["where"][int(t)] for t in run["tags"][run["disc"]]], 0]
    assert np.abs(disc_x - x_s).max() < 1e-15
    p = run["case"]
    counts = [len(bag._bead_radii(p, x1 - x0, seed)) for x0, x1, seed in bag.chambers(p)]
    xb = X0[run["beads"], 0]
    assert [int(np.sum(xb < x_s)), int(np.sum(xb > x_s))] == counts


@pytest.mark.liggghts
def test_beads_stay_in_their_chamber(half_run):
    """In every dump frame each bead stays on its starting side of the septum's current plane, its centre at
    least r + r_n - sink from it: the largest sink of a bead of radius r into a hole of the disc's mesh of
    circumradius rho is (r + r_n) - sqrt((r + r_n)^2 - rho^2); 5 % of a bead radius more for the contact's
    overlap and the skin strip's give at the rim."""
    run = half_run
    traj = run["traj"]
    rn, rb = run["case"]["skin_node_radius"], run["case"]["bead_radius"]
    disc_tags = set(run["tags"][run["disc"]].tolist())
    sep = np.all(np.isin(run["tris"], list(disc_tags)), axis=1)
    X0 = traj.positions[0]
    idx = np.vectorize(run["where"].get)(run["tris"][sep])
    a, b, c = X0[idx[:, 0]], X0[idx[:, 1]], X0[idx[:, 2]]
    la, lb, lc = (np.linalg.norm(u, axis=1) for u in (b - c, c - a, a - b))
    rho = float((la * lb * lc / (2.0 * np.linalg.norm(np.cross(b - a, c - a), axis=1))).max())
    beads = run["beads"]
    r = traj["radius"][0][beads]
    sink = (r + rn) - np.sqrt((r + rn) ** 2 - rho ** 2)
    need = r + rn - sink - 0.05 * rb
    x0, t0 = septum_plane(run, X0)
    side = np.sign((X0[beads] - x0) @ t0)
    worst = np.inf
    for k in range(traj.n_frames):
        X = traj.positions[k]
        x, t = septum_plane(run, X)
        d = side * ((X[beads] - x) @ t)
        worst = min(worst, float((d - need).min()))
        assert np.all(d > need), f"step {traj.steps[k]}: bead {traj.ids[beads][np.argmin(d - need)]} crossed"
    print(f"\nclosest bead to the septum: {worst * 1e3:+.4f} mm beyond the bound; rho {rho * 1e3:.4f} mm")


@pytest.mark.liggghts
def test_septum_pressure_force_is_p_times_its_projected_area(half_run):
    """f_bag[8] at the last step (both levels at their final values, 0 and 1) = p (v_distal - v_proximal) x the
    area the disc's nodes carry, projected on the tangent t at node K: sum over septum triangles of
    (disc nodes)/3 (A n) . t, from the dumped positions. 1e-6 relative: the thermo line prints 8 digits."""
    run = half_run
    traj = run["traj"]
    X = traj.positions[-1]
    step = int(traj.steps[-1])
    idx = np.vectorize(run["where"].get)(run["tris"])
    a, b, c = X[idx[:, 0]], X[idx[:, 1]], X[idx[:, 2]]
    area_n = 0.5 * np.cross(b - a, c - a)
    share = np.isin(run["tris"], list(run["tags"][run["disc"]])).sum(axis=1) / 3.0
    sep = run["kinds"] == "septum"
    _, t = septum_plane(run, X)
    area = float((share[sep, None] * area_n[sep]).sum(axis=0) @ t)
    dv = run["params"]["vacuum_level_distal"] - run["params"]["vacuum_level_proximal"]
    pressure = run["case"]["membrane_pressure"]
    row = thermo_at(run["dir"] / "log.liggghts", step)
    assert row["bag[8]"] == pytest.approx(pressure * dv * area, rel=1e-6)
    R = run["case"]["skin_radius"]
    print(f"\nseptum: f_bag[8] {row['bag[8]']:.6f} N = p x {area * 1e6:.4f} mm^2 ({area / (math.pi * R ** 2):.4f} "
          f"of pi R^2); cap pressure force f_bag[2] {row['bag[2]']:.4f} N, beads on the cap f_bag[1] "
          f"{row['bag[1]']:.4f} N")


def chamber_volumes(run, X):
    """(proximal, distal) volumes (m^3) enclosed by each chamber's skin triangles, its end disc and the septum
    (normal +x: out of the proximal chamber, into the distal one): sum of c . A n / 3 (divergence theorem)."""
    idx = np.vectorize(run["where"].get)(run["tris"])
    a, b, c = X[idx[:, 0]], X[idx[:, 1]], X[idx[:, 2]]
    v = np.einsum("ij,ij->i", (a + b + c) / 3.0, 0.5 * np.cross(b - a, c - a)) / 3.0
    x_s = septum_plane(run, X)[0][0]
    skin, sep = run["kinds"] == "skin", run["kinds"] == "septum"
    cx = (a[:, 0] + b[:, 0] + c[:, 0]) / 3.0
    return v[skin & (cx < x_s)].sum() + v[sep].sum(), v[skin & (cx > x_s)].sum() - v[sep].sum()


@pytest.mark.liggghts
def test_distal_chamber_compacts_the_proximal_less(half_run):
    """The distal chamber (v = 1) loses more than twice the proximal chamber's (v = 0) share of its volume; the
    two start equal (the septum at L/2; 1e-12 relative). The proximal chamber shrinks too: its skin is one sheet
    with the distal one, drawn in at the septum's rim."""
    run = half_run
    traj = run["traj"]
    vp0, vd0 = chamber_volumes(run, traj.positions[0])
    vp1, vd1 = chamber_volumes(run, traj.positions[-1])
    assert vp0 == pytest.approx(vd0, rel=1e-12)
    dp, dd = 1.0 - vp1 / vp0, 1.0 - vd1 / vd0
    assert dd > 0.05 and dd > 2.0 * dp
    print(f"\nvolume lost: proximal {dp:.4f}, distal {dd:.4f}")


@pytest.mark.parametrize("fraction, n_core, message", [
    (0.0, 9, "septum at x = 0.0 m is closer than spacing sqrt(3)/2"),
    (1.0, 9, "closer than"),
    (0.05, 41, "the proximal chamber packs"),
])
def test_septum_too_close_to_an_end_is_refused(fraction, n_core, message):
    """A septum within spacing sqrt(3)/2 of an end (the mesh's MeshError) or a chamber shorter than a bead
    diameter is a UserError naming the case file and the keys that place the septum."""
    with pytest.raises(UserError) as err:
        cases.load_case(CASE, {**OVERRIDES, "vacuum_boundary_fraction": fraction, "n_core": n_core})
    text = str(err.value)
    assert CASE in text and "vacuum_boundary_fraction/n_core/core_length" in text and message in text
