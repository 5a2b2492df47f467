"""fix vacuum/membrane against independent references (docs/membrane.md, docs/verification.md "Membrane").

References: the force law written out in numpy from the documented formulas (a bead's
penetration s = dist(x, core polyline) + r - R_m, wall kwall s, pressure p pi r^2 with the
drape weight), the bead-core contact's own equilibrium (kn delta = p pi r^2), energy
conservation of an undamped frictionless system (velocity Verlet: bounded O(dt^2) error),
the stiffening band of Wall et al. (ICRA 2015: up to ~8x) and decomposition independence.
"""
from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from postproc import analysis, read_dump
from jamrod import paths
from jamrod.case import cases
from jamrod.deck import scene as decks
from postproc.log import column, read_log

from deckkit import atoms, bead_mass, header, materials, thermo

pytestmark = pytest.mark.liggghts

RC, RB, RHO_B = 0.005, 0.004, 1500.0
RM = 0.014  # membrane radius: > RC + 2 RB = 0.013


def membrane_line(p=400.0, level="1", kwall=2000.0, extra="", radius=RM, core="core"):
    return (f"fix mem beads vacuum/membrane core {core} radius {radius} pressure {p} level {level} "
            f"kwall {kwall} {extra}\n")


def static_deck(core_pts, bead_pts, fix_line: str, pair: bool = False, box=(-0.1, 0.1, -0.1, 0.1, -0.1, 0.1)) -> str:
    """Core nodes (type 1) and beads (type 2), nothing integrated: `run 0` gives the fix's forces."""
    body = (atoms(1, core_pts) + atoms(2, bead_pts)
            + f"set type 1 diameter {2 * RC} density 1000\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n" + fix_line
            + "dump f all custom 1 dump.f id type x y z fx fy fz\n"
            + 'dump_modify f sort id format "%d %d' + " %.17g" * 6 + '"\n'
            + thermo("f_mem", "f_mem[2]", "f_mem[3]", "f_mem[4]") + "run 0\n")
    head = header(box=box, ntypes=2, sort=pair)
    return head + (materials(500.0, ntypes=2) if pair else "") + body


def reference_forces(core, beads, p, kwall, band=RB / 2, fade=RB / 8, radius=RM):
    """The documented force law in numpy: forces on beads (m,3) and on core nodes (n,3)."""
    core, beads = np.asarray(core, float), np.asarray(beads, float)
    fb, fc = np.zeros_like(beads), np.zeros_like(core)
    area = math.pi * RB**2
    for i, x in enumerate(beads):
        best = None
        for k in range(len(core) - 1):
            a, b = core[k], core[k + 1]
            t = np.clip(np.dot(x - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
            d = np.linalg.norm(x - (a + t * (b - a)))
            if best is None or d < best[0]:
                best = (d, k, t)
        d, k, t = best
        q = core[k] + t * (core[k + 1] - core[k])
        n = (x - q) / d
        s = d + RB - radius
        w = 1.0 if s >= -band else max(0.0, (s + band + fade) / fade)
        F = w * p * area + (kwall * s if s > 0 else 0.0)
        fb[i] = -F * n
        fc[k] += (1 - t) * F * n
        fc[k + 1] += t * F * n
    return fb, fc


def read_forces(run):
    traj = read_dump(run.path("dump.f"))
    f = np.stack([traj[c][-1] for c in ("fx", "fy", "fz")], axis=-1)
    return f, traj.types


def test_single_bead_gets_pressure_times_exposed_area(run_deck):
    # A bead whose outer surface is 0.5 mm inside the membrane (within the drape band H = r/2):
    # the fix's force must be p pi r^2 (independent reference: the formula), round-off only:
    # tolerance 1e-9; the reaction sits on the segment's nodes by the lever rule, and the total
    # force on the system is zero.
    p = 400.0
    core = [(0, 0, 0), (0.01, 0, 0), (0.02, 0, 0)]
    bead = [(0.0125, RM - RB - 5e-4, 0.0)]  # on segment 1 at t = 0.25
    run = run_deck(static_deck(core, bead, membrane_line(p=p)))
    f, types = read_forces(run)
    expect = p * math.pi * RB**2
    assert np.linalg.norm(f[3]) == pytest.approx(expect, rel=1e-9)
    assert f[3, 1] < 0 and abs(f[3, 0]) < 1e-12 and abs(f[3, 2]) < 1e-12  # toward the axis
    assert f[1, 1] == pytest.approx(0.75 * expect, rel=1e-9)  # lever rule: (1 - t) on node 2
    assert f[2, 1] == pytest.approx(0.25 * expect, rel=1e-9)  # t on node 3
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * expect
    t = read_log(run.log_path)[-1]
    assert column(t, "f_mem[2]").iloc[-1] == pytest.approx(expect, rel=1e-9)  # confining force
    assert column(t, "f_mem[3]").iloc[-1] == 1  # one bead on the membrane


def test_pressed_bead_settles_at_contact_equilibrium(run_deck):
    # A free bead pressed onto a held core node by the membrane: at rest the bead-core contact
    # carries the pressure force, kn delta = p pi r^2 (delta from the positions, the pair's own
    # law; independent of the fix). The bead's outer surface stays within the drape band, so
    # the full pressure acts. Damped contact (zeta ~ 0.06) settles in ~0.02 s; 0.2 s run.
    # Tolerance 1 %: the residual oscillation after 10 decay times is ~1e-4 of delta.
    p, kn = 400.0, 500.0
    core = [(-0.01, 0, 0), (0.0, 0, 0), (0.01, 0, 0)]
    bead = [(0.0, RC + RB + 2e-4, 0.0)]
    body = (atoms(1, core) + atoms(2, bead)
            + f"set type 1 diameter {2 * RC} density 1000\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n"
            + membrane_line(p=p, extra="band 0.002")
            + "fix integ beads nve/sphere\ntimestep 1e-5\n"
            + "variable gap equal y[4]\n" + thermo("v_gap", "f_mem[2]", every=100) + "run 20000\n")
    run = run_deck(header(ntypes=2) + materials(kn, gamman=0.05, ntypes=2) + body)
    t = read_log(run.log_path)[-1]
    delta = RC + RB - column(t, "v_gap").iloc[-1]
    assert kn * delta == pytest.approx(p * math.pi * RB**2, rel=1e-2)


def test_membrane_follows_a_bent_core(run_deck):
    # Core nodes on a quarter-circle arc of radius 0.05 m (a strongly bent segment); beads at
    # places where a straight tube along x and the bent tube disagree. Reference: the force
    # law in numpy on the same positions (nearest point on the bent polyline, lever rule).
    # Checks: each bead's force direction is toward the bent centreline (not the x axis),
    # beads inside the bent tube feel no wall, beads outside it do; tolerance 1e-9 relative.
    R = 0.05
    phi = np.linspace(0.0, 0.5 * math.pi, 9)
    core = np.stack([R * np.sin(phi), R * (1 - np.cos(phi)), 0 * phi], axis=1)  # starts along +x, bends to +y
    mid = core[4]
    normal = np.array([-math.sin(phi[4]), math.cos(phi[4]), 0.0])  # toward the arc's centre (0, R, 0)
    beads = np.array([
        mid + (RM - RB + 1e-3) * normal,        # 1 mm outside the bent membrane, inner side of the bend
        mid - (RM - RB + 2e-3) * normal,        # 2 mm outside, outer side
        mid + (RM - RB - 3e-3) * normal,        # inside, deeper than the drape band: no force at all
        [0.045, 0.03, 0.0],                     # far from the x axis (straight tube: outside), near the arc
    ])
    p, kwall = 300.0, 2000.0
    run = run_deck(static_deck(core, beads, membrane_line(p=p, kwall=kwall)))
    f, types = read_forces(run)
    fb_ref, fc_ref = reference_forces(core, beads, p, kwall)
    nb = len(core)
    scale = np.abs(fb_ref).max()
    assert np.allclose(f[nb:], fb_ref, rtol=0, atol=1e-9 * scale)
    assert np.allclose(f[:nb], fc_ref, rtol=0, atol=1e-9 * scale)
    # Physical reading of the reference: directions toward the arc, wall only outside it.
    assert np.dot(f[nb], normal) < 0 and np.dot(f[nb + 1], normal) > 0
    s0 = analysis.distance_to_polyline(beads[:1], core)[0] + RB - RM  # polyline chords: a bit under 1 mm
    assert 0 < s0 < 1e-3
    assert np.linalg.norm(f[nb]) == pytest.approx(kwall * s0 + p * math.pi * RB**2, rel=1e-9)
    assert np.linalg.norm(f[nb + 2]) == 0.0
    d4 = analysis.distance_to_polyline(beads[3:4], core)[0]
    assert d4 + RB < RM  # the fourth bead is inside the bent tube (a straight one would hold it at 0.03 m)


def energy_deck(level: str, processors: str = "", steps: int = 20000, box=(-0.1, 0.1, -0.1, 0.1, -0.1, 0.1),
                extra: str = "") -> str:
    """Undamped, frictionless: a free 5-node chain (bending on) with 10 beads around it in the
    membrane; pressure ramps in; fix vacuum/contact with gain 0 reports the contact energy."""
    n = 5
    core = [(0.0075 * k, 0.0, 0.0) for k in range(n)]
    rng = np.random.default_rng(3)
    beads = []
    for k in range(n * 2):
        ang = 2 * math.pi * k / 2 + 0.3 * k
        rho = RC + RB + 0.0012
        beads.append((0.0075 * (k // 2) + rng.uniform(-5e-4, 5e-4), rho * math.cos(ang), rho * math.sin(ang)))
    kbond, EI = 500.0, 2.45e-5
    body = (atoms(1, core) + atoms(2, beads)
            + f"set type 1 diameter {2 * RC} density 900\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n"
            + "neigh_modify exclude type 1 1\n"
            + "fix vac beads vacuum/contact kbase 500 gain 0 level 0\n"
            + f"fix chain core chain/kelvinvoigt kbond {kbond} cbond 0 bend {EI}\n"
            + "variable ramp equal 0.5*(1.0+time/0.02-abs(time/0.02-1.0))\n"
            + f"variable lvl equal {level}\n"
            + membrane_line(p=300.0, level="v_lvl", kwall=2000.0)
            + "fix integ all nve/sphere\ntimestep 2e-6\n"
            + "compute erot all erotate/sphere\n"
            + "dump d all custom 2000 dump.atoms id type x y z vx vy vz\n"
            + 'dump_modify d sort id format "%d %d' + " %.17g" * 6 + '"\n'
            + extra
            + thermo("ke", "c_erot", "f_chain", "f_vac", "f_mem", "f_mem[4]", "f_mem[2]", every=200)
            + f"run {steps}\n")
    return header(box=box, ntypes=2, processors=processors) + materials(500.0, ntypes=2) + body


def test_coiled_core_nearest_segment_matches_a_full_scan(run_deck):
    # A 300-node helix (radius 40 mm, pitch 60 mm: turns pass within 2 R_m of each other, so a
    # bead sees several candidate segments) and 400 beads around it: most inside the membrane,
    # some penetrating it, a few outside R_m (the fix's grid misses them and falls back to the
    # scan). The fix finds nearest segments through a grid (src/segment_grid.h); the reference
    # scans every segment in numpy. Tolerance 1e-9 relative: same formulas, round-off only.
    rng = np.random.default_rng(5)
    u = np.linspace(0.0, 5 * 2 * np.pi, 300)
    core = np.stack([0.04 * np.cos(u), 0.04 * np.sin(u), 0.06 * u / (2 * np.pi)], axis=1)
    k = rng.integers(0, len(core) - 1, size=400)
    t = rng.random(400)[:, None]
    axis_pts = core[k] + t * (core[k + 1] - core[k])
    direction = rng.normal(size=(400, 3))
    direction -= (direction * (core[k + 1] - core[k])).sum(1, keepdims=True) * (core[k + 1] - core[k]) / (
        (core[k + 1] - core[k]) ** 2).sum(1, keepdims=True)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    dist = rng.uniform(RC + RB, RM + 0.006, size=(400, 1))  # up to 6 mm beyond the membrane's centre reach
    beads = axis_pts + dist * direction
    run = run_deck(static_deck(core, beads, membrane_line(p=300.0, kwall=2000.0),
                               box=(-0.1, 0.1, -0.1, 0.1, -0.05, 0.35)))
    f, types = read_forces(run)
    assert (types == 2).sum() == len(beads) and (types == 1).sum() == len(core)
    fb_ref, fc_ref = reference_forces(core, beads, p=300.0, kwall=2000.0)
    scale = np.abs(fb_ref).max()
    assert np.abs(f[types == 2] - fb_ref).max() < 1e-9 * scale
    assert np.abs(f[types == 1] - fc_ref).max() < 1e-9 * scale


@pytest.mark.parametrize("nprocs", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_moving_core_and_beads_nearest_segment_matches_a_full_scan_every_frame(run_deck, nprocs):
    # The fix keeps, per bead, the segments that can still be nearest while the bead and the core
    # stay within a skin of where they were (docs/membrane.md "Cost"), and re-queries its grid
    # otherwise. Here a coiled core (a 120-node helix, turns within 2 R_m of each other) turns
    # about its axis by 0.12 rad (its nodes move up to 4.8 mm: dozens of the core's skins) while
    # the beads slide by 3 mm (about 20 of theirs) in another direction, both prescribed by fix
    # move; on 2 ranks beads also migrate. Every 40th step's forces are compared with the force
    # law written out with a full scan of every segment at that frame's positions (numpy).
    # Tolerance 1e-9 relative: same formulas, round-off only.
    rng = np.random.default_rng(11)
    u = np.linspace(0.0, 2 * 2 * np.pi, 120)
    core = np.stack([0.04 * np.cos(u), 0.04 * np.sin(u), 0.06 * u / (2 * np.pi)], axis=1)
    k = rng.integers(0, len(core) - 1, size=200)
    t = rng.random(200)[:, None]
    e = core[k + 1] - core[k]
    direction = rng.normal(size=(200, 3))
    direction -= (direction * e).sum(1, keepdims=True) * e / (e**2).sum(1, keepdims=True)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    beads = core[k] + t * e + rng.uniform(RC + RB, RM + 0.004, size=(200, 1)) * direction
    steps, dt = 400, 1e-5
    period = 2 * np.pi / 0.12 * steps * dt  # s: 0.12 rad over the run
    head = header(box=(-0.1, 0.1, -0.1, 0.1, -0.05, 0.2), ntypes=2, sort=False,
                  processors="processors 2 1 1" if nprocs == 2 else "")
    body = (atoms(1, core) + atoms(2, beads)
            + f"set type 1 diameter {2 * RC} density 1000\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n" + membrane_line(p=300.0, kwall=2000.0)
            + f"timestep {dt}\n"
            + f"fix turn core move rotate 0 0 0 0 0 1 {period:.17g}\n"
            + f"fix slide beads move linear 0.5 -0.25 0.5\n"  # m/s: 3 mm over the run
            + "dump f all custom 40 dump.f id type x y z fx fy fz\n"
            + 'dump_modify f sort id format "%d %d' + " %.17g" * 6 + '"\n'
            + thermo("f_mem", every=40) + f"run {steps}\n")
    run = run_deck(head + body, np=nprocs)
    traj = read_dump(run.path("dump.f"))
    types = np.asarray(traj.types)
    frames = len(traj["x"])
    assert frames == steps // 40 + 1
    moved = np.linalg.norm(np.stack([traj[c][-1] - traj[c][0] for c in ("x", "y", "z")], axis=-1), axis=1)
    assert moved[types == 1].max() > 4e-3 and moved[types == 2].min() > 2.9e-3  # the motion happened
    for frame in range(1, frames):
        pos = np.stack([traj[c][frame] for c in ("x", "y", "z")], axis=-1)
        f = np.stack([traj[c][frame] for c in ("fx", "fy", "fz")], axis=-1)
        fb_ref, fc_ref = reference_forces(pos[types == 1], pos[types == 2], p=300.0, kwall=2000.0)
        scale = np.abs(fb_ref).max()
        assert np.abs(f[types == 2] - fb_ref).max() < 1e-9 * scale, frame
        assert np.abs(f[types == 1] - fc_ref).max() < 1e-9 * scale, frame


def test_energy_accounting_closes(run_deck):
    # Undamped, frictionless, no gravity: the only external work is the pressure's, so
    # W_p(t) = delta(KE + E_rot + E_chain + E_contact + E_wall). The level ramps 0 -> 1 over
    # 0.02 s (the trapezoid-in-p work integration is exercised) and the beads hit the core and
    # the wall (contacts and wall energy). Velocity Verlet at omega dt ~ 0.005 errs by ~1e-5 of
    # the exchanged energy: tolerance 0.5 % of the largest pressure work.
    run = run_deck(energy_deck("v_ramp"))
    t = read_log(run.log_path)[-1]
    e = sum(column(t, k).to_numpy() for k in ("KinEng", "c_erot", "f_chain", "f_vac", "f_mem[4]"))
    w = column(t, "f_mem").to_numpy()
    assert w.max() > 1e-6  # the pressure did real work (J)
    assert column(t, "f_mem[4]").max() > 0  # and beads reached the wall
    err = np.abs(w - (e - e[0]))
    assert err.max() < 5e-3 * w.max(), f"energy balance off by {err.max():.3g} J of {w.max():.3g} J"


@pytest.mark.mpi
def test_one_and_two_ranks_give_the_same_trajectory(run_deck):
    # Same undamped scene on 1 and 2 ranks, split at x = 0.0115 m (box -0.0885 ... 0.1115 m): the
    # left rank owns the nodes at x = 0 and 0.0075 and their 4 beads, the right rank the other 3
    # nodes and 6 beads (checked from per-rank dumps at the first and last frame), so segments,
    # beads and reactions cross the ranks. The fix sums core positions and reactions with
    # MPI_Allreduce, so results may differ only by summation order: positions within 1e-10 m
    # after 4000 steps (a bead moves ~1e-3 m), pressure work within 1e-9 relative.
    box = (-0.0885, 0.1115, -0.1, 0.1, -0.1, 0.1)
    one = run_deck(energy_deck("v_ramp", steps=4000, box=box))
    two = run_deck(energy_deck("v_ramp", processors="processors 2 1 1", steps=4000, box=box,
                               extra="dump r all custom 4000 dump.rank.% id type\n"), np=2)
    for rank, (n_nodes, n_beads) in enumerate(((2, 4), (3, 6))):
        frames = two.path(f"dump.rank.{rank}").read_text().split("ITEM: ATOMS id type")[1:]
        assert len(frames) == 2
        for rows in frames:
            types = [int(ln.split()[1]) for ln in rows.split("ITEM:")[0].strip().splitlines()]
            assert (types.count(1), types.count(2)) == (n_nodes, n_beads), (rank, types)
    a, b = read_dump(one.path("dump.atoms")), read_dump(two.path("dump.atoms"))
    assert np.abs(a.positions - b.positions).max() < 1e-10
    wa = column(read_log(one.log_path)[-1], "f_mem").to_numpy()
    wb = column(read_log(two.log_path)[-1], "f_mem").to_numpy()
    assert np.allclose(wa, wb, rtol=1e-9, atol=1e-15)
    assert np.abs(wa).max() > 1e-7  # the pressure did work (J)


@pytest.mark.parametrize("line, message", [
    (membrane_line(p=-5.0), "keyword 'pressure' must be >= 0"),
    (membrane_line(radius=0.012), "membrane radius 0.012 m is inside the core"),
    (membrane_line(core="nosuch"), "core group 'nosuch' does not exist"),
    (membrane_line(level="1.5"), "keyword 'level' must be in [0, 1]"),
    (membrane_line(level="v_missing"), "variable 'missing' (level v_missing) does not exist"),
    ("fix mem beads vacuum/membrane core core radius 0.014 level 1 kwall 1000\n", "missing keyword 'pressure'"),
    ("fix mem beads vacuum/membrane core core pressure 10 level 1 kwall 1000\n", "missing keyword 'radius'"),
    (membrane_line(extra="region nowhere level 1"), "region 'nowhere' does not exist"),
    (membrane_line(kwall=1e9), "exceeds 0.5 x the critical step"),
])
def test_bad_input_gives_clear_errors(run_deck, line, message):
    core = [(0, 0, 0), (0.01, 0, 0)]
    deck = static_deck(core, [(0.005, 0.0095, 0)], line).replace("run 0\n", "fix i beads nve/sphere\ntimestep 1e-4\nrun 1\n")
    run = run_deck(deck, expect_ok=False)
    assert run.returncode != 0
    assert message in run.error, run.error


def test_both_models_compose_in_a_rendered_scene(tmp_path):
    # vacuum_model = "both": the scene has both fixes and the contact law stays no_history
    # (fix vacuum/contact's requirement); "history" with the contact model is refused.
    p = cases.load_case("3d_membrane_jammed", {"vacuum_model": "both", "contact_tangential": "no_history"})
    text = decks.render_case(p)
    assert "vacuum/contact kbase" in text and "vacuum/membrane core core" in text
    assert "tangential no_history" in text
    from postproc.errors import UserError

    with pytest.raises(UserError, match="contact_tangential"):
        cases.load_case("3d_membrane_jammed", {"vacuum_model": "both"})
    with pytest.raises(UserError, match="inside the core"):
        cases.load_case("3d_membrane_jammed", {"membrane_radius": 0.012})


def _probe(args):
    name, level, twin, out = args
    from jamrod.run import runner

    p = cases.load_case(name, {"vacuum_level": level})
    if twin:
        p = cases.load_case(name, {"vacuum_level": level,
                                   "tip_force": [a + b for a, b in zip(p["tip_force"], p["tip_force_delta"])]})
    info = runner.run_case(p, run_dir=out, quiet=True, plot=False)
    return info["status"]


def test_calibration_membrane_stiffening_in_the_experimental_band(tmp_path):
    # Calibration check, not a prediction: p_max = 800 Pa was chosen so that this ratio lands in
    # the experiments' band. The real probe scene (cases/3d_membrane_unjammed.toml, 10 s simulated, 400000 steps each)
    # at v = 0, 0.5, 1, each with its F + dF twin: k_eff must rise monotonically with v and
    # k_eff(1)/k_eff(0) at the documented p_max = 800 Pa must lie in the experimental band 4-8x
    # (Wall et al. 2015: up to ~8x; hybrid jamming 5.5x). The band is the tolerance: the measured
    # 5.09x moves with the packing and the loading path (docs/membrane.md, "Measured"), so a
    # tighter bound would test one packing's details, not the model.
    # Every bead stays inside the membrane in every frame: distance to the core polyline
    # <= R_m - r_b + 0.1 mm (the wall's overlap under the beads' load is ~1e-5 m).
    jobs = [("3d_membrane_unjammed", v, twin, str(tmp_path / f"v{v}{'_dF' if twin else ''}"))
            for v in (0.0, 0.5, 1.0) for twin in (False, True)]
    with ProcessPoolExecutor(max_workers=2) as pool:
        status = list(pool.map(_probe, jobs))
    assert status == ["ok"] * len(jobs)
    k = [analysis.effective_stiffness(tmp_path / f"v{v}", tmp_path / f"v{v}_dF") for v in (0.0, 0.5, 1.0)]
    assert k[0] < k[1] < k[2]
    ratio = k[2] / k[0]
    assert 4.0 <= ratio <= 8.0
    p = cases.load_case("3d_membrane_unjammed")
    for v in (0.0, 1.0):
        traj = read_dump(analysis.find_dump(tmp_path / f"v{v}"))
        core, beads = traj.select(type=1).positions, traj.select(type=2).positions
        worst = max(analysis.distance_to_polyline(beads[f], core[f]).max() for f in range(traj.n_frames))
        assert worst <= p["membrane_radius"] - p["bead_radius"] + 1e-4


@pytest.fixture(scope="module")
def half_jammed_run(tmp_path_factory):
    """One DEM run of 3d_membrane_half_jammed (~20 s), shared by the statics and the Newton check."""
    from jamrod.run import runner

    p = cases.load_case("3d_membrane_half_jammed")
    run_dir = tmp_path_factory.mktemp("membrane_half") / "half"
    info = runner.run_case(p, run_dir=run_dir, quiet=True, plot=False)
    return p, run_dir, info


def test_half_jammed_soft_half_carries_the_bare_moment(half_jammed_run):
    # 3d_membrane_half_jammed (chambers, proximal v = 0, distal v = 1). Statics: the unpressed
    # proximal beads float (no gravity, no pressure), so nothing but the core crosses a cut
    # through the soft half and its moment there must be the tip load's, EI kappa = F (L - s):
    # a rotational anchor (nodes integrated without their contact torques) broke exactly this.
    # Tolerance 1 % (measured: 0.09 %): the discrete curvature 2 tan(phi/2)/l against the moment,
    # the sag's shortening of the lever arm (the tip moves 2 mm inward at most) and settling residue.
    # The jammed half carries the rest of the moment in its sleeve: its mean curvature must be
    # under a third of the soft half's (measured 0.25 against 2.29 1/m; the curvature figure).
    p, run_dir, info = half_jammed_run
    assert info["status"] == "ok"
    s_nodes, kappa = analysis.final_curvature(run_dir)
    boundary = p["vacuum_boundary_x"]
    soft = s_nodes < boundary - p["rest_length"]  # the node next to the septum feels its disc
    bare = abs(p["tip_force"][1]) * (p["core_length"] - s_nodes) / p["bend_EI"]
    assert kappa[soft] == pytest.approx(bare[soft], rel=0.01)
    assert kappa[s_nodes >= boundary].mean() < kappa[soft].mean() / 3.0


def test_newton_predicts_the_half_jammed_tip_out_of_sample(half_jammed_run, tmp_path):
    # Out-of-sample check: the law was fitted to uniform levels only; here `jamrod newton` applies
    # it per half (v = 0 proximal, v = 1 distal) and is compared with a fresh DEM run of the
    # half-jammed scene (mean tip y over the last 20 %, the k_eff window). References that bound
    # the answer: the bare core everywhere (Newton with the law's factor 1 on both halves, which
    # matches the unjammed DEM to 0.01 %) and a rigid distal half (factor 1e4: its tip is within 2e-5 of
    # factor 1e5's; at 1e6 the ill-conditioned solve stalls in its load steps). The prediction must
    # beat both: closer to the DEM than the rigid-distal limit (measured 2.9 % away) and the bare
    # core (14 %). Tolerance 2.5 % on the tip: what separates the law from the rigid limit, and
    # 2.5 x the DEM tip's own spread over the window (std 1 %); measured 1.4 %. The soft half
    # carries most of the deflection (rigid distal: 97 % of it), so this checks the split of the
    # rod more than the jammed factor: the distal half's own share (tip minus the rigid-distal
    # tip) is 0.52 mm in the DEM and 0.26 mm from the law, which overrates the jammed half here.
    import json

    from jamrod.cli import main
    from postproc.newton import StiffnessLaw, solve
    from postproc.newton.case import problem_from_case

    p, run_dir, info = half_jammed_run
    assert info["status"] == "ok"
    dem = json.loads((run_dir / "summary.json").read_text())["tip_y_mean_last"]
    assert main(["newton", "3d_membrane_half_jammed", "-o", str(tmp_path)]) == 0
    newton = json.loads((tmp_path / "newton.json").read_text())["tip_y"]
    law = StiffnessLaw.load(paths.MEMBRANE_LAW)

    def tip_with_gain(gain):
        prob = problem_from_case(p, law=StiffnessLaw(gain=gain, exponent=law.exponent, axial_gain=0.0))
        return float((solve(prob.rod, **prob.kwargs).positions + prob.offset)[-1, 1])

    rigid, bare = tip_with_gain(1e4), tip_with_gain(0.0)
    assert abs(newton - dem) < abs(rigid - dem) and abs(newton - dem) < abs(bare - dem)
    assert newton == pytest.approx(dem, rel=0.025)


def test_calibration_newton_membrane_law_reproduces_its_fit_points(tmp_path):
    # Calibration check, not a prediction: `jamrod newton` on a membrane case takes
    # results/membrane_law.json (fitted by studies/membrane_study.py to the membrane sweep's tip
    # deflections, these scenes among them) and reproduces the jammed scene in milliseconds.
    # Reference: the DEM tip of the same scene recorded with the law (results/membrane_results.json);
    # tolerance: the fit's own largest relative error over the sweep.
    import json

    from jamrod.cli import main

    law = json.loads((paths.MEMBRANE_LAW).read_text())
    results = json.loads((paths.REPO_ROOT / "results" / "membrane_results.json").read_text())
    assert main(["newton", "3d_membrane_jammed", "-o", str(tmp_path)]) == 0
    out = json.loads((tmp_path / "newton.json").read_text())
    assert out["model"]["law"] == law["law"]
    assert out["wall_time_s"] < 1.0
    dem = results["newton"]["dem_tip_y_mean_last"]
    assert out["tip_y"] == pytest.approx(dem, rel=law["max_relative_error"])
    # the unjammed case follows the bare core (the law's factor is 1 at v = 0)
    assert main(["newton", "3d_membrane_unjammed", "-o", str(tmp_path / "u")]) == 0
    u = json.loads((tmp_path / "u" / "newton.json").read_text())
    assert u["tip_y"] == pytest.approx(results["sweep"][0]["tip_y_mean_last"], rel=0.05)


def test_septum_holds_a_bead_in_its_chamber_with_the_reaction_on_the_core(run_deck):
    # Core nodes (0, 0.01, 0.02) on the x axis, held (not integrated); a septum at arc 0.01 m.
    # Bead 1 (chamber 0, off the axis by 7 mm, no pressure: p = 0) flies toward the septum at
    # 0.1 m/s: the axial wall must stop it at its surface (overlap ~ v / omega = 4.5e-5 m, bound
    # 1e-4 m) and send it back; bead 2 straddles the septum at set-up: its walls sit at its own
    # surface, so it feels nothing and stays put. Every step: total force on beads + core zero
    # and total torque zero (the couple of the push at the septum's rim is on the core), and in
    # contact the nodes carry the lever-rule reaction plus that couple (-g on a, +g on b, g = 0.7 F y).
    core = [(0, 0, 0), (0.01, 0, 0), (0.02, 0, 0)]
    beads = [(0.005, 0.007, 0.0), (0.01, -0.007, 0.0)]
    body = (atoms(1, core) + atoms(2, beads)
            + f"set type 1 diameter {2 * RC} density 1000\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n"
            + membrane_line(p=0.0, extra="septum 0.01")
            + "group b1 id 4\nvelocity b1 set 0.1 0 0\n"
            + "fix integ beads nve/sphere\ntimestep 1e-5\n"
            + "dump f all custom 20 dump.f id type x y z vx vy vz fx fy fz\n"
            + 'dump_modify f sort id format "%d %d' + " %.17g" * 9 + '"\n'
            + thermo("f_mem[8]", every=20) + "run 2000\n")
    run = run_deck(header(ntypes=2, sort=False) + body)
    traj = read_dump(run.path("dump.f"))
    x = traj.positions
    f = np.stack([traj[c] for c in ("fx", "fy", "fz")], axis=-1)
    vx = traj["vx"]
    assert (x[:, 3, 0] + RB).max() <= 0.01 + 1e-4  # held in its chamber
    assert (x[:, 3, 0] + RB).max() > 0.01  # it reached the septum
    assert vx[-1, 3] < -0.09  # bounced (undamped wall: elastic)
    assert np.abs(x[:, 4] - x[0, 4]).max() == 0.0  # the straddling bead feels nothing
    fb = np.linalg.norm(f[:, 3], axis=1)
    hit = int(np.argmax(fb))
    assert fb[hit] > 0.01  # N: kwall x overlap
    scale = fb[hit]
    assert np.abs(f.sum(axis=1)).max() < 1e-12 * scale  # zero total force
    torque = np.cross(x, f).sum(axis=1)
    assert np.abs(torque).max() < 1e-12 * scale * 0.02  # zero total torque
    F, t = f[hit, 3, 0], x[hit, 3, 0] / 0.01
    assert F < 0 and abs(f[hit, 3, 1]) < 1e-12 * scale  # along -u, toward the base
    assert f[hit, 0] == pytest.approx([-(1 - t) * F, -0.7 * F, 0.0], abs=1e-9 * scale)
    assert f[hit, 1] == pytest.approx([-t * F, 0.7 * F, 0.0], abs=1e-9 * scale)
    assert np.abs(f[hit, 2]).max() == 0.0
    assert column(read_log(run.log_path)[-1], "f_mem[8]").max() == pytest.approx(scale, rel=0.2)
