"""fix core/contact: beads against the core's smooth surface (docs/core_contact.md).

References, independent of the fix's code: the nearest point of the union of capsules from a
numpy scan of every segment; the static equilibria of a pressed bead (kn delta = F, the Hertz
force of a sphere with the documented effective radius); Coulomb's cap mu N in steady sliding;
the sliding-to-rolling transition of a sphere on a straight generator of the core (angular
momentum about the contact line); Newton's third law and the moment balance of every step;
energy conservation without damping, monotone decay and the dissipation account with it; the
same run on 1 and 2 ranks.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc import read_dump
from postproc.log import column, read_log

from deckkit import atoms, bead_mass, header, thermo

pytestmark = pytest.mark.liggghts

RC, RB = 0.005, 0.004          # core surface radius, bead radius (m)
RHO_C, RHO_B = 900.0, 1500.0   # kg/m^3
DX = 0.0075                    # core node spacing (m): node spheres of radius RC leave 0.82 mm grooves
M_B = bead_mass(RB, RHO_B)
COLS = "id type x y z vx vy vz fx fy fz tqx tqy tqz omegax omegay omegaz"


def pair_props(ntypes=2, **values) -> str:
    """fix property/global peratomtypepair lines, the same value for every type pair."""
    out = ""
    for name, value in values.items():
        vals = " ".join([f"{value:.17g}"] * (ntypes * ntypes))
        out += f"fix m_{name} all property/global {name} peratomtypepair {ntypes} {vals}\n"
    return out


def hooke_props(kn=1000.0, kt=800.0, gn=0.0, gt=0.0, mu=0.0) -> str:
    return pair_props(kn=kn, kt=kt, gamman_abs=gn, gammat_abs=gt, coefficientFriction=mu)


# Hertz materials: type 1 the elastomer core, type 2 the plastic bead.
Y_CORE, NU_CORE, Y_BEAD, NU_BEAD = 5e6, 0.45, 2.5e9, 0.35


def hertz_props(e=0.1, mu=0.0) -> str:
    return (f"fix m_Y all property/global youngsModulus peratomtype {Y_CORE} {Y_BEAD}\n"
            f"fix m_nu all property/global poissonsRatio peratomtype {NU_CORE} {NU_BEAD}\n"
            + pair_props(coefficientRestitution=e, coefficientFriction=mu))


def contact_line(law="hooke/stiffness", tangential="history", core="core", radius=RC, extra="") -> str:
    return f"fix cc beads core/contact core {core} radius {radius} law {law} tangential {tangential} {extra}\n"


def body(core, beads, props: str, fix: str, procs="", box=0.1) -> str:
    """Core nodes type 1, beads type 2, no pair style (only the fix acts between them)."""
    return (header(box=(-box, box) * 3, ntypes=2, sort=False, processors=procs) + props
            + atoms(1, core) + atoms(2, beads)
            + f"set type 1 diameter {2 * RC} density {RHO_C}\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n" + fix)


def dump_lines(every: int, name="dump.a") -> str:
    return (f"dump d all custom {every} {name} {COLS}\n"
            'dump_modify d sort id format "%d %d' + " %.17g" * 15 + '"\n')


def frames(run, name="dump.a"):
    traj = read_dump(run.path(name))
    get = lambda *c: np.stack([traj[k] for k in c], axis=-1)  # noqa: E731
    return traj, traj.positions, get("vx", "vy", "vz"), get("fx", "fy", "fz"), get("tqx", "tqy", "tqz"), \
        get("omegax", "omegay", "omegaz")


def straight_core(n=6):
    return [(DX * k, 0.0, 0.0) for k in range(n)]


def hertz_overlap(F):
    """delta of a bead pressed with F on the core: F = 4/3 Y* sqrt(R_e) delta^1.5,
    R_e = sqrt(R' R''), 1/R' = 1/r + 1/R_C, R'' = r (sphere on a cylinder)."""
    Ystar = 1.0 / ((1 - NU_CORE**2) / Y_CORE + (1 - NU_BEAD**2) / Y_BEAD)
    Re = math.sqrt(RB * RC / (RB + RC) * RB)
    return (3.0 * F / (4.0 * Ystar * math.sqrt(Re))) ** (2.0 / 3.0)


# ----------------------------------------------------------------------------- geometry

@pytest.mark.parametrize("law", ["hooke/stiffness", "hertz"])
def test_pressed_bead_rests_at_the_same_overlap_on_a_node_a_quarter_and_mid_segment(run_deck, law):
    # Three beads pressed with F = 0.5 N onto a straight held core: over a node, a quarter and
    # half a segment along. Node spheres would give grooves of 0.82 mm at mid-segment; the
    # capsule surface gives one overlap. Reference: the static equilibrium F = kn delta (hooke)
    # or the Hertz force with the documented effective radius (hertz), from the formula, not the fix.
    # Tolerance 1e-6 relative: the damped normal oscillation has decayed by e^-20 after the run.
    F = 0.5
    hooke = law == "hooke/stiffness"
    expect = F / 1000.0 if hooke else hertz_overlap(F)
    xs = [DX * 1, DX * 2.25, DX * 3.5]
    beads = [(x, RC + RB - 0.9 * expect, 0.0) for x in xs]
    props = hooke_props(kn=1000.0, gn=0.8) if hooke else hertz_props(e=0.1)
    deck = (body(straight_core(), beads, props, contact_line(law=law))
            + f"fix push beads addforce 0 {-F} 0\nfix integ beads nve/sphere\ntimestep 1e-5\n"
            + dump_lines(3000) + thermo("f_cc", "f_cc[1]", "f_cc[2]", "f_cc[4]", every=3000) + "run 3000\n")
    run = run_deck(deck)
    traj, x, *_ = frames(run)
    b = x[-1, 6:]
    delta = RC + RB - np.hypot(b[:, 1], b[:, 2])
    assert delta == pytest.approx([expect] * 3, rel=1e-6)
    assert np.abs(b[:, 0] - xs).max() < 1e-12  # no axial force on a straight frictionless core
    t = read_log(run.log_path)[-1]
    assert column(t, "f_cc[1]").iloc[-1] == 3
    assert column(t, "f_cc[4]").iloc[-1] == pytest.approx(3 * F, rel=1e-6)  # normal forces carry the load
    assert column(t, "f_cc[2]").iloc[-1] == pytest.approx(expect / RB, rel=1e-6)
    e_el = 0.5 * F * expect if hooke else 0.4 * F * expect  # 1/2 kn d^2, 2/5 F d (Hertz)
    assert column(t, "f_cc").iloc[-1] == pytest.approx(3 * e_el, rel=1e-5)


def nearest_on_polyline(p, core):
    """numpy scan of every segment: (distance, segment, parameter)."""
    best = (np.inf, 0, 0.0)
    for k in range(len(core) - 1):
        a, b = core[k], core[k + 1]
        t = float(np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0))
        d = float(np.linalg.norm(p - (a + t * (b - a))))
        if d < best[0]:
            best = (d, k, t)
    return best


def test_bent_core_contact_point_is_the_nearest_surface_point(run_deck):
    # Core nodes on a quarter circle (radius 0.04 m, 7 nodes: 15 degree joints); beads within
    # 0.8 mm overlap of the surface (24 beads), many near joints on both sides of the bend. Frictionless
    # undamped hooke, `run 0`: each bead's force must be kn delta along x - q with q its nearest
    # point of the polyline (numpy scan), and the nodes carry -F by the lever rule.
    # Tolerance 1e-9 relative: same formulas, round-off only. The nearest point is also checked
    # against 20,000 sampled points of the polyline (the union of capsules' nearest point).
    R, kn = 0.04, 1000.0
    phi = np.linspace(0.0, 0.5 * math.pi, 7)
    core = np.stack([R * np.sin(phi), R * (1 - np.cos(phi)), 0 * phi], axis=1)
    rng = np.random.default_rng(12)
    beads = []
    while len(beads) < 24:
        k = rng.integers(0, len(core) - 1)
        t = rng.choice([rng.random(), rng.uniform(0.9, 1.0), rng.uniform(0.0, 0.1)])
        q = core[k] + t * (core[k + 1] - core[k])
        u = rng.normal(size=3)
        e = core[k + 1] - core[k]
        u -= np.dot(u, e) / np.dot(e, e) * e
        p = q + (RC + RB - rng.uniform(1e-4, 8e-4)) * u / np.linalg.norm(u)
        if all(np.linalg.norm(p - b) > 2 * RB for b in beads):  # no bead-bead overlaps (no pair style anyway)
            beads.append(p)
    beads = np.array(beads)
    run = run_deck(body(core, beads, hooke_props(kn=kn), contact_line(tangential="no_history"))
                   + dump_lines(1) + thermo("f_cc[1]") + "run 0\n")
    traj, x, v, f, tq, w = frames(run)
    f = f[-1]
    nb = len(core)
    fb_ref, fc_ref = np.zeros_like(beads), np.zeros_like(core)
    s = np.linspace(0.0, 1.0, 20001)
    dense = np.concatenate([core[k] + s[:, None] * (core[k + 1] - core[k]) for k in range(nb - 1)])
    for i, p in enumerate(beads):
        d, k, t = nearest_on_polyline(p, core)
        assert np.linalg.norm(dense - p, axis=1).min() == pytest.approx(d, abs=1e-7)
        q = core[k] + t * (core[k + 1] - core[k])
        F = kn * (RC + RB - d) * (p - q) / d
        fb_ref[i] = F
        fc_ref[k] -= (1 - t) * F
        fc_ref[k + 1] -= t * F
    scale = np.abs(fb_ref).max()
    assert np.abs(f[nb:] - fb_ref).max() < 1e-9 * scale
    assert np.abs(f[:nb] - fc_ref).max() < 1e-9 * scale
    assert column(read_log(run.log_path)[-1], "f_cc[1]").iloc[-1] == len(beads)


def test_contact_point_follows_a_moving_core(run_deck):
    # The bent core swept sideways at 10 m/s (fix move) through 30 fixed beads: over 300 steps it
    # moves 30 mm, 13 times the fix's re-binning margin of its segment grid (a quarter of
    # R_C + r = 2.25 mm), so frames between and after re-binnings are checked (a grid never
    # re-binned misses contacts here). Reference: at
    # every dumped step the numpy nearest point on the current node positions gives
    # kn delta n on each bead (frictionless, undamped). Tolerance 1e-9 relative: round-off.
    R, kn = 0.04, 1000.0
    phi = np.linspace(0.0, 0.5 * math.pi, 7)
    core = np.stack([R * np.sin(phi), R * (1 - np.cos(phi)), 0 * phi], axis=1)
    rng = np.random.default_rng(3)
    beads = []
    while len(beads) < 30:  # ~1/5 of them touch at a time
        k = rng.integers(0, len(core) - 1)
        q = core[k] + rng.random() * (core[k + 1] - core[k]) + [0.0, 0.0, rng.uniform(0.0, 0.03)]
        u = rng.normal(size=3)
        p = q + rng.uniform(RC + RB - 1e-3, RC + RB + 3e-3) * u / np.linalg.norm(u)
        if all(np.linalg.norm(p - b) > 2 * RB for b in beads):
            beads.append(p)
    beads = np.array(beads)
    deck = (body(core, beads, hooke_props(kn=kn), contact_line(tangential="no_history"))
            + "fix mv core move linear 0 0 10.0\ntimestep 1e-5\n" + dump_lines(25) + "run 300\n")
    traj, x, v, f, tq, w = frames(run_deck(deck))
    nb = len(core)
    touched = 0
    for fr in range(len(x)):
        c = x[fr, :nb]
        ref = np.zeros_like(beads)
        for i, p in enumerate(x[fr, nb:]):
            d, k, t = nearest_on_polyline(p, c)
            if d < RC + RB:
                q = c[k] + t * (c[k + 1] - c[k])
                ref[i] = kn * (RC + RB - d) * (p - q) / d
                touched += 1
        assert np.abs(f[fr, nb:] - ref).max() < 1e-9 * kn * 1e-3
    assert touched > 3 * len(x)  # several contacts per frame on average


@pytest.mark.parametrize("tangential", ["history", "no_history"])
def test_every_step_balances_force_and_moment(run_deck, tangential):
    # Beads moving (and spun up by friction) against a bent core turned rigidly by fix move (its
    # nodes move and spin; the fix's reactions do not move it), with friction and damping: the fix alone acts, so at
    # every step the forces must sum to zero and the moments about the origin, sum x x f + tau,
    # to zero (Newton's third law and angular momentum balance of the contact, the couple on
    # the core included). Tolerance 1e-12 of the largest force (x lever 0.05 m for moments).
    phi = np.linspace(0.0, 0.5 * math.pi, 7)
    core = np.stack([0.04 * np.sin(phi), 0.04 * (1 - np.cos(phi)), 0 * phi], axis=1)
    rng = np.random.default_rng(4)
    beads = []
    for k in range(6):
        e = core[k + 1] - core[k]
        u = np.cross(e, rng.normal(size=3))
        beads.append(core[k] + 0.5 * e + (RC + RB - 3e-4) * u / np.linalg.norm(u))
    lines = ""
    for i in range(len(core) + 1, len(core) + len(beads) + 1):
        vv = rng.normal(scale=0.05, size=3)
        lines += f"group a{i} id {i}\nvelocity a{i} set {vv[0]:.17g} {vv[1]:.17g} {vv[2]:.17g}\n"
    # the core turns rigidly about an oblique axis: its nodes move and spin (fix move sets omega)
    lines += "fix mv core move rotate 0.02 0.01 0 1 1 0.5 0.05\n"
    deck = (body(core, beads, hooke_props(kn=1000.0, kt=800.0, gn=0.3, gt=0.2, mu=0.4),
                 contact_line(tangential=tangential))
            + lines + "fix integ beads nve/sphere\ntimestep 1e-5\n" + dump_lines(1) + "run 50\n")
    run = run_deck(deck)
    traj, x, v, f, tq, w = frames(run)
    scale = np.abs(f).max()
    assert np.abs(tq[:, len(core):]).max() > 1e-3 * scale * RB  # friction acts: torques are not trivial
    assert np.abs(tq[:, :len(core)]).max() > 1e-3 * scale * RC  # and the core takes its couple
    assert np.abs(f.sum(axis=1)).max() < 1e-12 * scale
    moment = (np.cross(x, f) + tq).sum(axis=1)
    assert np.abs(moment).max() < 1e-12 * scale * 0.05


# ----------------------------------------------------------------------------- friction

@pytest.mark.parametrize("tangential", ["history", "no_history"])
def test_sliding_bead_saturates_at_mu_n(run_deck, tangential):
    # A bead pressed with 0.5 N and pulled along the straight held core with 0.4 N > mu N = 0.15 N,
    # translation only (fix nve: no spin, so it must slide). It crosses several joints. In every
    # frame after the start the tangential force must be exactly mu times the full normal force
    # (both read from the bead's total force minus the applied one): tolerance 1e-9 relative.
    # Viscous friction saturates once gammat v > mu N: gammat = 5 N s/m makes that 0.03 m/s.
    F, P, mu = 0.5, 0.4, 0.3
    delta0 = F / 1000.0
    gt = 0.05 if tangential == "history" else 5.0
    deck = (body(straight_core(10), [(0.01, RC + RB - delta0, 0.0)],
                 hooke_props(kn=1000.0, kt=800.0, gn=0.8, gt=gt, mu=mu), contact_line(tangential=tangential))
            + f"fix push beads addforce {P} {-F} 0\nfix integ beads nve\ntimestep 1e-5\n"
            + dump_lines(30) + "run 900\n")
    run = run_deck(deck)
    traj, x, v, f, *_ = frames(run)
    bead = len(straight_core(10))
    late = slice(2, None)
    ft = f[late, bead, 0] - P
    fn = f[late, bead, 1] + F
    assert np.all(fn > 0.4)
    assert ft == pytest.approx(-mu * fn, rel=1e-9)
    assert x[-1, bead, 0] - x[0, bead, 0] > 3 * DX  # it slid over joints


def test_static_friction_holds_with_history_and_creeps_without(run_deck):
    # Pulled with 0.05 N < mu N = 0.15 N (the step response's overshoot 2 P stays below the cap):
    # with the tangential spring the bead stops at the spring's stretch P / kt (static friction;
    # tolerance 1e-3 relative after the damped transient, decayed by e^-30); viscous friction
    # cannot hold it: it creeps at P / gammat (tolerance 1e-3: steady state after 50 m / gammat).
    F, P, kt, gt = 0.5, 0.05, 800.0, 0.5
    runs = {}
    for tangential in ("history", "no_history"):
        deck = (body(straight_core(10), [(0.01, RC + RB - F / 1000.0, 0.0)],
                     hooke_props(kn=1000.0, kt=kt, gn=0.8, gt=gt, mu=0.3), contact_line(tangential=tangential))
                + f"fix push beads addforce {P} {-F} 0\nfix integ beads nve\ntimestep 1e-5\n"
                + dump_lines(200) + "run 4000\n")
        runs[tangential] = frames(run_deck(deck))
    bead = 10
    _, x, v, *_ = runs["history"]
    assert x[-1, bead, 0] - x[0, bead, 0] == pytest.approx(P / kt, rel=1e-3)
    assert abs(v[-1, bead, 0]) < 1e-6
    _, x, v, *_ = runs["no_history"]
    assert v[-1, bead, 0] == pytest.approx(P / gt, rel=1e-3)


def test_bead_launched_sliding_ends_rolling(run_deck):
    # A bead pressed with 0.5 N on a straight held core, launched along the axis at v0 = 0.2 m/s
    # without spin. Along the axis the core's surface is a straight generator line: for this
    # motion it is a flat, the core's curvature lies across the motion and does not enter.
    # Friction slows the centre and spins the bead until the contact point stops slipping;
    # angular momentum about the contact line, m v c + I w, is conserved through the transition
    # (friction acts on that line, the normal force through it), so at rolling (v = w c)
    # v_f = v0 / (1 + I / (m c^2)), c = r - delta/2 the lever arm, I = 2/5 m r^2 (c = r: the
    # 5/7 rule; here c = 0.94 r gives 0.687 instead of 0.714). Tolerance 0.5 %: the tangential spring's damped oscillation after the transition
    # (decayed by e^-9 at the end) and the normal force's own small transient.
    F, v0, kn = 0.5, 0.2, 1000.0
    delta = F / kn
    deck = (body(straight_core(12), [(0.005, RC + RB - delta, 0.0)],
                 hooke_props(kn=kn, kt=800.0, gn=0.8, gt=0.05, mu=0.3), contact_line())
            + f"velocity beads set {v0} 0 0\n"
            + f"fix push beads addforce 0 {-F} 0\nfix integ beads nve/sphere\ntimestep 1e-5\n"
            + dump_lines(500) + "run 5000\n")
    traj, x, v, f, tq, w = frames(run_deck(deck))
    b = 12
    c = RB - 0.5 * delta
    vf = v0 / (1.0 + 0.4 * RB**2 / c**2)
    assert v[-1, b, 0] == pytest.approx(vf, rel=5e-3)
    assert -w[-1, b, 2] * c == pytest.approx(v[-1, b, 0], rel=1e-3)  # rolling: the contact point is at rest
    assert abs(vf - 5 / 7 * v0) > 0.03 * vf  # the lever arm c, not r, sets it here


# ----------------------------------------------------------------------------- energy

def energy_deck(gn, gt, mu, tangential="history", steps=20000, procs="", law="hooke/stiffness",
                every=100) -> str:
    """A free 6-node core (chain/kelvinvoigt with bending, sections yes) hit by 6 beads thrown at
    it from different sides. The pair style is defined (its materials and exclusions as in a
    scene) but sees no pair: the node spheres are excluded from bead contacts (type 1 2), the
    chain carries node-node (1 1), and bead-bead (2 2) is excluded so that every stored energy
    is in the sum (LIGGGHTS' granular pair reports none)."""
    core = [(DX * k - 0.02, 0.0, 0.0) for k in range(6)]
    rng = np.random.default_rng(21)
    beads, vel = [], []
    for k in range(6):
        ang = 2 * math.pi * k / 6
        u = np.array([0.0, math.cos(ang), math.sin(ang)])
        beads.append(np.array(core[k]) + (RC + RB + 1e-3) * u + [rng.uniform(-1e-3, 1e-3), 0, 0])
        vel.append(-0.3 * u + rng.normal(scale=0.05, size=3))
    props = (hooke_props(kn=1000.0, kt=800.0, gn=gn, gt=gt, mu=mu) if law == "hooke/stiffness"
             else hertz_props(e=1.0 if gn == 0 else 0.5, mu=mu) + pair_props(kn=1000.0, kt=800.0,
                                                                              gamman_abs=0.0, gammat_abs=0.0))
    deck = (header(box=(-0.1, 0.1) * 3, ntypes=2, sort=True, processors=procs) + props
            + "pair_style gran model hooke/stiffness tangential no_history absolute_damping on\npair_coeff * *\n"
            + "neigh_modify exclude type 1 1 exclude type 1 2 exclude type 2 2\n"
            + atoms(1, core) + atoms(2, beads)
            + f"set type 1 diameter {2 * RC} density {RHO_C}\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n")
    for i, vv in enumerate(vel):
        deck += f"group b{i} id {len(core) + i + 1}\nvelocity b{i} set {vv[0]:.17g} {vv[1]:.17g} {vv[2]:.17g}\n"
    deck += (contact_line(law=law, tangential=tangential)
             + "fix chain core chain/kelvinvoigt kbond 2000 cbond 0 bend 2e-4 sections yes\n"
             + "fix ib beads nve/sphere\nfix ic core nve\ntimestep 5e-6\n"
             + "compute erot beads erotate/sphere\ncompute kec all ke\n"
             + dump_lines(every * 10)
             + thermo("c_kec", "c_erot", "f_chain", "f_cc", "f_cc[1]", "f_cc[3]", every=every) + f"run {steps}\n")
    return deck


def total_energy(run):
    t = read_log(run.log_path)[-1]
    e = sum(column(t, k).to_numpy() for k in ("c_kec", "c_erot", "f_chain", "f_cc"))
    return t, e


@pytest.mark.parametrize("law", ["hooke/stiffness", "hertz"])
def test_undamped_frictionless_energy_is_conserved(run_deck, law):
    # No damping, no friction: the contact force derives from U(delta), delta a function of the
    # distance to the polyline (its gradient gives the lever-rule reactions exactly), so the
    # total energy (kinetic, bead spin, chain, contact) is conserved up to velocity Verlet's
    # bounded O(dt^2) error. Tolerance: 5e-5 of the initial energy for the excursion (measured
    # 6e-6 with hooke), 1e-5 for the drift between the first and last tenth (means).
    run = run_deck(energy_deck(0.0, 0.0, 0.0, law=law))
    t, e = total_energy(run)
    assert column(t, "f_cc[1]").max() >= 3  # the beads did hit the core
    e0 = e[0]
    assert np.abs(e - e0).max() < 5e-5 * e0
    n = len(e) // 10
    assert abs(e[-n:].mean() - e[:n].mean()) < 1e-5 * e0


@pytest.mark.parametrize("tangential", ["history", "no_history"])
def test_damped_frictional_energy_never_increases_and_is_accounted(run_deck, tangential):
    # Damping and friction (sliding and sticking; torques bend the core through its sections):
    # the total energy never rises above its running minimum by more than the integration error
    # (1e-5 of the initial energy, measured 1.4e-6; the undamped run's excursion is 6e-6), it
    # does fall (the run dissipates about half), and the energy plus the fix's dissipated energy
    # (vector [3]) stays at its initial value within 1 % of the initial energy (measured 0.2 %:
    # the estimate is first order in dt per step, worst at each contact's start and end).
    run = run_deck(energy_deck(0.3, 0.1, 0.5, tangential=tangential))
    t, e = total_energy(run)
    running_min = np.minimum.accumulate(e)
    assert (e - running_min).max() < 1e-5 * e[0]
    assert e[-1] < 0.9 * e[0]
    d = column(t, "f_cc[3]").to_numpy()
    assert np.abs(e + d - e[0]).max() < 0.01 * e[0]


# ----------------------------------------------------------------------------- MPI

MPI_F, MPI_P = 0.5, 0.06
MPI_PROPS = hooke_props(kn=1000.0, kt=800.0, gn=0.8, gt=0.05, mu=0.02)


def mpi_fixes(extra: str = "") -> str:
    return (contact_line()
            + "group b1 id 12\ngroup b2 id 13\n"
            + f"fix p1 b1 addforce {MPI_P} {-MPI_F} 0\nfix p2 b2 addforce 0 0 {MPI_F}\n"
            + f"fix pc core addforce 0 {MPI_F / 11} {-MPI_F / 11}\n"
            + f"fix chain core chain/kelvinvoigt kbond 2000 cbond 0.01 bend 2e-4 rest {DX} sections yes\n" + extra
            + "fix ib beads nve/sphere\nfix ic core nve\ntimestep 1e-5\n")


def mpi_deck(procs="", extra="", steps=1200) -> str:
    """A free 11-node core along x straddling x = 0 (the 2-rank split); a bead pressed onto it,
    pulled along +x hard enough to slide while spinning up (P > 7/2 mu N), starting at x = -2 mm:
    it crosses the split mid-slip with a loaded tangential spring. A second bead sits pressed
    on the far side. The core is held against the press by the opposite force on its nodes."""
    core = [(DX * (k - 5), 0.0, 0.0) for k in range(11)]
    F = MPI_F
    beads = [(-0.002, RC + RB - F / 1000.0, 0.0), (0.012, 0.0, -(RC + RB - F / 1000.0))]
    return (body(core, beads, MPI_PROPS, "", procs=procs) + mpi_fixes(extra)
            + dump_lines(100) + thermo("f_cc[3]", every=100) + f"run {steps}\n")


def test_restart_continues_the_springs(run_deck, tmp_path):
    # The same run straight through (1200 steps) and resumed from the restart file of step 600
    # (fix restart/verlet repeats that step's force; this fix writes every bead's spring and the
    # dissipated energy): the sliding bead's spring is loaded at step 600, so a resume that lost
    # it would move the beads by ~1e-8 m. Tolerance 1e-12 m and 1e-9 of the dissipated energy:
    # the same operations in the same order.
    straight = run_deck(mpi_deck(extra="fix rv all restart/verlet every 600\n") .replace(
        "run 1200", "restart 600 restart.*\nrun 1200"))
    assert straight.path("restart.600").is_file()
    resume = ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\nnewton off\n"
              "communicate single vel yes\n"
              f"read_restart {straight.path('restart.600')}\n"
              "neighbor 0.002 bin\nneigh_modify delay 0\n" + MPI_PROPS
              + "group core type 1\ngroup beads type 2\n"
              + mpi_fixes("fix rv all restart/verlet every 600\n")
              + dump_lines(100) + thermo("f_cc[3]", every=100) + "run 600\n")
    second = run_deck(resume)
    a, b = frames(straight), frames(second)
    assert b[0].steps[-1] == a[0].steps[-1] == 1200
    assert np.abs(a[1][-1] - b[1][-1]).max() < 1e-12
    da = column(read_log(straight.log_path)[-1], "f_cc[3]").iloc[-1]
    db = column(read_log(second.log_path)[-1], "f_cc[3]").iloc[-1]
    assert da > 0 and db == pytest.approx(da, rel=1e-9)


@pytest.mark.mpi
def test_one_and_two_ranks_agree_with_a_contact_migrating_mid_slip(run_deck):
    # Same run on 1 and 2 ranks (split at x = 0): core state and reactions are summed with
    # MPI_Allreduce and the bead's spring travels with it (pack/unpack_exchange), so the runs
    # differ only by summation order: positions within 1e-10 m (a bead moves ~1e-2 m). The
    # bead must cross the split while slipping (contact point speed > 1 mm/s). The dissipated
    # energy (per-rank accumulators, summed for output) agrees within 1e-9 relative.
    run1, run2 = run_deck(mpi_deck()), run_deck(mpi_deck("processors 2 1 1"), np=2)
    one, two = frames(run1), frames(run2)
    x1, x2 = one[1], two[1]
    assert np.abs(x1 - x2).max() < 1e-10
    d1 = column(read_log(run1.log_path)[-1], "f_cc[3]").to_numpy()
    d2 = column(read_log(run2.log_path)[-1], "f_cc[3]").to_numpy()
    assert d1[-1] > 0 and np.allclose(d1, d2, rtol=1e-9, atol=1e-15)
    b = 11
    xb = x1[:, b, 0]
    cross = int(np.argmax(xb > 0.0))
    assert xb[0] < 0.0 < xb[-1] and cross > 0
    c = RB - 0.5 * 0.5 / 1000.0
    slip = one[2][cross, b, 0] + one[5][cross, b, 2] * c  # v - (r - delta/2) w x n, n = +y
    assert abs(slip) > 1e-3


# ----------------------------------------------------------------------------- errors

GOOD = contact_line()


@pytest.mark.parametrize("line, extra, message", [
    (contact_line(core="nosuch"), "", "core group 'nosuch' does not exist"),
    ("fix cc beads core/contact radius 0.005\n", "", "missing keyword 'core'"),
    ("fix cc beads core/contact core core\n", "", "missing keyword 'radius'"),
    (contact_line(radius=0.0), "", "keyword 'radius' must be > 0"),
    (contact_line(radius=-0.005), "", "keyword 'radius' must be > 0"),
    (contact_line(law="hooke"), "", "keyword 'law' must be hooke/stiffness or hertz, got 'hooke'"),
    (contact_line(tangential="sticky"), "", "keyword 'tangential' must be history or no_history, got 'sticky'"),
    (contact_line(extra="kn 5"), "", "unknown keyword 'kn'"),
    (contact_line(law="hertz"), "", "no 'fix property/global coefficientRestitution peratomtypepair' found"),
    ("group both id 1 4\nfix cc both core/contact core core radius 0.005\n", "", "are in both the bead group"),
    ("set atom 1 type 2\n" + GOOD, "", "atom type 2 is both a bead type"),
    ("fix chain core chain/kelvinvoigt kbond 100 cbond 0\n" + GOOD, "",
     "define fix cc before fix chain"),
    (GOOD, "pair", "the pair style also sees bead-core pairs (bead type 2, core type 1)"),
    (GOOD, "stiff", "exceeds 0.5 x the critical step"),
])
def test_bad_input_gives_clear_errors(run_deck, line, extra, message):
    core = [(0, 0, 0), (DX, 0, 0), (2 * DX, 0, 0)]
    # "stiff": kn = 1e7 N/m on m* = 2.2e-4 kg: dt_crit = 9.3e-6 s, refused at dt = 1e-5 s > 0.5 dt_crit
    props = hooke_props(kn=1e7 if extra == "stiff" else 1000.0)
    head = header(ntypes=2, sort=extra == "pair") + props
    if extra == "pair":
        head += "pair_style gran model hooke/stiffness tangential no_history absolute_damping on\npair_coeff * *\n"
    deck = (head + atoms(1, core) + atoms(2, [(0.005, RC + RB - 1e-4, 0)])
            + f"set type 1 diameter {2 * RC} density {RHO_C}\nset type 2 diameter {2 * RB} density {RHO_B}\n"
            + "group core type 1\ngroup beads type 2\n" + line
            + "fix i beads nve/sphere\ntimestep 1e-5\nrun 1\n")
    run = run_deck(deck, expect_ok=False)
    assert run.returncode != 0
    assert message in run.error, run.error


@pytest.mark.parametrize("props, message", [
    (hertz_props(e=0.0), "types 2-1 have coefficientRestitution 0 and coefficientFriction 0: need 0 < e <= 1"),
    (hertz_props().replace(f"poissonsRatio peratomtype {NU_CORE}", "poissonsRatio peratomtype 0.7"),
     "atom type 1 has youngsModulus 5e+06 Pa and poissonsRatio 0.7"),
])
def test_unphysical_hertz_materials_are_named(run_deck, props, message):
    core = [(0, 0, 0), (DX, 0, 0)]
    run = run_deck(body(core, [(0.005, RC + RB - 1e-4, 0)], props, contact_line(law="hertz")) + "run 1\n",
                   expect_ok=False)
    assert message in run.error, run.error


def test_missing_hooke_entry_is_named(run_deck):
    core = [(0, 0, 0), (DX, 0, 0)]
    deck = (body(core, [(0.005, RC + RB - 1e-4, 0)], pair_props(kn=1000.0, kt=800.0, gamman_abs=0.0,
                                                                gammat_abs=0.0), GOOD)
            + "run 1\n")
    run = run_deck(deck, expect_ok=False)
    assert "no 'fix property/global coefficientFriction peratomtypepair' found" in run.error, run.error
