"""fix damping/local (Cundall's local damping) against the linear oscillator it makes piecewise exact.

A bead on a linear spring (the ground wall's Hooke contact would do, but a tether is cleaner:
fix spring tether, k) moves under F = -k x. Local damping subtracts alpha |F| against the
velocity, so the spring acts as k (1 + alpha) while the bead moves away from equilibrium and as
k (1 - alpha) while it returns (docs/model.md, "Local damping"): the speed at each crossing of
x = 0 falls by sqrt((1 - alpha) / (1 + alpha)) per half cycle, and the half period is
(pi / 2) sqrt(m / k) (1 / sqrt(1 + alpha) + 1 / sqrt(1 - alpha)). Both exact for the
continuous motion. Velocity Verlet at dt = T / 2000 is second-order accurate between the turning
points; at each turning point the damping force jumps (v changes sign), where the step is
first-order, an error of ~dt / (T / 2) = 1e-3 in the timing of that half cycle: tolerance 1e-3
on the crossing speeds, 3e-3 on the half periods.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc.log import column, read_log

from deckkit import atoms, header, thermo

pytestmark = pytest.mark.liggghts

K, DENSITY, RADIUS, V0 = 2.0, 1000.0, 0.002, 0.01


def _deck(alpha: float, extra: str = "", fix_line: str | None = None, steps: int = 20000, dt: float = 1e-4) -> str:
    fix = fix_line if fix_line is not None else f"fix damp all damping/local alpha {alpha} torque no\n"
    return (header(sort=False) + atoms(1, [(0.0, 0.0, 0.0)])
            + f"set type 1 diameter {2 * RADIUS} density {DENSITY}\n"
            + f"velocity all set {V0} 0 0 units box\n"
            + f"fix tether all spring tether {K} 0.0 NULL NULL 0.0\n" + extra + fix
            + f"fix nve all nve\ntimestep {dt}\n"
            + "variable x equal x[1]\nvariable vx equal vx[1]\n"
            + thermo("time", "v_x", "v_vx", "f_damp", every=1) + f"run {steps}\n")


def _crossings(t, x, v):
    """Times and speeds where x changes sign (linear interpolation between steps)."""
    i = np.nonzero(np.sign(x[1:]) != np.sign(x[:-1]))[0]
    i = i[x[i] != 0.0]
    w = x[i] / (x[i] - x[i + 1])
    return t[i] + w * (t[i + 1] - t[i]), np.abs(v[i] + w * (v[i + 1] - v[i]))


@pytest.mark.parametrize("alpha", [0.1, 0.5])
def test_speed_at_each_crossing_and_half_period_follow_the_piecewise_oscillator(run_deck, alpha):
    m = DENSITY * 4 / 3 * math.pi * RADIUS ** 3
    period0 = 2 * math.pi * math.sqrt(m / K)
    dt = period0 / 2000
    run = run_deck(_deck(alpha, steps=int(4 * period0 / dt), dt=dt))
    table = read_log(run.log_path)[-1]
    t, x, v = (column(table, k).to_numpy() for k in ("Time", "v_x", "v_vx"))
    times, speeds = _crossings(t, x, v)
    assert len(speeds) >= 4
    ratio = math.sqrt((1 - alpha) / (1 + alpha))
    half = 0.5 * math.pi * math.sqrt(m / K) * (1 / math.sqrt(1 + alpha) + 1 / math.sqrt(1 - alpha))
    # the start at x = 0 is not counted; the n-th crossing comes n half cycles after it
    expected = V0 * ratio ** np.arange(1, len(speeds) + 1)
    assert np.allclose(speeds, expected, rtol=1e-3), (speeds, expected)
    assert np.allclose(np.diff(times), half, rtol=3e-3)
    # the fix's scalar, the power the damping takes (>= 0), integrated over the run (trapezoid, every step) is the
    # oscillator's energy lost, m v^2 / 2 + k x^2 / 2 from E0: to 2e-3 of E0 (the power jumps at each turning point,
    # where the trapezoid is first order: ~dt / T per half cycle)
    power = column(table, "f_damp").to_numpy()
    assert power.min() >= 0.0
    energy = 0.5 * m * v ** 2 + 0.5 * K * x ** 2
    lost = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    assert np.abs(energy[0] - energy - lost).max() < 2e-3 * energy[0]
    assert lost[-1] > 0.5 * energy[0]


def test_alpha_zero_leaves_the_oscillator_undamped(run_deck):
    m = DENSITY * 4 / 3 * math.pi * RADIUS ** 3
    period0 = 2 * math.pi * math.sqrt(m / K)
    dt = period0 / 2000
    run = run_deck(_deck(0.0, steps=int(3 * period0 / dt), dt=dt))
    table = read_log(run.log_path)[-1]
    _, speeds = _crossings(*(column(table, k).to_numpy() for k in ("Time", "v_x", "v_vx")))
    assert np.allclose(speeds, V0, rtol=1e-5)


@pytest.mark.parametrize("torque", ["", " torque yes", " torque no"])
def test_torques_are_damped_by_default_on_a_torsional_oscillator(run_deck, torque):
    # A sphere pressed into a held core (fix core/contact, hooke/stiffness, tangential history, no dashpots,
    # mu 10: no sliding) with its translation held (fix setforce; it does not move), spun up about z: the
    # tangential spring kt at the lever arm c = r - delta/2 is a torsional spring k_t c^2 on the spin, a
    # linear oscillator in the rotation angle (I = 2/5 m r^2). Cundall's local damping on the torque (the
    # default `torque yes`) makes it piecewise exact as for the force: the spin at each crossing of zero
    # angle (zero torque) falls by sqrt((1 - alpha) / (1 + alpha)) and the half period is
    # (pi/2) sqrt(I / k) (1/sqrt(1 + alpha) + 1/sqrt(1 - alpha)). With `torque no` the spin keeps its size.
    # dt = T / 2000: tolerances 1e-3 on the crossing spins and 3e-3 on the half periods, as the force test's.
    from test_core_contact import RB, RC, contact_line, hooke_props
    alpha, kt, w0, delta = 0.3, 800.0, 2.0, 1e-4
    m = 1500.0 * 4 / 3 * math.pi * RB ** 3
    inertia = 0.4 * m * RB ** 2
    k_rot = kt * (RB - 0.5 * delta) ** 2
    period = 2 * math.pi * math.sqrt(inertia / k_rot)
    dt = period / 2000
    # a data file: the spin is set there (LIGGGHTS 3.8's `set` has no omega)
    data = ("spinning bead on a held core\n\n3 atoms\n2 atom types\n-0.1 0.1 xlo xhi\n-0.1 0.1 ylo yhi\n"
            "-0.1 0.1 zlo zhi\n\nAtoms\n\n"
            f"1 1 {2 * RC!r} 900 0 0 0\n2 1 {2 * RC!r} 900 0.0075 0 0\n"
            f"3 2 {2 * RB!r} 1500 0.00375 {RC + RB - delta!r} 0\n\nVelocities\n\n"
            f"1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n3 0 0 0 0 0 {w0!r}\n")
    deck = ("units si\natom_style sphere\natom_modify map array sort 0 0\nboundary f f f\nnewton off\n"
            "communicate single vel yes\nread_data spin.data\nneighbor 0.002 bin\nneigh_modify delay 0\n"
            + hooke_props(kn=1000.0, kt=kt, mu=10.0) + "group core type 1\ngroup beads type 2\n"
            + contact_line(tangential="history")
            + f"fix hold beads setforce 0 0 0\nfix damp beads damping/local alpha {alpha}{torque}\n"
            + f"fix integ beads nve/sphere\ntimestep {dt!r}\n"
            + "compute w beads property/atom omegaz\ncompute tq beads property/atom tqz\n"
            + "compute ws beads reduce sum c_w\ncompute tqs beads reduce sum c_tq\n"
            + thermo("time", "c_ws", "c_tqs", every=1) + f"run {int(3 * period / dt)}\n")
    table = read_log(run_deck(deck, files={"spin.data": data}).log_path)[-1]
    t, w, tq = (column(table, k).to_numpy() for k in ("Time", "c_ws", "c_tqs"))
    times, spins = _crossings(t, tq, w)
    assert len(spins) >= 4
    damped = torque != " torque no"
    a = alpha if damped else 0.0
    ratio = math.sqrt((1 - a) / (1 + a))
    # the start (zero angle, spin w0) is not a crossing of the sampled torque: the n-th crossing is n half cycles on
    assert np.allclose(spins, w0 * ratio ** np.arange(1, len(spins) + 1), rtol=1e-3), spins
    half = 0.5 * math.pi * math.sqrt(inertia / k_rot) * (1 / math.sqrt(1 + a) + 1 / math.sqrt(1 - a))
    assert np.allclose(np.diff(times), half, rtol=3e-3)


@pytest.mark.parametrize("fix_line, message", [
    ("fix damp all damping/local\n", "Fix damping/local: missing keyword 'alpha' (fraction of the force, in [0, 1))"),
    ("fix damp all damping/local alpha 1\n", "Fix damping/local: keyword 'alpha' must be in [0, 1) (fraction of the force), got 1"),
    ("fix damp all damping/local alpha 0.5 torque maybe\n", "Fix damping/local: keyword 'torque' must be yes or no, got 'maybe'"),
    ("fix damp all damping/local alpha 0.5 beta 2\n", "Fix damping/local: unknown keyword 'beta' (expected alpha, torque)"),
    ("fix damp all damping/local alpha 0.5\nfix push all addforce 1e-6 0 0\n",
     "Fix damping/local: fix 'push' (addforce) adds forces after it: define fix damping/local after it"),
])
def test_errors_name_the_culprit(run_deck, fix_line, message):
    run = run_deck(_deck(0.5, fix_line=fix_line, steps=10), expect_ok=False)
    assert run.returncode != 0 and message in run.error
