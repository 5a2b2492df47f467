"""fix chain/kelvinvoigt: the bending dashpot's magnitude, its set-up errors and warning, and
its damped and broken paths on 2 MPI ranks.

References: a numpy finite-difference Jacobian of the discrete curvature binormal
kb = 2 e x f / (|e||f| + e.f) (Bergou et al. 2008, docs/model.md) for the Rayleigh function
R = sum (cbend / lsum) |d(kb)/dt|^2; the velocity Verlet stability limit
dt_crit = 2 (sqrt(1 + z^2) - z) / w (docs/verification.md) with the chain's zig-zag
frequency w^2 = (4 k + 16 EI / dx^3) / m; decomposition independence.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from postproc import read_dump
from postproc.log import column, read_log

from deckkit import atoms, header, thermo

pytestmark = pytest.mark.liggghts

RADIUS, DENSITY = 0.002, 1000.0
MASS = DENSITY * 4.0 / 3.0 * math.pi * RADIUS**3


def chain_header(box=(-0.1, 0.1, -0.1, 0.1, -0.1, 0.1), processors="", periodic="f f f", vel=True) -> str:
    text = header(box=box, sort=False, neighbor=0.001, processors=processors, periodic=periodic) + "pair_style none\n"
    return text if vel else text.replace("communicate single vel yes", "communicate single vel no")


def bent_chain(n=5, dx=0.01, seed=3):
    rng = np.random.default_rng(seed)
    s = np.arange(n) * dx
    return np.column_stack([s, 0.003 * np.sin(50 * s), 0.002 * np.cos(40 * s)]) + 2e-4 * rng.standard_normal((n, 3))


# ------------------------------------------------------------ bending dashpot magnitude

def curvature_binormals(x: np.ndarray) -> np.ndarray:
    """kb at every interior node, straight from the definition (no derivative formulas)."""
    e, f = x[1:-1] - x[:-2], x[2:] - x[1:-1]
    chi = np.linalg.norm(e, axis=1) * np.linalg.norm(f, axis=1) + (e * f).sum(axis=1)
    return 2.0 * np.cross(e, f) / chi[:, None]


def fd_jacobian(x: np.ndarray, h: float = 1e-7) -> np.ndarray:
    """d kb / d x by central differences: (n-2, 3, n, 3)."""
    n = len(x)
    jac = np.zeros((n - 2, 3, n, 3))
    for i in range(n):
        for d in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, d] += h
            xm[i, d] -= h
            jac[:, :, i, d] = (curvature_binormals(xp) - curvature_binormals(xm)) / (2 * h)
    return jac


def test_bending_dashpot_force_and_dissipation_match_the_rayleigh_function(run_deck):
    # A bent 5-node chain with random node velocities, `run 0` twice: with cbend c and with
    # cbend 0 (same positions, velocities, EI): the difference is the dashpot force F_d. The
    # reference, from the definition of kb alone: J = d kb/dx (numpy central differences,
    # h = 1e-7 m on 1 cm edges: truncation (h/dx)^2 ~ 1e-10, round-off 1e-16 |kb| / h ~ 1e-9
    # relative), kb' = J v, R = sum_b (c / lsum) |kb'_b|^2, lsum = 2 rest,
    #   F_d = -dR/dv = -sum_b (2 c / lsum) J_b^T J_b v   and   -F_d . v = 2 R (dissipated power).
    # Tolerance 1e-7 of max |F_d| (and relative on the power): far above the reference's error,
    # far below any wrong factor (2, lsum vs rest) or a missing term of kb'.
    x = bent_chain()
    n, rest, c, EI = len(x), 0.01, 3e-7, 2e-5
    rng = np.random.default_rng(4)
    v = 0.05 * rng.standard_normal((n, 3))
    forces = []
    for cbend in (c, 0.0):
        deck = (chain_header() + atoms(1, x) + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"
                + "".join(f"set atom {i + 1} vx {vi[0]:.17g} vy {vi[1]:.17g} vz {vi[2]:.17g}\n"
                          for i, vi in enumerate(v))
                + f"fix core all chain/kelvinvoigt kbond 100 cbond 0 bend {EI} cbend {cbend} rest {rest}\n"
                + "dump f all custom 1 dump.f id fx fy fz\n"
                + 'dump_modify f sort id format "%d %.17g %.17g %.17g"\n'
                + "run 0\n")
        traj = read_dump(run_deck(deck).path("dump.f"))
        forces.append(np.stack([traj[k][-1] for k in ("fx", "fy", "fz")], axis=-1))
    f_damp = forces[0] - forces[1]
    jac = fd_jacobian(x).reshape(n - 2, 3, 3 * n)
    kbdot = jac @ v.reshape(-1)  # (n-2, 3)
    lsum = 2 * rest
    rayleigh = (c / lsum) * (kbdot**2).sum()
    ref = -(2 * c / lsum) * np.einsum("bkj,bk->j", jac, kbdot).reshape(n, 3)
    assert np.abs(f_damp).max() > 1e3 * np.abs(forces[1]).max() * 1e-16  # the dashpot is not round-off
    assert np.abs(f_damp - ref).max() < 1e-7 * np.abs(ref).max()
    assert -(f_damp * v).sum() == pytest.approx(2 * rayleigh, rel=1e-7)
    assert np.abs(f_damp.sum(axis=0)).max() < 1e-9 * np.abs(ref).max()  # internal: no net force


# ------------------------------------------------------------ errors and warning

def data_file(ids, xs) -> str:
    rows = "".join(f"{i} 1 {2 * RADIUS} {DENSITY} {x:.17g} 0 0\n" for i, x in zip(ids, xs))
    return (f"LIGGGHTS data\n\n{len(ids)} atoms\n1 atom types\n-0.1 0.1 xlo xhi\n-0.1 0.1 ylo yhi\n"
            f"-0.1 0.1 zlo zhi\n\nAtoms\n\n{rows}")


CHAIN3 = atoms(1, [(0, 0, 0), (0.01, 0, 0), (0.02, 0, 0)]) + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"

ERRORS = {
    "cbend_without_bend": (chain_header() + CHAIN3 + "fix core all chain/kelvinvoigt kbond 1 cbond 0 cbend 1e-6\nrun 0\n",
                           "Fix chain/kelvinvoigt: cbend needs bending on ('bend EI' with EI > 0)"),
    "damping_periodic_without_ghost_velocities": (
        chain_header(periodic="p f f", vel=False) + CHAIN3 + "fix core all chain/kelvinvoigt kbond 1 cbond 0.1\nrun 0\n",
        "Fix chain/kelvinvoigt: damping needs ghost velocities ('communicate single vel yes')"),
    "bend_damping_periodic_without_ghost_velocities": (
        chain_header(periodic="p f f", vel=False) + CHAIN3
        + "fix core all chain/kelvinvoigt kbond 1 cbond 0 bend 1e-5 cbend 1e-8\nrun 0\n",
        "Fix chain/kelvinvoigt: damping needs ghost velocities ('communicate single vel yes')"),
    "coincident_atoms": (chain_header() + atoms(1, [(0, 0, 0), (0.01, 0, 0), (0.01, 0, 0)])
                         + "fix core all chain/kelvinvoigt kbond 1 cbond 0\nrun 0\n",
                         "Fix chain/kelvinvoigt: atoms ID 2 and 3 sit at the same position"),
    "atom_lost_between_runs": (chain_header() + CHAIN3 + "fix core all chain/kelvinvoigt kbond 1 cbond 0\nrun 0\n"
                               + "group gone id 3\ndelete_atoms group gone\nrun 0\n",
                               "Fix chain/kelvinvoigt: chain broken: the group has 2 atoms, the chain had 3"),
}


@pytest.mark.parametrize("name", sorted(ERRORS))
def test_setup_errors_name_the_culprit(run_deck, name):
    deck, message = ERRORS[name]
    run = run_deck(deck, expect_ok=False)
    assert run.returncode != 0
    assert message in run.error, run.error


def test_duplicate_atom_ids_are_refused(run_deck, tmp_path):
    # A data file with ID 2 twice (LIGGGHTS 3.8 reads it without complaint): the chain names the ID.
    deck = ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\nnewton off\n"
            "communicate single vel yes\nread_data " + str(tmp_path / "chain.data") + "\npair_style none\n"
            "fix core all chain/kelvinvoigt kbond 1 cbond 0\nrun 0\n")
    (tmp_path / "chain.data").write_text(data_file([1, 2, 2], [0.0, 0.01, 0.02]))
    run = run_deck(deck, expect_ok=False)
    assert "Fix chain/kelvinvoigt: atom ID 2 appears twice in the group: IDs must be unique" in run.error, run.error


@pytest.mark.mpi
def test_damping_without_ghost_velocities_is_refused_on_two_ranks(run_deck):
    deck = (chain_header(processors="processors 2 1 1", vel=False)
            + atoms(1, [(-0.015, 0, 0), (-0.005, 0, 0), (0.005, 0, 0), (0.015, 0, 0)])
            + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"
            + "fix core all chain/kelvinvoigt kbond 1 cbond 0.1\nrun 0\n")
    run = run_deck(deck, np=2, expect_ok=False)
    assert "Fix chain/kelvinvoigt: damping needs ghost velocities ('communicate single vel yes')" in run.error
    assert run_deck(deck.replace("communicate single vel no", "communicate single vel yes"), np=2).returncode == 0


def chain_dt_crit(k, c, EI, cb, dx, m) -> float:
    """Zig-zag mode of the chain: w^2 = (4 k + 16 EI / dx^3) / m, damping 2 z w m = 4 c + 16 cb / dx^3."""
    w = math.sqrt((4 * k + 16 * EI / dx**3) / m)
    zeta = (4 * c + 16 * cb / dx**3) / (2 * m * w)
    return 2 * (math.sqrt(1 + zeta**2) - zeta) / w


@pytest.mark.parametrize("factor", [1.01, 0.99])
def test_time_step_warning_states_the_chain_limit(run_deck, factor):
    # The chain only warns (a deck may hold the light nodes): above dt_crit the log carries
    # "time step X s exceeds the chain's stability limit Y s" with Y the formula's value
    # printed with %g (6 significant digits: the string must equal the formula's %g, i.e. a
    # relative error below 5e-6); just below dt_crit there is no warning.
    k, c, EI, cb, dx = 200.0, 0.01, 2e-5, 1e-8, 0.01
    dt_crit = chain_dt_crit(k, c, EI, cb, dx, MASS)
    deck = (chain_header() + atoms(1, [(i * dx, 0, 0) for i in range(4)])
            + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"
            + f"fix core all chain/kelvinvoigt kbond {k} cbond {c} bend {EI} cbend {cb}\n"
            + f"fix integ all nve\ntimestep {factor * dt_crit:.17g}\nrun 0\n")
    run = run_deck(deck)
    found = re.findall(r"WARNING: Fix chain/kelvinvoigt: time step (\S+) s exceeds the chain's stability limit (\S+) s",
                       run.log)
    if factor < 1:
        assert not found, found
        return
    assert found, run.log[-1500:]
    dt_text, limit_text = found[0]
    assert limit_text == f"{dt_crit:g}"
    assert float(limit_text) == pytest.approx(dt_crit, rel=5e-6)
    assert float(dt_text) == pytest.approx(factor * dt_crit, rel=5e-6)


# ------------------------------------------------------------ 2 ranks

def damped_chain_deck(cbond: float, cbend: float, processors: str, steps=3000) -> str:
    # 21 free nodes bent out of line, split at x = 0.1 m by `processors 2 1 1`: bonds and
    # bending triples with damping cross the ranks (ghost velocities in use). The ghost
    # cutoff is given (0.05 m, five bonds): see test_ghost_shell_reaches_two_bonds_on_two_ranks.
    n, dx = 21, 0.01
    s = np.arange(n) * dx
    x = np.column_stack([s, 0.01 * np.sin(30 * s), 0.006 * np.cos(25 * s)])
    return (chain_header(box=(-0.02, 0.22, -0.06, 0.06, -0.06, 0.06), processors=processors)
            .replace("communicate single vel yes", "communicate single vel yes cutoff 0.05")
            + atoms(1, x) + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"
            + "velocity all set 0 0.05 0 sum no units box\nset atom 1 vy -0.3\nset atom 21 vz 0.2\n"
            + f"fix core all chain/kelvinvoigt kbond 150 cbond {cbond} bend 2e-5 cbend {cbend} rest 0.0102\n"
            + "fix integ all nve\ntimestep 2e-5\n"
            + "variable etot equal ke+f_core\n" + thermo("ke", "v_etot", every=500)
            + "dump d all custom 500 dump.chain id x y z vx vy vz\n"
            + 'dump_modify d sort id format "%d' + " %.17g" * 6 + '"\n'
            + f"run {steps}\n")


@pytest.mark.mpi
def test_damped_chain_same_on_one_and_two_ranks(run_deck):
    # cbond and cbend read the neighbours' velocities, on a rank boundary those of ghosts:
    # 1 and 2 ranks must give the same trajectory to round-off (1e-10 m), while the dashpots
    # change the trajectory by far more than that (the undamped run differs by > 1e-5 m) and
    # remove energy (E_end < 0.9 E_0).
    one = run_deck(damped_chain_deck(0.02, 1e-7, ""))
    two = run_deck(damped_chain_deck(0.02, 1e-7, "processors 2 1 1"), np=2)
    free = run_deck(damped_chain_deck(0.0, 0.0, ""))
    a, b, u = (read_dump(r.path("dump.chain")) for r in (one, two, free))
    assert np.abs(a.positions - b.positions).max() < 1e-10
    assert np.abs(a.positions - u.positions).max() > 1e-5
    assert (a.positions[-1, :, 0] > 0.1).any() and (a.positions[-1, :, 0] < 0.1).any()
    e = column(read_log(one.log_path)[-1], "v_etot").to_numpy()
    assert e[-1] < 0.9 * e[0]


@pytest.mark.mpi
def test_chain_broken_stop_is_collective_on_two_ranks(run_deck):
    # Atom 4 (owned by the right rank) flies out of the box; `thermo_modify lost ignore` drops it.
    # The check at re-neighbouring is collective (error->all): the message must reach the log,
    # naming the missing atom and its bonded neighbour.
    deck = (chain_header(box=(-0.05, 0.05, -0.05, 0.05, -0.05, 0.05), processors="processors 2 1 1")
            + atoms(1, [(-0.015, 0, 0), (-0.005, 0, 0), (0.005, 0, 0), (0.015, 0, 0)])
            + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"
            + "fix core all chain/kelvinvoigt kbond 1e-6 cbond 0\n"
            + "set atom 4 vx 50\nfix integ all nve\ntimestep 1e-4\n"
            + "thermo_modify lost ignore\nthermo 10\nrun 100\n")
    run = run_deck(deck, np=2, expect_ok=False)
    assert run.returncode != 0
    assert re.search(r"^ERROR: jamrod-status: failed Fix chain/kelvinvoigt: chain broken at step \d+: atom ID 4, "
                     r"bonded to atom ID 3, is missing", run.log, re.M), run.log[-1500:]


@pytest.mark.mpi
def test_ghost_shell_reaches_two_bonds_on_two_ranks(run_deck):
    # A straight 21-node chain (1 cm bonds, bending on: a triple reaches two bonds, 2 cm) split at
    # x = 0.1 m, no pair style and no user ghost cutoff: the chain fix's own ghost request must
    # bring every partner of an owned node; `run 0` must pass.
    deck = (chain_header(box=(-0.02, 0.22, -0.06, 0.06, -0.06, 0.06), processors="processors 2 1 1")
            + atoms(1, [(0.01 * k, 0, 0) for k in range(21)])
            + "set type 1 diameter 0.0002 density 1000\n"
            + "fix core all chain/kelvinvoigt kbond 150 cbond 0 bend 2e-5\nrun 0\n")
    run = run_deck(deck, np=2, expect_ok=False)
    assert run.returncode == 0, run.error
