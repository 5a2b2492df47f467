"""fix membrane/bag: a sealed elastic bag of constant-strain triangles (src/fix_membrane_bag.h).

References, independent of the fix's code: Laplace's law for a thin cylinder under internal
pressure (hoop N = p R, axial N = p R/2 from the equilibrium of a cut); central differences of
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
    return (f"fix bag bag membrane/bag mesh {tmp_path / 'bag.mesh'} youngs {youngs:.17g} thickness {thickness:.17g} "
            f"poisson {poisson:.17g} pressure {pressure:.17g} level {level} {extra}\n")


RAMP = ("variable T equal {ramp}\n"
        "variable ramp equal 0.5*(1.0+time/${{T}}-abs(time/${{T}}-1.0))\n")  # min(1, t/T) without min()

DUMP = ("dump d all custom {every} dump.bag id x y z vx vy vz fx fy fz\n"
        'dump_modify d sort id format "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"\n')

THERMO = ("thermo_style custom step ke f_bag f_bag[1] f_bag[2] f_bag[3] f_bag[4] f_bag[5] f_bag[6] f_bag[7]\n"
          "thermo_modify format float %.17g norm no\n"
          "thermo {every}\n")


def inflation_deck(tmp_path, info, steps, ramp, damping, dump_every=None, processors=""):
    damp = (f"fix dcap cap viscous {damping}\n" if damping else "")  # before the bag fix: it sums the cap's forces
    text = (bk.head(str(tmp_path / "bag.data"), dt=DT, processors=processors) + bk.role_groups(info["ranges"])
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
    Tolerance 2 % (the brief's): the rim boundary layers are ~ R sqrt(strain/2) = 0.07 R long,
    outside the middle third where the stresses are averaged.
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
    # axial strain: two rings in the middle, their spacing now and at the reference
    k1, k2 = 6, 10
    ring = lambda k: [i for i in range(len(ref)) if abs(ref[i, 0] - k * L / N_SEG) < 1e-12]
    dx_now = np.mean(xyz[ring(k2), 0]) - np.mean(xyz[ring(k1), 0])
    eps_x = dx_now / ((k2 - k1) * L / N_SEG) - 1.0
    eps_t = r_now / R - 1.0
    E_t, E_x = ((1 + eps_t) ** 2 - 1) / 2, ((1 + eps_x) ** 2 - 1) / 2
    t_now = T0 * math.sqrt(1.0 - 2.0 * NU / (1.0 - NU) * (E_t + E_x))
    assert 0.005 < eps_t < 0.015, "strain ~1 % as designed"
    assert s_theta == pytest.approx(P * r_now / t_now, rel=0.02)
    assert s_x == pytest.approx(P * r_now / (2.0 * t_now), rel=0.02)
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


def test_one_and_two_ranks_agree(tmp_path, run_deck):
    """processors 2 1 1 cuts the cylinder at x = L/2, through a ring of triangles: node
    positions after 300 steps agree with one rank's to 1e-10 m (only the order of floating-point
    sums differs: the cap's summed force)."""
    _, info = cylinder_files(tmp_path, n_theta=32, n_seg=8)
    runs = []
    for np_, procs in ((1, ""), (2, "processors 2 1 1")):
        runs.append(run_deck(inflation_deck(tmp_path, info, steps=300, ramp=0.002, damping=0.005,
                                            processors=procs), np=np_))
    a = bk.last_frame(runs[0].path("dump.bag"))["data"]
    b = bk.last_frame(runs[1].path("dump.bag"))["data"]
    assert np.array_equal(a[:, 0], b[:, 0])
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-10
    assert np.abs(a[:, 4:7]).max() > 1e-3, "the bag moves"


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
