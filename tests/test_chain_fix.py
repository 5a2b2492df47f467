"""fix chain/kelvinvoigt against independent references, run through the real launcher.

References: the discrete free-free chain's normal modes; finite differences
of the fix's own reported energy; energy conservation of velocity Verlet
(docs/verification.md, "Conservation"); linear cantilever theory and the tip-load
elastica table (docs/verification.md, "Linear cantilever", "Tip-load elastica");
decomposition independence.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from postproc import geometry
from postproc.log import column, read_log

from deckkit import atom, atoms, crossings, header, thermo

pytestmark = pytest.mark.liggghts


def chain_header(box=(-0.3, 0.3, -0.3, 0.3, -0.3, 0.3)) -> str:
    # No pair style: nothing but the chain acts; sort off keeps the atom order.
    return header(box=box, sort=False, neighbor=0.001) + "pair_style none\n"


def values(log_text: str, tag: str) -> list[list[float]]:
    """Numbers of the `print "TAG ..."` lines of a log, in order."""
    rows = []
    for line in log_text.splitlines():
        if line.startswith(tag + " "):
            rows.append([float(v) for v in line.split()[1:]])
    return rows


# ---------------------------------------------------------------- axial modes

N_MODE, K_MODE, DX_MODE = 10, 100.0, 0.01
R_MODE, RHO_MODE = 0.002, 1000.0


def mode_run(run_deck, cbond: float, amplitude=2e-4, periods=20, steps_per_period=400):
    """Free-free chain started in its first axial mode u_j = A cos(pi (j + 1/2) / N)."""
    m = RHO_MODE * 4 / 3 * math.pi * R_MODE**3
    omega = 2 * math.sqrt(K_MODE / m) * math.sin(math.pi / (2 * N_MODE))
    dt = 2 * math.pi / omega / steps_per_period
    j = np.arange(N_MODE)
    x = j * DX_MODE + amplitude * np.cos(math.pi * (j + 0.5) / N_MODE)
    deck = (chain_header()
            + atoms(1, [(xi, 0, 0) for xi in x])
            + f"set type 1 diameter {2 * R_MODE} density {RHO_MODE}\n"
            + f"fix core all chain/kelvinvoigt kbond {K_MODE} cbond {cbond} rest {DX_MODE}\n"
            + "fix integ all nve\n"
            + f"timestep {dt:.17g}\n"
            + "variable u equal x[1]\n"
            + thermo("time", "v_u", "ke", "f_core", every=4)
            + f"run {periods * steps_per_period}\n")
    run = run_deck(deck)
    table = read_log(run.log_path)[-1]
    return omega, m, table["Time"].to_numpy(), column(table, "v_u").to_numpy()


def test_axial_mode_frequency_matches_discrete_chain(run_deck):
    # omega_1 = 2 sqrt(k/m) sin(pi / 2N) exactly for the discrete chain; velocity
    # Verlet shifts it by (omega dt)^2 / 24 ~ 1e-5 at 400 steps per period: tolerance 1e-4.
    omega, _, t, u = mode_run(run_deck, cbond=0.0)
    zeros = crossings(t, u - u.mean())
    period = 2 * np.mean(np.diff(zeros))
    assert 2 * math.pi / period == pytest.approx(omega, rel=1e-4)


def test_axial_mode_damped_decay_rate(run_deck):
    # Bond dashpots make C = (c/k) K, so mode n decays with zeta_n = c omega_n / (2k):
    # amplitude ~ exp(-zeta omega t), frequency omega sqrt(1 - zeta^2). Peak picking on
    # a sampled signal: tolerance 1% on the decay rate.
    m = RHO_MODE * 4 / 3 * math.pi * R_MODE**3
    omega0 = 2 * math.sqrt(K_MODE / m) * math.sin(math.pi / (2 * N_MODE))
    zeta = 0.02
    cbond = 2 * zeta * K_MODE / omega0
    _, _, t, u = mode_run(run_deck, cbond=cbond)
    # Node 0's equilibrium is x = 0 (the centre of mass stays put): u itself oscillates about 0.
    d = u
    peaks = [i for i in range(1, len(d) - 1) if d[i] > d[i - 1] and d[i] >= d[i + 1] and d[i] > 0]
    tp, ap = t[peaks], d[peaks]
    rate = -np.polyfit(tp, np.log(ap), 1)[0]
    assert rate == pytest.approx(zeta * omega0, rel=1e-2)
    zeros = crossings(t, d)
    assert math.pi / np.mean(np.diff(zeros)) == pytest.approx(omega0 * math.sqrt(1 - zeta**2), rel=1e-3)


# ------------------------------------------------------------ energy gradient

def bent_chain(n=6, seed=3):
    rng = np.random.default_rng(seed)
    s = np.arange(n) * 0.01
    return np.column_stack([s, 0.002 * np.sin(60 * s), 0.0015 * np.cos(45 * s)]) + 3e-4 * rng.standard_normal((n, 3))


def test_forces_are_minus_energy_gradient(run_deck):
    # -dE/dx by central differences of the fix's own reported energy, h = 1e-7 m:
    # truncation O(h^2) and round-off (1e-16 E / h) are both below 1e-6 of max |F|.
    x = bent_chain()
    n, h = len(x), 1e-7
    lines = [chain_header(), atoms(1, x), "set type 1 diameter 0.004 density 1000\n",
             # rest 0.0095 != the spacing, so stretching contributes too
             "fix core all chain/kelvinvoigt kbond 150 cbond 0 bend 2e-4 rest 0.0095\n",
             "variable e equal f_core\n"]
    for i in range(1, n + 1):
        lines.append(f"variable fx{i} equal fx[{i}]\nvariable fy{i} equal fy[{i}]\nvariable fz{i} equal fz[{i}]\n")
    lines.append("run 0\n")
    for i in range(1, n + 1):
        lines.append(f'print "F {i} ${{fx{i}}} ${{fy{i}}} ${{fz{i}}}"\n')
    for i in range(n):
        for d, name in enumerate("xyz"):
            for sign in (+1, -1):
                lines.append(f"set atom {i + 1} {name} {x[i, d] + sign * h:.17g}\nrun 0\n"
                             f'print "E {i} {d} {sign} ${{e}}"\n')
            lines.append(f"set atom {i + 1} {name} {x[i, d]:.17g}\n")
    run = run_deck("".join(lines))
    forces = np.array(values(run.log, "F"))[:, 1:]
    energies = {(int(a), int(b), int(c)): e for a, b, c, e in values(run.log, "E")}
    fd = np.array([[-(energies[(i, d, 1)] - energies[(i, d, -1)]) / (2 * h) for d in range(3)] for i in range(n)])
    assert np.abs(forces - fd).max() < 1e-6 * np.abs(forces).max()


def test_reported_energies_match_python_geometry(run_deck):
    # Second implementation: postproc.geometry computes the same stretch and bend
    # energies from the positions (round-off only: rtol 1e-12).
    x = bent_chain(n=8, seed=5)
    run = run_deck(chain_header() + atoms(1, x) + "set type 1 diameter 0.004 density 1000\n"
                   + "fix core all chain/kelvinvoigt kbond 150 cbond 0 bend 2e-4 rest 0.0095\n"
                   + "variable s equal f_core[1]\nvariable b equal f_core[2]\nvariable t equal f_core\n"
                   + 'run 0\nprint "EN ${s} ${b} ${t}"\n')
    (s, b, t), = values(run.log, "EN")
    rest = np.full(len(x) - 1, 0.0095)
    assert s == pytest.approx(geometry.stretch_energy(x, 150.0, rest), rel=1e-12)
    assert b == pytest.approx(geometry.bend_energy(x, 2e-4, rest), rel=1e-12)
    assert t == pytest.approx(s + b, rel=1e-14)


# ------------------------------------------------------------ conservation

def free_bent_chain_deck(cbond: float, cbend: float, steps: int) -> str:
    x = bent_chain(n=12, seed=7)
    return (chain_header() + atoms(1, x) + "set type 1 diameter 0.004 density 1000\n"
            + f"fix core all chain/kelvinvoigt kbond 150 cbond {cbond} bend 2e-5 cbend {cbend} rest 0.0098\n"
            + "fix integ all nve\n"
            + "timestep 2e-5\n"
            + "variable etot equal ke+f_core\n"
            + thermo("time", "ke", "f_core", "v_etot", every=20)
            + f"run {steps}\n")


def test_undamped_energy_bounded_without_drift(run_deck):
    # Velocity Verlet: |dE|/E0 ~ (omega dt)^2 / 4, bounded, no secular drift
    # (docs/verification.md, "Conservation"). omega_max dt ~ 0.15 here: bound 1e-2; drift over the
    # run (fitted slope x duration) below 1e-3 E0. 100k steps ~ 300 axial periods.
    run = run_deck(free_bent_chain_deck(0.0, 0.0, 100000))
    e = column(read_log(run.log_path)[-1], "v_etot").to_numpy()
    t = read_log(run.log_path)[-1]["Time"].to_numpy()
    e0 = e[0]
    assert np.abs(e - e0).max() < 1e-2 * e0
    slope = np.polyfit(t, e, 1)[0]
    assert abs(slope * t[-1]) < 1e-3 * e0


def test_damped_energy_never_increases(run_deck):
    # With dashpots (axial and bending) the total energy only decreases; the
    # sampled values may wiggle by the integrator's O(dt^2) shadow term, measured
    # above as < 1e-2 E0 at its peak, so allow 1e-4 E0 between samples.
    run = run_deck(free_bent_chain_deck(0.02, 1e-7, 50000))
    e = column(read_log(run.log_path)[-1], "v_etot").to_numpy()
    assert np.diff(e).max() < 1e-4 * e[0]
    assert e[-1] < 0.5 * e[0]


# ------------------------------------------------------------ cantilever

def cantilever_deck(n: int, length: float, EI: float, EA: float, tip_force: float,
                    duration: float, dt: float = 4e-6, procs: str = "", dump: str = "") -> str:
    """Nodes 1 and 2 held: the clamp sits mid-way between them (docs/model.md, "Clamp"), so the
    nodes are placed with spacing length / (n - 1.5) from x = 0."""
    dx = length / (n - 1.5)
    radius, density = 0.002, 1000.0
    m = density * 4 / 3 * math.pi * radius**3
    lam = m / dx
    omega1 = 3.516 * math.sqrt(EI / (lam * length**4))
    gamma = 2 * omega1 * m  # critical viscous damping of mode 1 (equilibrium unchanged)
    return (header(box=(-0.05, length + 0.05, -length - 0.05, 0.05, -0.05, 0.05), sort=False, neighbor=0.001,
                   processors=procs)
            + "pair_style none\n"
            + "".join(atom(1, k * dx) for k in range(n))
            + f"set type 1 diameter {2 * radius} density {density}\n"
            + f"group clamp id 1 2\ngroup free subtract all clamp\ngroup tip id {n}\n"
            + f"fix core all chain/kelvinvoigt kbond {EA / dx:.17g} cbond 0 bend {EI:.17g}\n"
            + f"fix load tip addforce 0 {-tip_force:.17g} 0\n"
            + f"fix damp free viscous {gamma:.17g}\n"
            + "fix integ free nve\n"
            + f"timestep {dt}\n"
            + f"variable tx equal x[{n}]\nvariable ty equal y[{n}]\n"
            + dump
            + thermo("time", "ke", "v_tx", "v_ty", every=2000)
            + f"run {int(round(duration / dt))}\n"
            + 'print "TIP ${tx} ${ty}"\n'), dx


def test_cantilever_small_load_matches_linear_theory(run_deck):
    # alpha = P L^2 / EI = 0.03: the geometric nonlinearity changes the tip
    # deflection by ~ 1e-4 and the N = 41 discretisation by ~ 1e-4 (Newton solver
    # study): tolerance 0.5% on P L^3 / (3 EI).
    n, length, EI = 41, 0.2, 1e-3
    P = 0.03 * EI / length**2
    deck, dx = cantilever_deck(n, length, EI, EA=1000.0, tip_force=P, duration=1.0)
    run = run_deck(deck)
    (tx, ty), = values(run.log, "TIP")
    assert -ty == pytest.approx(P * length**3 / (3 * EI), rel=5e-3)
    assert read_log(run.log_path)[-1]["KinEng"].iloc[-1] < 1e-12


def test_cantilever_large_deflection_matches_elastica(run_deck):
    # Tip-load elastica, alpha = 3 (docs/verification.md, "Tip-load elastica"): delta_v / L =
    # 0.60325 and (L - x) / L = 0.25442. Axial strain P/EA ~ 1e-4 and N = 41 keep the
    # model error near 1e-3: tolerance 0.5%.
    n, length, EI = 41, 0.2, 1e-3
    P = 3 * EI / length**2
    deck, dx = cantilever_deck(n, length, EI, EA=1000.0, tip_force=P, duration=1.0)
    run = run_deck(deck)
    (tx, ty), = values(run.log, "TIP")
    x_from_clamp = tx - dx / 2
    assert -ty / length == pytest.approx(0.60325, rel=5e-3)
    assert (length - x_from_clamp) / length == pytest.approx(0.25442, rel=5e-3)


@pytest.mark.mpi
def test_one_and_two_ranks_give_the_same_trajectory(run_deck):
    # The decomposition splits the chain (x at 0.1 m): bonds and bending triples
    # cross ranks. Same trajectory to round-off (1e-10 m on a 0.2 m rod).
    n, length, EI = 41, 0.2, 1e-3
    dump = "dump d all custom 500 dump.chain id x y z vx vy vz\ndump_modify d sort id\n"
    runs = []
    for np_, procs in ((1, ""), (2, "processors 2 1 1")):
        deck, _ = cantilever_deck(n, length, EI, EA=1000.0, tip_force=3 * EI / length**2, duration=0.02,
                                  procs=procs, dump=dump)
        runs.append(run_deck(deck, np=np_))
    from postproc import read_dump
    a, b = (read_dump(r.path("dump.chain")) for r in runs)
    assert a.positions.shape == b.positions.shape
    assert np.abs(a.positions - b.positions).max() < 1e-10
    assert np.abs(a.positions[-1] - a.positions[0]).max() > 1e-3  # it did move


# ------------------------------------------------------------ errors

ERROR_CASES = [
    ("kbond 1 cbond 0 stiff 3", "unknown keyword 'stiff'"),
    ("cbond 0", "missing keyword 'kbond'"),
    ("kbond 1", "missing keyword 'cbond'"),
    ("kbond -1 cbond 0", "keyword 'kbond' must be >= 0"),
    ("kbond 1 cbond -0.1", "keyword 'cbond' must be >= 0"),
    ("kbond 1 cbond 0 bend -1", "keyword 'bend' must be >= 0"),
    ("kbond 1 cbond 0 rest 0", "keyword 'rest' must be > 0"),
    ("kbond 1 cbond 0 bend", "keyword 'bend' needs a value"),
]


@pytest.mark.parametrize("args,message", ERROR_CASES)
def test_argument_errors_name_the_keyword(run_deck, args, message):
    run = run_deck(chain_header() + atoms(1, [(0, 0, 0), (0.01, 0, 0), (0.02, 0, 0)])
                   + f"fix core all chain/kelvinvoigt {args}\nrun 1\n", expect_ok=False)
    assert run.returncode != 0
    assert message in run.error


def test_too_few_atoms_for_bending(run_deck):
    run = run_deck(chain_header() + atoms(1, [(0, 0, 0), (0.01, 0, 0)])
                   + "fix core all chain/kelvinvoigt kbond 1 cbond 0 bend 1e-5\nrun 1\n", expect_ok=False)
    assert "has 2 atoms, a chain with bending needs at least 3" in run.error


def test_missing_atom_map(run_deck):
    deck = chain_header().replace("atom_modify map array sort 0 0", "atom_modify sort 0 0")
    run = run_deck(deck + atoms(1, [(0, 0, 0), (0.01, 0, 0)])
                   + "fix core all chain/kelvinvoigt kbond 1 cbond 0\nrun 1\n", expect_ok=False)
    assert "needs an atom map" in run.error


def test_ids_not_in_chain_order(run_deck):
    # Atom 4 sits 18 spacings beyond atom 3: ID order does not describe a chain.
    run = run_deck(chain_header() + atoms(1, [(0, 0, 0), (0.01, 0, 0), (0.02, 0, 0), (0.2, 0, 0)])
                   + "fix core all chain/kelvinvoigt kbond 1 cbond 0\nrun 1\n", expect_ok=False)
    assert "is not a chain in atom-ID order" in run.error
    assert re.search(r"atoms ID 3 and 4", run.error)


def test_chain_broken_by_lost_atom(run_deck):
    # Atom 3 flies out of the box; with `thermo_modify lost ignore` LIGGGHTS drops it
    # and the chain must stop with a message naming the missing atom.
    run = run_deck(chain_header(box=(-0.05, 0.05, -0.05, 0.05, -0.05, 0.05))
                   + atoms(1, [(0, 0, 0), (0.01, 0, 0), (0.02, 0, 0)])
                   + "set type 1 diameter 0.004 density 1000\n"
                   + "fix core all chain/kelvinvoigt kbond 1e-6 cbond 0\n"
                   + "set atom 3 vx 50\nfix integ all nve\ntimestep 1e-4\n"
                   + "thermo_modify lost ignore\nthermo 10\nrun 100\n", expect_ok=False)
    assert "chain broken" in run.error
    assert "atom ID 3" in run.error
