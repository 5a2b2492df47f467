"""fix membrane/bag: a sealed elastic bag of constant-strain triangles (src/fix_membrane_bag.h).

References, independent of the fix's code: Laplace's law for a thin cylinder under internal
pressure (hoop N = p R, axial N = p R/2 from the equilibrium of a cut); the plane-stress SVK
energy formed in numpy from each triangle's deformation gradient; central differences of
the energy the fix reports; the energy of a rigidly rotated configuration; the energy balance
of an undamped inflation (pressure work = elastic + kinetic energy); the same run on 1 and 2
ranks; the static transfer of a tip cap's load to the core (EA of the chain, force and moment
balance of the transfer); a straight run against a restarted one.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import bagkit as bk

pytestmark = pytest.mark.liggghts

R, L = 0.01, 0.04            # cylinder radius and length (m)
N_THETA, N_SEG = 48, 16      # nodes per ring, axial segments
RHO, T0 = 1000.0, 1e-3       # skin density (kg/m^3), thickness (m)
Y, NU = 1e6, 0.3             # skin Young's modulus (Pa), Poisson ratio
P = 1000.0                   # inflation pressure (Pa): hoop strain P R/(Y T0) (1 - NU/2) = 0.85 %
DT = 1e-5                    # s; the stiffest edge mode's limit 2 sqrt(m/k) is ~6e-5 s
D_NODE = 5e-4                # node sphere diameter (m; no pair style: only their mass matters)


def cylinder_files(tmp_path, n_theta=N_THETA, n_seg=N_SEG, core=None, **kw):
    bag = bk.cylinder(R, L, n_theta, n_seg, **kw)
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE, core=core)
    return bag, info


def bag_fix(tmp_path, pressure=-P, level="v_ramp", extra="tip_cap free", youngs=Y, thickness=T0, poisson=NU):
    return (f"fix bag bag membrane/bag mesh {tmp_path / 'bag.mesh'} youngs {float(youngs)!r} "
            f"thickness {float(thickness)!r} poisson {float(poisson)!r} pressure {float(pressure)!r} "
            f"level {level} {extra}\n")


RAMP = ("variable T equal {ramp}\n"
        "variable ramp equal 0.5*(1.0+time/${{T}}-abs(time/${{T}}-1.0))\n")  # min(1, t/T) without min()

DUMP = ("dump d all custom {every} dump.bag id x y z vx vy vz fx fy fz\n"
        'dump_modify d sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"\n')

THERMO = ("thermo_style custom step ke f_bag f_bag[1] f_bag[2] f_bag[3] f_bag[4] f_bag[5] f_bag[6] f_bag[7]\n"
          "thermo_modify format float %.17g norm no\n"
          "thermo {every}\n")


def inflation_deck(tmp_path, info, steps, ramp, damping, dump_every=None, processors="", neighbor=0.001):
    damp = (f"fix dcap cap viscous {damping}\n" if damping else "")  # before the bag fix: it sums the cap's forces
    text = (bk.head(str(tmp_path / "bag.data"), dt=DT, processors=processors, neighbor=neighbor)
            + bk.role_groups(info["ranges"])
            + RAMP.format(ramp=ramp) + damp + bag_fix(tmp_path) + "fix nve skin nve\n"
            + (f"fix dskin skin viscous {damping}\n" if damping else "")
            + THERMO.format(every=steps // 10) + DUMP.format(every=dump_every or steps) + f"run {steps}\n")
    return text


def test_inflated_cylinder_follows_laplace(tmp_path, run_deck):
    """Closed cylinder, base held, tip cap free, inflated by P slowly and damped to rest.

    Membrane equilibrium of a thin cylinder: N_theta = P R, N_x = P R/2 (a cut's axial balance).
    On the facets: a ring of n chords at node radius R carries chord tension P R exactly, so
    sigma_theta = P R/t with R the nodes' radius; the cross-section a cut sees is the n-gon of
    area n/2 R^2 sin(2 pi/n), so N_x = P R cos(pi/n)/2 (cos(pi/48) = 0.9979) and the cap's
    pressure force is P n/2 R0^2 sin(2 pi/n) (0.9971 pi R0^2; the rigid cap keeps R0) plus a
    third of the rim triangles' pressure. t = T0 lambda3 with the plane-stress thickness stretch
    lambda3 = sqrt(1 - 2 nu/(1 - nu) (E_theta + E_x)) from the measured Green strains.

    Strain: the radial strain of a linear sheet, dR/R = P R (1 - nu/2)/(E t) = 0.85 %, within 1 %
    (the SVK law at this strain gives -0.44 % of it, solved in closed form for the cylinder; the
    facets another -0.2 %: measured -0.65 %). Stresses: 0.5 % (measured -0.26 % hoop, -0.21 % axial:
    the rim boundary layers, ~ R sqrt(strain/2) = 0.07 R long, lie outside the middle third where
    they are averaged). That band tells the Cauchy stress on the deformed shape from the same
    stress on the undeformed one (P R/T0: +1.3 % away) and from the second Piola-Kirchhoff stress
    (-1.1 %), both checked below to lie outside it. The cap force to 2 %.
    """
    bag, info = cylinder_files(tmp_path)
    run = run_deck(inflation_deck(tmp_path, info, steps=4000, ramp=0.01, damping=0.01))
    last = bk.thermo_table(run.log)[-1]
    ke, energy, axial, press, work, ntri, s_theta, s_x, strain = last[1:10]
    assert ke < 1e-12 * energy, "not at rest"
    assert ntri == 2 * N_THETA * N_SEG
    frame = bk.last_frame(run.path("dump.bag"))["data"]
    xyz = frame[:, 1:4]
    ref = bag.x
    mid = [i for i in range(len(ref)) if bag.role[i] == "skin" and L / 3 <= ref[i, 0] <= 2 * L / 3]
    r_now = np.mean(np.hypot(xyz[mid, 1], xyz[mid, 2]))
    # axial strain: two rings in the middle, their current and reference spacing
    k1, k2 = 6, 10
    ring = lambda k: [i for i in range(len(ref)) if abs(ref[i, 0] - k * L / N_SEG) < 1e-12]
    dx_now = np.mean(xyz[ring(k2), 0]) - np.mean(xyz[ring(k1), 0])
    eps_x = dx_now / ((k2 - k1) * L / N_SEG) - 1.0
    eps_t = r_now / R - 1.0
    E_t, E_x = ((1 + eps_t) ** 2 - 1) / 2, ((1 + eps_x) ** 2 - 1) / 2
    t_now = T0 * math.sqrt(1.0 - 2.0 * NU / (1.0 - NU) * (E_t + E_x))
    assert 0.005 < eps_t < 0.015, "strain ~1 % as designed"
    assert eps_t == pytest.approx(P * R * (1 - NU / 2) / (Y * T0), rel=0.01)
    hoop, axial_ref = P * r_now / t_now, P * r_now / (2.0 * t_now)
    assert s_theta == pytest.approx(hoop, rel=0.005)
    assert s_x == pytest.approx(axial_ref, rel=0.005)
    # the band rejects the stress on the undeformed geometry and the second Piola-Kirchhoff stress
    lam, mu = Y * NU / (1 - NU**2), Y / (2 * (1 + NU))
    pk2_hoop = lam * (E_t + E_x) + 2 * mu * E_t
    for wrong in (P * R / T0, pk2_hoop):  # each over twice the band away from the reference
        assert abs(wrong / hoop - 1) > 0.01
    # and the reported means are the Cauchy stress of those triangles, formed with numpy from the dumped
    # nodes (bagkit.middle_third_cauchy_stress): 1e-9, the 17 printed digits. At 0.85 % strain the Kirchhoff
    # stress (not divided by J lambda3) is only 0.6 % away, inside the physical band: this pins the measure.
    s_theta_np, s_x_np = bk.middle_third_cauchy_stress(ref, xyz, bag.tri, Y, T0, NU)
    assert s_theta == pytest.approx(s_theta_np, rel=1e-9)
    assert s_x == pytest.approx(s_x_np, rel=1e-9)
    assert press == pytest.approx(P * math.pi * R**2, rel=0.02)  # inflation: the cap is pushed along +x
    assert strain == pytest.approx(max(abs(E_t), abs(E_x)), rel=0.05)
    # at rest the cap's contact force [1] is only the (vanishing) drag
    assert abs(axial) < 1e-6 * press


def test_energy_balance_of_undamped_inflation(tmp_path, run_deck):
    """No damping: the pressure work [3] equals elastic [scalar] + kinetic energy (the bag's
    nodes and the free cap, whose nodes carry the cap's velocity). Trapezoid rule on f . v and
    velocity Verlet are both second order: at dt = 1e-5 s (a sixth of the stiffest mode's
    limit) the balance closes far inside the 1 % asked; checked at every thermo row past the
    first tenth of the ramp (before it both sides are ~0)."""
    _, info = cylinder_files(tmp_path, n_theta=32, n_seg=8)
    run = run_deck(inflation_deck(tmp_path, info, steps=2000, ramp=0.01, damping=0.0))
    table = bk.thermo_table(run.log)
    for row in table[2:]:
        ke, energy, work = row[1], row[2], row[5]
        assert work > 0.0
        assert energy + ke == pytest.approx(work, rel=0.01)


@pytest.mark.mpi
def test_one_and_two_ranks_agree(tmp_path, run_deck):
    """processors 2 1 1 cuts the cylinder at x = L/2, through a ring of triangles: node
    positions after 300 steps agree with one rank's to 1e-10 m (only the order of floating-point
    sums may differ: the cap's summed force). A 20 um neighbour skin makes the run re-neighbour
    (and exchange atoms, and rebuild the fix's triangle lists) many times. The reductions agree
    too, row by row: the elastic energy (summed over each rank's owned triangles on output steps)
    and the pressure work (each rank's f_p . v over its own nodes, every step) to 1e-9 relative.
    That bound is for the faults a reduction can have: a triangle or node counted on both ranks or
    on none moves a sum by about one of its ~500 terms (1e-3 relative and more); the two runs'
    own difference, the order of the sums and positions apart by round-off, is at most 1.3e-15 (measured)."""
    _, info = cylinder_files(tmp_path, n_theta=32, n_seg=8)
    runs = []
    for np_, procs in ((1, ""), (2, "processors 2 1 1")):
        runs.append(run_deck(inflation_deck(tmp_path, info, steps=300, ramp=0.002, damping=0.005,
                                            processors=procs, neighbor=2e-5), np=np_))
    builds = int(runs[1].log.split("Neighbor list builds = ")[1].split()[0])
    assert builds >= 10
    a = bk.last_frame(runs[0].path("dump.bag"))["data"]
    b = bk.last_frame(runs[1].path("dump.bag"))["data"]
    assert np.array_equal(a[:, 0], b[:, 0])
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-10
    assert np.abs(a[:, 4:7]).max() > 1e-3, "the bag moves"
    one, two = bk.thermo_table(runs[0].log), bk.thermo_table(runs[1].log)
    assert len(one) == len(two) >= 3
    for r1, r2 in zip(one[1:], two[1:]):
        energy, work = r1[2], r1[5]
        assert energy > 0.0 and work > 0.0
        assert r2[2] == pytest.approx(energy, rel=1e-9)
        assert r2[5] == pytest.approx(work, rel=1e-9)


@pytest.mark.mpi
def test_a_read_before_the_bag_fix_sees_this_steps_atoms(tmp_path, run_deck):
    """A fix defined before the bag (here fix addforce on the free cap's nodes, a force in proportion
    to the bag's elastic energy) reads f_bag before the bag's own post_force, after atoms may have
    moved between ranks at this step's re-neighbouring. The bag rebuilds its triangles' local indices
    on such a read, so the run on 2 ranks (the cut through the middle ring, a 20 um skin: at least ten
    re-neighbourings) follows the 1-rank run to 1e-10 m, the bound of test_one_and_two_ranks_agree. An energy
    formed from the previous build's indices would sum other atoms' positions on a rank that received
    atoms, far from the true energy (with that rebuild removed, the 2-rank run's push tears the bag and
    the fix stops it: a node lost). The push (1 N/J per node)
    is small against the pressure force but moves the nodes by far more than that bound: checked
    against the same run without it."""
    _, info = cylinder_files(tmp_path, n_theta=32, n_seg=8)
    push = "variable fpush equal 1.0*f_bag\nfix push cap addforce v_fpush 0.0 0.0\n"
    runs = []
    for np_, procs, with_push in ((1, "", False), (1, "", True), (2, "processors 2 1 1", True)):
        deck = inflation_deck(tmp_path, info, steps=300, ramp=0.002, damping=0.005, processors=procs,
                              neighbor=2e-5)
        if with_push:
            deck = deck.replace("fix bag bag membrane/bag", push + "fix bag bag membrane/bag", 1)
        runs.append(run_deck(deck, np=np_))
    builds = int(runs[2].log.split("Neighbor list builds = ")[1].split()[0])
    assert builds >= 10
    free, one, two = (bk.last_frame(r.path("dump.bag"))["data"] for r in runs)
    assert np.array_equal(one[:, 0], two[:, 0])
    assert np.abs(one[:, 1:4] - two[:, 1:4]).max() < 1e-10
    assert np.abs(one[:, 1:4] - free[:, 1:4]).max() > 1e-8, "the push moves the bag"


@pytest.mark.mpi
def test_cap_on_the_core_one_and_two_ranks_agree(tmp_path, run_deck):
    """The cap on the core, inflating (the restart test's deck, 300 steps): processors 1 2 1
    splits along y, so the cap's nodes lie on both ranks and the tip node on one: positions
    agree with one rank's to 1e-10 m."""
    _, info = core_bag_files(tmp_path)
    runs = []
    for np_, procs in ((1, ""), (2, "processors 1 2 1")):
        text = restart_deck(tmp_path, info, "core", "data", processors=procs).replace("run 400", "run 300")
        text = text.replace("dump d all custom 400", "dump d all custom 300")
        runs.append(run_deck(text, np=np_))
    assert "1 by 2 by 1" in runs[1].log
    a = bk.last_frame(runs[0].path("dump.bag"))["data"]
    b = bk.last_frame(runs[1].path("dump.bag"))["data"]
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-10
    assert np.abs(a[:5, 4:7]).max() > 1e-4, "the core moves"


def fd_deck(tmp_path, info, states, extra_fix=""):
    """run 0 for each state (list of (n, 3) positions of the bag's nodes): the first sets the
    reference (the fix's first init). Thermo rows: step, energy, then each node's force."""
    n = len(states[0])
    first = info["first_tag"]
    fvars = "".join(f"variable f{i}{c} equal f{c}[{first + i}]\n" for i in range(n) for c in "xyz")
    cols = " ".join(f"v_f{i}{c}" for i in range(n) for c in "xyz")
    text = (bk.head(str(tmp_path / "bag.data")) + extra_fix
            + bag_fix(tmp_path, pressure=0.0, level="0", extra="") + fvars
            + f"thermo_style custom step f_bag {cols}\nthermo_modify format float %.17g norm no\n")
    for st in states:
        text += "".join(f"set atom {first + i} x {p[0]:.17g} y {p[1]:.17g} z {p[2]:.17g}\n"
                        for i, p in enumerate(st))
        text += "run 0\n"
    return text


def test_forces_are_minus_the_energy_gradient(tmp_path, run_deck):
    """A tetrahedron (four skin triangles) deformed arbitrarily (stretch, shear, rotation of
    ~20 %): the forces of `run 0` against central differences of the reported energy, step
    h = 1e-8 m (1e-6 of the size): truncation ~(h/size)^2 = 1e-12, round-off of the printed
    17-digit energy ~1e-16 W/h ~ 1e-10 of a force; tolerance 1e-6 of the largest force."""
    bag = bk.tetrahedron(0.01)
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE)
    info["first_tag"] = bag.first_tag
    rng = np.random.default_rng(7)
    deformed = bag.x + 0.002 * rng.standard_normal(bag.x.shape)
    h = 1e-8
    states = [bag.x, deformed]
    for i in range(4):
        for c in range(3):
            for s in (1.0, -1.0):
                p = deformed.copy()
                p[i, c] += s * h
                states.append(p)
    run = run_deck(fd_deck(tmp_path, info, states))
    rows = [bk.thermo_table(run.log, k)[0] for k in range(len(states))]
    forces = rows[1][2:].reshape(4, 3)
    assert rows[0][1] < 1e-20 * rows[1][1]  # the reference is stress-free (round-off of Dm^-1)
    fd = np.zeros((4, 3))
    k = 2
    for i in range(4):
        for c in range(3):
            fd[i, c] = -(rows[k][1] - rows[k + 1][1]) / (2.0 * h)
            k += 2
    scale = np.abs(forces).max()
    assert np.abs(forces - fd).max() < 1e-6 * scale
    assert np.abs(forces.sum(axis=0)).max() < 1e-12 * scale  # internal forces balance
    # and the forces of a numpy implementation from F and S (bagkit.svk_forces, used by the bag scene's
    # Love-Weber check): round-off of the 17 printed digits
    assert np.abs(forces - bk.svk_forces(bag.x, deformed, bag.tri, Y, T0, NU)).max() < 1e-9 * scale


def svk_energy(x0, x, tri, youngs, thickness, poisson):
    """Plane-stress St Venant-Kirchhoff energy of constant-strain triangles, from the deformation
    gradient in each reference triangle's own plane: F = [e1 e2] Dm^-1 (3 x 2), E = (F^T F - I)/2,
    W = A0 t (lambda (tr E)^2 / 2 + mu E:E), lambda = E nu/(1 - nu^2), mu = E/(2 (1 + nu))."""
    lam, mu = youngs * poisson / (1 - poisson ** 2), youngs / (2 * (1 + poisson))
    total = 0.0
    for a, b, c in tri:
        E1, E2 = x0[b] - x0[a], x0[c] - x0[a]
        n = np.cross(E1, E2)
        u = E1 / np.linalg.norm(E1)
        w = np.cross(n / np.linalg.norm(n), u)
        Dm = np.array([[E1 @ u, E2 @ u], [E1 @ w, E2 @ w]])
        F = np.column_stack([x[b] - x[a], x[c] - x[a]]) @ np.linalg.inv(Dm)
        E = 0.5 * (F.T @ F - np.eye(2))
        total += 0.5 * np.linalg.norm(n) * thickness * (0.5 * lam * np.trace(E) ** 2 + mu * np.sum(E * E))
    return total


def test_energy_is_the_textbook_svk_energy(tmp_path, run_deck):
    """A tetrahedron deformed arbitrarily (~20 %) and stretched homogeneously by 1.3 / 0.9 / 1.1:
    the energy the fix reports against the plane-stress SVK energy summed in numpy from each
    triangle's deformation gradient (svk_energy, a second implementation: F and E formed, not the
    fix's Gram form); tolerance 1e-12 (17 printed digits, round-off of Dm^-1 ~1e-15)."""
    bag = bk.tetrahedron(0.01)
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE)
    info["first_tag"] = bag.first_tag
    rng = np.random.default_rng(11)
    shapes = [bag.x + 0.002 * rng.standard_normal(bag.x.shape), bag.x @ np.diag([1.3, 0.9, 1.1]).T]
    run = run_deck(fd_deck(tmp_path, info, [bag.x, *shapes]))
    for k, shape in enumerate(shapes, start=1):
        reported = bk.thermo_table(run.log, k)[0][1]
        expected = svk_energy(bag.x, shape, bag.tri, Y, T0, NU)
        assert expected > 0.0
        assert reported == pytest.approx(expected, rel=1e-12)


def rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_energy_is_rotation_invariant(tmp_path, run_deck):
    """A stretched tetrahedron and the same shape turned rigidly by 2.3 rad: energies equal to
    1e-12 (the SVK energy depends on F^T F only; the printed 17 digits and the rotated
    coordinates' round-off are ~1e-15), forces turned by the same rotation to 1e-10 of their
    size."""
    bag = bk.tetrahedron(0.01)
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE)
    info["first_tag"] = bag.first_tag
    stretch = np.diag([1.3, 0.9, 1.1])
    deformed = bag.x @ stretch.T
    Q = rotation([0.3, -0.5, 0.8], 2.3)
    centre = deformed.mean(axis=0)
    turned = (deformed - centre) @ Q.T + centre
    run = run_deck(fd_deck(tmp_path, info, [bag.x, deformed, turned]))
    a, b = bk.thermo_table(run.log, 1)[0], bk.thermo_table(run.log, 2)[0]
    assert a[1] > 0.0
    assert b[1] == pytest.approx(a[1], rel=1e-12)
    fa, fb = a[2:].reshape(4, 3), b[2:].reshape(4, 3)
    assert np.abs(fa @ Q.T - fb).max() < 1e-10 * np.abs(fa).max()


# ---------------------------------------------------------------- tip cap on the core
CORE_X = np.array([0.0, 0.0075, 0.015, 0.0225, 0.03])  # core nodes on the axis; the cap plane is at x = L
P_VAC = 1000.0                                          # vacuum pressure (Pa), level 1


def core_bag_files(tmp_path, n_seg=8):
    core = np.column_stack([CORE_X, np.zeros(len(CORE_X)), np.zeros(len(CORE_X))])
    return cylinder_files(tmp_path, n_seg=n_seg, core=core)


def core_head(tmp_path, info, processors=""):
    n = len(CORE_X)
    return (bk.head(str(tmp_path / "bag.data"), dt=DT, processors=processors) + bk.role_groups(info["ranges"])
            + f"group core id <> 1 {n}\ngroup clamp id 1\ngroup free_core subtract core clamp\n")


def test_core_carries_the_cap_pressure(tmp_path, run_deck):
    """Vacuum (P v = 1000 Pa) on a bag whose cap rides on a straight chain of 4 Kelvin-Voigt
    bonds (node 1 clamped). The skin nodes are held (not integrated: without beads a membrane
    under external pressure has no stable shape), so the cap's load goes to the core and to
    the ring of skin triangles next to the cap, which the cap stretches by the tip's
    displacement u. At rest u = F/(k_chain + k_skin): F = P n/2 R^2 sin(2 pi/n) (the cap's
    n-gon; its rim triangles' radial pressure cancels), k_chain = kbond/4 (bonds in series),
    k_skin = Y t (n chord) / h for that ring (nu = 0: no lateral coupling; it is 0.04 % of
    k_chain, the skin's share of the load). Tolerance 2 % (the brief's); the pressure force
    [2] is -F to 1e-6 (the rim's radial parts cancel to round-off)."""
    _, info = core_bag_files(tmp_path)
    kbond, y_skin, t_skin = 4.0 * 3140.0, 1e3, 1e-4
    n, h = N_THETA, L / 8
    chord = 2.0 * R * math.sin(math.pi / n)
    F = P_VAC * n / 2.0 * R**2 * math.sin(2.0 * math.pi / n)
    k_chain, k_skin = kbond / 4.0, y_skin * t_skin * n * chord / h
    text = (core_head(tmp_path, info) + RAMP.format(ramp=0.002)
            + bag_fix(tmp_path, pressure=P_VAC, extra="core core", youngs=y_skin, thickness=t_skin, poisson=0.0)
            + f"fix chain core chain/kelvinvoigt kbond {kbond} cbond 0.5\n"
            + "fix nve free_core nve\nfix drag free_core viscous 2.0\n"
            + f"variable tipx equal x[{len(CORE_X)}]\n"
            + "thermo_style custom step ke f_bag f_bag[1] f_bag[2] v_tipx\n"
              "thermo_modify format float %.17g norm no\nthermo 100\nrun 1500\n")
    run = run_deck(text)
    last = bk.thermo_table(run.log)[-1]
    u = CORE_X[-1] - last[5]
    assert last[1] < 1e-12, "not at rest"
    assert last[4] == pytest.approx(-F, rel=1e-6)
    assert u == pytest.approx(F / (k_chain + k_skin), rel=0.02)
    assert F == pytest.approx(P_VAC * math.pi * R**2, rel=0.02)  # the 48-gon's area (0.3 % short)


def pressure_on_nodes(bag, tags_first, pressure, level=1.0):
    """Follower pressure -p v A n, a third per node: an independent numpy evaluation."""
    f = np.zeros_like(bag.x)
    a, b, c = (bag.x[bag.tri[:, k]] for k in range(3))
    fa = -pressure * level * 0.5 * np.cross(b - a, c - a) / 3.0
    for k in range(3):
        np.add.at(f, bag.tri[:, k], fa)
    return f


def test_cap_load_moves_to_the_core_exactly(tmp_path, run_deck):
    """run 0 at the reference (no elastic force) with vacuum and lateral point loads on the cap
    (fix addforce, defined before the bag fix so the cap's sum sees them): the force on the
    held tip node and the node before it are the transfer alone. Force balance: f_tip + f_prev
    = the cap's total force; moment balance about the tip: (x_prev - x_tip) x f_prev = the
    component of the cap's moment perpendicular to the segment (its axial part is dropped).
    The cap's loads are recomputed here (pressure from the mesh with numpy, the point loads
    as given); tolerance 1e-10 relative (round-off of sums of ~100 terms)."""
    bag, info = core_bag_files(tmp_path)
    cap = info["ranges"]["cap"]
    one = cap[0]                     # a rim node: its lateral load has an axial moment too
    F_all = np.array([0.0, 0.01, -0.004])
    F_one = np.array([0.003, 0.0, 0.02])
    text = (core_head(tmp_path, info)
            + f"group one id {one}\n"
            + f"fix push cap addforce {F_all[0]} {F_all[1]} {F_all[2]}\n"
            + f"fix poke one addforce {F_one[0]} {F_one[1]} {F_one[2]}\n"
            + bag_fix(tmp_path, pressure=P_VAC, level="1", extra="core core")
            + DUMP.format(every=1) + "run 0\n")
    run = run_deck(text)
    frame = bk.last_frame(run.path("dump.bag"))["data"]
    ntip = len(CORE_X)
    f_tip, f_prev = frame[ntip - 1, 7:10], frame[ntip - 2, 7:10]
    x_tip, x_prev = frame[ntip - 1, 1:4], frame[ntip - 2, 1:4]
    fp = pressure_on_nodes(bag, bag.first_tag, P_VAC)
    is_cap = np.array([r == "cap" for r in bag.role])
    f_cap = fp[is_cap] + F_all
    f_cap[list(np.flatnonzero(is_cap)).index(one - bag.first_tag)] += F_one
    r_cap = bag.x[is_cap] - x_tip
    F_total = f_cap.sum(axis=0)
    M = np.cross(r_cap, f_cap).sum(axis=0)
    t = (x_tip - x_prev) / np.linalg.norm(x_tip - x_prev)
    M_perp = M - t * (t @ M)
    assert np.abs(f_tip + f_prev - F_total).max() < 1e-10 * np.abs(F_total).max()
    assert np.abs(np.cross(x_prev - x_tip, f_prev) - M_perp).max() < 1e-10 * np.abs(M).max()
    assert abs(t @ M) > 1e-3 * np.abs(M).max(), "the loads have an axial moment to drop"
    # the cap's own nodes keep no force (it went to the core); the base keeps none (held)
    assert np.abs(frame[ntip:, 7:10][np.array([r != "skin" for r in bag.role])]).max() == 0.0


# ---------------------------------------------------------------- restart
def restart_deck(tmp_path, info, mode, start, processors=""):
    """`start`: read_data (a straight run of 400 steps writing restart.200) or a restart file
    (its last 200 steps)."""
    if mode == "free":
        body = (RAMP.format(ramp=0.002) + "fix dcap cap viscous 0.005\n" + bag_fix(tmp_path)
                + "fix nve skin nve\nfix dskin skin viscous 0.005\n")
    else:
        body = (RAMP.format(ramp=0.002) + bag_fix(tmp_path, extra="core core")
                + f"fix chain core chain/kelvinvoigt kbond 2000 cbond 0.05 rest {float(CORE_X[1])!r}\n"
                + "fix nve skin nve\nfix dskin skin viscous 0.005\nfix nvec free_core nve\n")
    body += "fix resume all restart/verlet every 200\n"
    if start == "data":
        head = core_head(tmp_path, info, processors) if mode == "core" else (
            bk.head(str(tmp_path / "bag.data"), dt=DT, processors=processors) + bk.role_groups(info["ranges"]))
        return head + body + "restart 200 restart.*\n" + DUMP.format(every=400) + THERMO.format(every=100) + "run 400\n"
    head = ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\nnewton off\n"
            f"communicate single vel yes\nread_restart {start}\nneighbor 0.001 bin\n"
            f"neigh_modify delay 0 exclude type 4 4\ntimestep {DT:.17g}\n")
    return head + body + DUMP.format(every=400) + THERMO.format(every=100) + "run 200\n"


@pytest.mark.parametrize("mode", ["free", "core"])
def test_restart_continues_the_run(tmp_path, run_deck, mode):
    """Inflation (P < 0, tension: stable) of a bag with a free cap or a cap on the core, damped:
    400 steps straight against 200 + write/read restart + 200. The restart file carries the
    reference shapes, the cap's offsets and frame, the pressure work and the free cap's
    velocity; fix restart/verlet the half-step velocities the drag sees. Positions agree to
    1e-12 m, the pressure work to 1e-9 relative (positions: only the neighbour rebuild's sum
    order differs; with no pair style nothing does). A mesh listing its triangles in another
    order is refused (the reference shapes are stored by triangle)."""
    if mode == "core":
        _, info = core_bag_files(tmp_path, n_seg=8)
    else:
        _, info = cylinder_files(tmp_path, n_theta=32, n_seg=8)
    straight = run_deck(restart_deck(tmp_path, info, mode, "data"))
    resumed = run_deck(restart_deck(tmp_path, info, mode, str(straight.path("restart.200"))))
    a = bk.last_frame(straight.path("dump.bag"))["data"]
    b = bk.last_frame(resumed.path("dump.bag"))["data"]
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-12
    assert np.abs(a[:, 4:7]).max() > 1e-4, "the bag moves"
    wa, wb = bk.thermo_table(straight.log)[-1][5], bk.thermo_table(resumed.log)[-1][5]
    assert wb == pytest.approx(wa, rel=1e-9)
    if mode == "free":  # a mesh whose triangles are listed in another order is not the restart's bag
        mesh = tmp_path / "bag.mesh"
        lines = mesh.read_text().splitlines()
        k = lines.index("Triangles") + 1
        lines[k], lines[k + 1] = lines[k + 1], lines[k]
        mesh.write_text("\n".join(lines) + "\n")
        wrong = run_deck(restart_deck(tmp_path, info, mode, str(straight.path("restart.200"))), expect_ok=False)
        assert "the restart file's bag" in wrong.error and "or its triangles differ" in wrong.error


# ---------------------------------------------------------------- errors
def error_deck(tmp_path, info, fix_line, group="bag"):
    return (bk.head(str(tmp_path / "bag.data")) + bk.role_groups(info["ranges"]) + RAMP.format(ramp=0.01)
            + fix_line.replace("fix bag bag", f"fix bag {group}") + "run 0\n")


@pytest.mark.parametrize("change, message", [
    ({"thickness": 0.0}, "keyword 'thickness' must be > 0 (skin thickness, m), got 0"),
    ({"youngs": -1.0}, "keyword 'youngs' must be > 0 (skin Young's modulus, Pa), got -1"),
    ({"poisson": 0.6}, "keyword 'poisson' must be in [0, 0.5] (skin Poisson ratio), got 0.6"),
])
def test_material_errors(tmp_path, run_deck, change, message):
    """Each bad material value stops the run with a message naming keyword, unit and value."""
    _, info = cylinder_files(tmp_path, n_theta=8, n_seg=2)
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path, **change)), expect_ok=False)
    assert run.returncode != 0 and message in run.error


def test_mesh_errors(tmp_path, run_deck):
    """An open mesh names its open edge; a malformed line, an unknown node and a repeated
    triangle name file:line; a cap needs a core or `tip_cap free`; a mesh node outside the fix's
    group is named with its line; an integrator on cap or base nodes is refused."""
    bag, info = cylinder_files(tmp_path, n_theta=8, n_seg=2)
    mesh = tmp_path / "bag.mesh"
    good = mesh.read_text().splitlines()
    tri_start = good.index("Triangles") + 1
    # one triangle removed: its three edges are open; the first found is named
    a, b, c = (int(v) for v in good[tri_start].split()[:3])
    lines = [l.replace(f"triangles {len(bag.tri)}", f"triangles {len(bag.tri) - 1}") for l in good]
    del lines[tri_start]
    mesh.write_text("\n".join(lines) + "\n")
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path)), expect_ok=False)
    assert "caps that do not close: edge" in run.error
    edge = run.error.split("edge ")[1].split(" ")[0]
    assert set(int(v) for v in edge.split("-")) <= {a, b, c}
    # malformed triangle line
    lines = list(good)
    lines[tri_start + 2] = "1 2 x skin"
    mesh.write_text("\n".join(lines) + "\n")
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path)), expect_ok=False)
    assert f"bag.mesh:{tri_start + 3}: expected 'T1 T2 T3 KIND'" in run.error
    # unknown tag
    lines = list(good)
    lines[tri_start + 1] = "1 2 99999 skin"
    mesh.write_text("\n".join(lines) + "\n")
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path)), expect_ok=False)
    assert f"bag.mesh:{tri_start + 2}: triangle node 99999 is not in the Nodes section" in run.error
    # a triangle repeated (its nodes in another order)
    lines = list(good)
    a, b, c, kind = good[tri_start].split()
    lines[tri_start + 4] = f"{b} {c} {a} {kind}"
    mesh.write_text("\n".join(lines) + "\n")
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path)), expect_ok=False)
    assert f"bag.mesh:{tri_start + 5}: triangle {b} {c} {a} repeats the triangle of line {tri_start + 1}" in run.error
    # a cap without core or tip_cap free
    mesh.write_text("\n".join(good) + "\n")
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path, extra="")), expect_ok=False)
    assert "cap nodes but neither 'core CORE_GROUP'" in run.error
    # a mesh node not in the group
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path), group="skin"), expect_ok=False)
    assert ": node " in run.error and "is not in group skin" in run.error and "bag.mesh:" in run.error
    # cap nodes integrated by the deck
    run = run_deck(error_deck(tmp_path, info, bag_fix(tmp_path) + "fix nve bag nve\n"), expect_ok=False)
    assert "fix nve (nve) integrates" in run.error


@pytest.mark.parametrize("tag", ["static", "dynamic"])
def test_septum_between_two_chambers(tmp_path, run_deck, tag):
    """A septum disc at x = L/2 (normals +x) splits the bag: the chamber x < L/2 (a region) at
    level 1, the other at the default 0. run 0 at the reference (no elastic force), every node
    skin (none held): the septum takes P (v_out - v_in) A n = -P A x; its centre node, in
    septum triangles only, a third of that: -P A_n-gon/3 along x. The chamber at level 0 takes
    no pressure (its skin nodes off the septum's rim have no force), and the bag as a whole
    none (each chamber is closed). Tolerances 1e-12 of the septum's force (round-off of the
    reference strain, ~1e-16)."""
    n_seg = 4
    bag = bk.cylinder(R, L, 16, n_seg, cap="skin", base="skin", septum_ring=n_seg // 2)
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE)
    region = f"region vac block -1 {L / 2!r} -1 1 -1 1 units box\n"
    text = (bk.head(str(tmp_path / "bag.data")) + region
            + bag_fix(tmp_path, pressure=P_VAC, level="0", extra=f"region vac level 1 tag {tag}")
            + DUMP.format(every=1) + "run 0\n")
    run = run_deck(text)
    f = bk.last_frame(run.path("dump.bag"))["data"][:, 7:10]
    area = 16 / 2.0 * R**2 * math.sin(2.0 * math.pi / 16)
    centre = [i for i, k in enumerate(bag.kind) if k == "septum"]
    c = int(np.bincount(bag.tri[centre].ravel()).argmax())  # the fan's centre: in every septum triangle
    scale = P_VAC * area
    assert np.abs(f[c] - [-scale / 3.0, 0.0, 0.0]).max() < 1e-12 * scale
    assert np.abs(f.sum(axis=0)).max() < 1e-12 * scale
    far = [i for i in range(len(bag.x)) if bag.x[i, 0] > L / 2 + 1e-9]
    assert np.abs(f[far]).max() < 1e-12 * scale  # elastic round-off of the reference only
    near = [i for i in range(len(bag.x)) if bag.x[i, 0] < L / 2 - 1e-9]
    assert np.abs(f[near]).max() > 1e-3 * scale


def test_bead_push_on_the_cap(tmp_path, run_deck):
    """A bead (pair gran hooke/stiffness, type 2) pressed by a constant force F_b (fix addforce)
    onto the free cap of an inflated bag; everything damped to rest. The cap's contact output
    [1] (-t . the pair force on the cap, t = +x) equals F_b at rest: the bead's force balance
    (the drag vanishes with the velocity). The inflation keeps the skin in tension (axial
    N 2 pi R = P pi R^2 = 0.31 N against F_b = 0.01 N). Tolerance 1e-6 relative (residual
    drag of the settling run: the kinetic energy is checked to be < 1e-20 J)."""
    from deckkit import materials

    _, info = cylinder_files(tmp_path, n_theta=32, n_seg=8)
    rb, fb = 0.002, 0.01
    xb = L + 0.5 * D_NODE + rb
    text = (bk.head(str(tmp_path / "bag.data"), dt=DT) + bk.role_groups(info["ranges"])
            + materials(kn=100.0, gamman=0.0, ntypes=4)
            + f"create_atoms 2 single {xb!r} 0 0 units box\ngroup bead type 2\n"
            # LIGGGHTS' granular properties need a type-1 atom: a held one in a corner, out of reach
            + "create_atoms 1 single -0.008 -0.018 -0.018 units box\ngroup dummy type 1\n"
            + f"set group dummy diameter {D_NODE!r}\nset group dummy density 1000\n"
            + f"set group bead diameter {2 * rb!r}\nset group bead density 1000\n"
            + RAMP.format(ramp=0.005) + "fix dcap cap viscous 0.01\n" + bag_fix(tmp_path)
            + "fix nve skin nve\nfix dskin skin viscous 0.01\n"
            + f"fix push bead addforce {-fb!r} 0 0\nfix nveb bead nve/sphere\nfix db bead viscous 0.05\n"
            + THERMO.format(every=500) + "run 5000\n")
    run = run_deck(text)
    last = bk.thermo_table(run.log)[-1]
    assert last[1] < 1e-20
    assert last[3] == pytest.approx(fb, rel=1e-6)


# ---------------------------------------------------------------- a disc on a core node (septum glued to the core)
K_DISC = 3                        # core atom at x = 0.015 m: the septum's ring (ring 3 of 8 at L/8 = 0.005 m)
X_SEPTUM = float(CORE_X[K_DISC - 1])


def disc_bag_files(tmp_path):
    """The core bag with a rigid septum disc on core node K_DISC (bagkit.cylinder, septum_disc)."""
    core = np.column_stack([CORE_X, np.zeros(len(CORE_X)), np.zeros(len(CORE_X))])
    bag = bk.cylinder(R, L, N_THETA, 8, septum_ring=3, septum_disc=K_DISC)
    info = bk.write_bag(tmp_path, bag, RHO, T0, D_NODE, core=core)
    assert abs(bag.x[bag.tags("disc")[0] - bag.first_tag, 0] - X_SEPTUM) < 1e-15
    return bag, info


def disc_share(bag):
    """Vector area (m^2) the disc's nodes carry: sum over septum triangles of (disc nodes)/3 A n,
    A n = (x2 - x1) x (x3 - x1)/2 from the positions (an evaluation independent of the fix)."""
    is_disc = np.array([r.startswith("disc ") for r in bag.role])
    sep = np.array([k == "septum" for k in bag.kind])
    a, b, c = (bag.x[bag.tri[sep, k]] for k in range(3))
    an = 0.5 * np.cross(b - a, c - a)
    return (is_disc[bag.tri[sep]].sum(axis=1)[:, None] / 3.0 * an).sum(axis=0)


def test_disc_load_moves_to_its_core_node_exactly(tmp_path, run_deck):
    """run 0 at the reference (no elastic force): the chamber x < x_K (a region) at level 1, the
    other at 0, so the septum takes P (v_out - v_in) A n = -P A x; point loads on the disc (fix
    addforce before the bag fix), one of them off the axis so the disc has a moment with axial
    and normal parts; the tip cap is free (`tip_cap free`: a disc rides the core beside it). The core atoms are not integrated and feel nothing else, so their forces
    are the transfer alone: node K carries the disc's total force F (its pressure part -P x the
    area the disc's nodes carry, from the positions with numpy), K-1 and K+1 the couple -f, +f,
    whose moment about K, (x_{K+1} - x_K) x f + (x_{K-1} - x_K) x (-f), is the moment's normal
    part (t the centred tangent). Output [8] = t . pressure force. Tolerances: the pressure
    force 1e-9 relative, the balances 1e-10 (round-off of sums over ~150 triangles)."""
    bag, info = disc_bag_files(tmp_path)
    disc = info["ranges"]["disc"]
    one = disc[0]                   # an inner-ring node, off the axis
    F_all = np.array([0.0, 0.01, -0.004])
    F_one = np.array([0.003, 0.0, 0.02])
    region = f"region vac block -1 {X_SEPTUM!r} -1 1 -1 1 units box\n"
    text = (core_head(tmp_path, info) + region + f"group one id {one}\n"
            + f"fix push disc addforce {F_all[0]} {F_all[1]} {F_all[2]}\n"
            + f"fix poke one addforce {F_one[0]} {F_one[1]} {F_one[2]}\n"
            + bag_fix(tmp_path, pressure=P_VAC, level="0", extra="region vac level 1 core core tip_cap free")
            + "thermo_style custom step f_bag[8] f_bag[4]\nthermo_modify format float %.17g norm no\n"
            + DUMP.format(every=1) + "run 0\n")
    run = run_deck(text)
    frame = bk.last_frame(run.path("dump.bag"))["data"]
    row = bk.thermo_table(run.log)[-1]
    k = K_DISC - 1
    f_k, f_b, f_a = frame[k, 7:10], frame[k - 1, 7:10], frame[k + 1, 7:10]
    x_k, x_b, x_a = frame[k, 1:4], frame[k - 1, 1:4], frame[k + 1, 1:4]
    share = disc_share(bag)
    F_press = -P_VAC * share
    assert abs(F_press[0]) > 0.5 * P_VAC * math.pi * (0.5 * R) ** 2, "the disc carries its inner ring's area"
    is_disc = np.array([r.startswith("disc ") for r in bag.role])
    f_disc = np.tile(F_all, (is_disc.sum(), 1))
    f_disc[list(np.flatnonzero(is_disc)).index(one - bag.first_tag)] += F_one
    F_total = F_press + f_disc.sum(axis=0)
    r = bag.x[is_disc] - x_k
    M = np.cross(r, f_disc).sum(axis=0)  # the pressure's moment about K vanishes by symmetry (checked below)
    t = (x_a - x_b) / np.linalg.norm(x_a - x_b)
    M_perp = M - t * (t @ M)
    scale = np.abs(F_total).max()
    assert np.abs(f_k - F_total).max() < 1e-9 * scale
    assert row[1] == pytest.approx(t @ F_press, rel=1e-9)
    assert np.abs(f_a + f_b).max() < 1e-10 * scale                       # the couple: no net force
    assert np.abs(np.cross(x_a - x_k, f_a) + np.cross(x_b - x_k, f_b) - M_perp).max() < 1e-10 * np.abs(M).max()
    assert abs(t @ M) > 1e-3 * np.abs(M).max() and np.abs(M_perp).max() > 1e-3 * np.abs(M).max()
    assert np.abs(frame[[0, len(CORE_X) - 1], 7:10]).max() == 0.0        # the clamp and the tip get nothing
    assert np.abs(frame[len(CORE_X):, 7:10][is_disc]).max() == 0.0       # the disc keeps no force
    assert row[2] == len(bag.tri) - 3 * N_THETA  # rigid (no skin node): the base's, the cap's and the disc's fans


def disc_run_deck(tmp_path, info, start, processors="", steps=400):
    """Inflation (P < 0, level v_ramp; the chamber beyond the septum at half of it) of the disc bag
    with its cap and the disc on the core (chain/kelvinvoigt, node 1 clamped), damped skin. `start`:
    read_data (writes restart.200) or a restart file (its last 200 steps)."""
    body = ("variable half equal 0.5*v_ramp\n"
            f"region far block {X_SEPTUM!r} 1 -1 1 -1 1 units box\n"
            + RAMP.format(ramp=0.002)
            + bag_fix(tmp_path, extra="region far level v_half core core")
            + f"fix chain core chain/kelvinvoigt kbond 2000 cbond 0.05 rest {float(CORE_X[1])!r}\n"
            + "fix nve skin nve\nfix dskin skin viscous 0.005\nfix nvec free_core nve\n"
            + "fix resume all restart/verlet every 200\n")
    thermo = THERMO.replace("f_bag[7]", "f_bag[7] f_bag[8]")
    if start == "data":
        return (core_head(tmp_path, info, processors) + body + "restart 200 restart.*\n"
                + DUMP.format(every=steps) + thermo.format(every=100) + f"run {steps}\n")
    head = ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\nnewton off\n"
            f"communicate single vel yes\nread_restart {start}\nneighbor 0.001 bin\n"
            f"neigh_modify delay 0 exclude type 4 4\ntimestep {DT:.17g}\n")
    return head + body + DUMP.format(every=400) + thermo.format(every=100) + "run 200\n"


@pytest.mark.mpi
def test_disc_one_and_two_ranks_agree(tmp_path, run_deck):
    """The disc bag inflating for 300 steps (its septum pushed by half the pressure): processors 1 2 1
    splits along y, so the disc's nodes lie on both ranks, the core on one: positions agree with one
    rank's to 1e-10 m (only the order of the bodies' sums differs)."""
    _, info = disc_bag_files(tmp_path)
    runs = [run_deck(disc_run_deck(tmp_path, info, "data", procs, steps=300), np=np_)
            for np_, procs in ((1, ""), (2, "processors 1 2 1"))]
    assert "1 by 2 by 1" in runs[1].log
    a = bk.last_frame(runs[0].path("dump.bag"))["data"]
    b = bk.last_frame(runs[1].path("dump.bag"))["data"]
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-10
    assert np.abs(a[K_DISC - 1, 4:7]).max() > 1e-4, "the disc's node moves"


def test_disc_restart_continues_the_run(tmp_path, run_deck):
    """The disc bag: 400 steps straight against 200 + write/read restart + 200 (the restart file
    carries the bodies' keys and reference frames). Positions agree to 1e-12 m, the pressure work
    to 1e-9 relative (as the cap's restart test). A mesh whose disc rides another core node is
    refused by the restart (the rigid body's key differs)."""
    _, info = disc_bag_files(tmp_path)
    straight = run_deck(disc_run_deck(tmp_path, info, "data"))
    resumed = run_deck(disc_run_deck(tmp_path, info, str(straight.path("restart.200"))))
    a = bk.last_frame(straight.path("dump.bag"))["data"]
    b = bk.last_frame(resumed.path("dump.bag"))["data"]
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-12
    assert np.abs(a[K_DISC - 1, 4:7]).max() > 1e-4, "the disc's node moves"
    wa, wb = bk.thermo_table(straight.log)[-1][5], bk.thermo_table(resumed.log)[-1][5]
    assert wb == pytest.approx(wa, rel=1e-9)
    mesh = tmp_path / "bag.mesh"
    mesh.write_text(mesh.read_text().replace(f" disc {K_DISC}\n", f" disc {K_DISC + 1}\n"))
    wrong = run_deck(disc_run_deck(tmp_path, info, str(straight.path("restart.200"))), expect_ok=False)
    assert f"the restart file's rigid body 2 is carried by disc {K_DISC}" in wrong.error
    assert f"by disc {K_DISC + 1}" in wrong.error


def test_disc_errors(tmp_path, run_deck):
    """A disc whose K is not a core atom, K the core's first atom, and a disc with no `core`
    keyword are refused, naming the mesh's line and K."""
    _, info = disc_bag_files(tmp_path)
    mesh = tmp_path / "bag.mesh"
    good = mesh.read_text()
    line = good.splitlines().index(f"{info['ranges']['disc'][0]} disc {K_DISC}") + 1
    base = core_head(tmp_path, info) + RAMP.format(ramp=0.01)
    run = run_deck(base + bag_fix(tmp_path, extra="tip_cap free") + "run 0\n", expect_ok=False)
    assert f"bag.mesh:{line}: a node of role 'disc {K_DISC}' needs keyword 'core CORE_GROUP'" in run.error
    stray = info["ranges"]["skin"][0]  # a bag node: an atom outside the core group
    mesh.write_text(good.replace(f" disc {K_DISC}\n", f" disc {stray}\n"))
    run = run_deck(base + bag_fix(tmp_path, extra="core core") + "run 0\n", expect_ok=False)
    assert f"bag.mesh:{line}: disc {stray}: atom {stray} is not in the core group 'core'" in run.error
    mesh.write_text(good.replace(f" disc {K_DISC}\n", " disc 1\n"))
    run = run_deck(base + bag_fix(tmp_path, extra="core core") + "run 0\n", expect_ok=False)
    assert f"bag.mesh:{line}: disc 1: atom 1 is the core's first atom" in run.error
    mesh.write_text(good.replace(f" disc {K_DISC}\n", " disc x\n"))
    run = run_deck(base + bag_fix(tmp_path, extra="core core") + "run 0\n", expect_ok=False)
    assert f"bag.mesh:{line}: expected 'TAG ROLE'" in run.error

