"""fix core/contact with `law hertz`: Hertz-Mindlin against closed forms, bead on the core's smooth surface.

References, formed here from the materials and independent of the fix's code (docs/verification.md,
"Hertz-Mindlin on the core"):

- restitution: a bead thrown head-on at a free two-node core leaves with the relative normal speed
  e v0, e the pair's coefficientRestitution. The damping g_n = 2 sqrt(5/6) |beta| sqrt(2 Y* sqrt(R_e delta)
  m*), beta = ln e / sqrt(ln^2 e + pi^2), gives exactly e for the Hertz spring with its tensile tail (a
  scipy integration of the contact ODE gives e to 1e-9 for e = 0.1 .. 0.99), m* the mass the contact point
  sees: 1 / (1/m + (1 - s)^2 / m_a + s^2 / m_b) for a core of free point nodes;
- static friction: a pressed bead pulled along the axis below mu N stops at the spring's stretch
  P / k_t with Mindlin's k_t = 8 G* sqrt(R_e delta), G* = 1 / (2 (2 - nu_1)(1 + nu_1) / Y_1 + same for 2),
  delta from Hertz's F = 4/3 Y* sqrt(R_e) delta^1.5, R_e = sqrt(R' r), 1/R' = 1/r + 1/R_C;
- the tangential dashpot: released from that stretch the bead (translation only) rings at
  omega_d = sqrt(k_t / m) sqrt(1 - zeta^2) and its amplitude falls by exp(-zeta omega) per unit time,
  zeta = g_t / (2 sqrt(k_t m)), g_t = 2 sqrt(5/6) |beta| sqrt(k_t m*).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import test_core_contact as cc
from deckkit import crossings
from postproc.log import column, read_log

pytestmark = pytest.mark.liggghts

RC, RB = cc.RC, cc.RB
Y_CORE, NU_CORE, Y_BEAD, NU_BEAD = cc.Y_CORE, cc.NU_CORE, cc.Y_BEAD, cc.NU_BEAD
M_B = cc.M_B


def y_star() -> float:
    return 1.0 / ((1 - NU_CORE ** 2) / Y_CORE + (1 - NU_BEAD ** 2) / Y_BEAD)


def g_star() -> float:
    return 1.0 / (2 * (2 - NU_CORE) * (1 + NU_CORE) / Y_CORE + 2 * (2 - NU_BEAD) * (1 + NU_BEAD) / Y_BEAD)


def r_eff() -> float:
    """Sphere on a cylinder: the geometric mean of the principal relative radii, R' (across) and r (along)."""
    return math.sqrt(RB * RC / (RB + RC) * RB)


def beta(e: float) -> float:
    le = math.log(e)
    return le / math.sqrt(le * le + math.pi ** 2)


def hertz_overlap(F: float) -> float:
    return (3.0 * F / (4.0 * y_star() * math.sqrt(r_eff()))) ** (2.0 / 3.0)


def mindlin_kt(delta: float) -> float:
    return 8.0 * g_star() * math.sqrt(r_eff() * delta)


def contact_time(m_eff: float, v0: float) -> float:
    """Hertz's elastic contact duration 2.94328 delta_max / v0 (the constant 2 int_0^1 (1 - x^2.5)^-1/2 dx)."""
    d_max = (15.0 * m_eff * v0 ** 2 / (16.0 * y_star() * math.sqrt(r_eff()))) ** 0.4
    return 2.94328 * d_max / v0


# ----------------------------------------------------------------------------- restitution

@pytest.mark.parametrize("e", [0.5, 0.9])
def test_normal_impact_restitution_is_the_pairs_e(run_deck, e):
    # A bead thrown at 0.1 m/s along -y at the middle of a free two-node core (no chain: the nodes are free
    # points; at s = 1/2 each takes half the impulse and the segment translates), node masses 0.8 of the
    # bead's: m* = 1 / (1/m + (1/m_a + 1/m_b) / 4), the mass the contact point sees. The relative normal speed after the contact over the speed
    # before is e. dt = t_c / 400: the dashpot acts on half-step velocities, an error that falls about 3x
    # per halving of dt (measured 1.8e-3, 5.2e-4, 1.7e-4 of e at t_c / 200, 400, 800 for e = 0.5; 6e-5 at
    # 0.9): tolerance 2e-3, tighter than the 1 % asked so that e = 0.9 tells a damping off by 5 % (e moves
    # by 0.5 %). Momentum of bead and nodes is conserved to 1e-12 (no other force acts).
    ma = mb = 0.8 * M_B
    m_eff = 1.0 / (1.0 / M_B + 0.25 * (1.0 / ma + 1.0 / mb))
    v0 = 0.1
    tc = contact_time(m_eff, v0)
    dt = tc / 400
    gap = 2e-5
    core = [(0.0, 0.0, 0.0), (cc.DX, 0.0, 0.0)]
    bead = [(0.5 * cc.DX, RC + RB + gap, 0.0)]
    vol_c = 4.0 / 3.0 * math.pi * RC ** 3
    steps = int((gap / v0 + 1.6 * tc) / dt)
    deck = (cc.body(core, bead, cc.hertz_props(e=e), cc.contact_line(law="hertz"))
            + f"set atom 1 density {ma / vol_c:.17g}\nset atom 2 density {mb / vol_c:.17g}\n"
            + f"velocity beads set 0 {-v0} 0\nfix ib beads nve/sphere\nfix ic core nve\ntimestep {dt:.17g}\n"
            + cc.dump_lines(steps) + f"run {steps}\n")
    traj, x, v, *_ = cc.frames(run_deck(deck))
    vy = v[:, :, 1]
    rel_before = vy[0, 2] - 0.5 * (vy[0, 0] + vy[0, 1])
    rel_after = vy[-1, 2] - 0.5 * (vy[-1, 0] + vy[-1, 1])
    assert rel_before == pytest.approx(-v0, rel=1e-12)
    gap_end = x[-1, 2, 1] - 0.5 * (x[-1, 0, 1] + x[-1, 1, 1]) - RC - RB
    assert gap_end > 0, "still in contact"
    assert rel_after / v0 == pytest.approx(e, rel=2e-3)
    momentum = vy[-1, 0] * ma + vy[-1, 1] * mb + vy[-1, 2] * M_B
    assert abs(momentum + M_B * v0) < 1e-12 * M_B * v0
    assert abs(vy[-1, 0] - vy[-1, 1]) < 1e-12 * v0  # half the impulse on each node: the segment translates


# ----------------------------------------------------------------------------- Mindlin's spring and dashpot

def pulled_bead_deck(e: float, F: float, P: float, steps: int, release: int = 0, dt: float = 2e-6,
                     dump_every: int = 10) -> str:
    """A bead pressed with F onto a held straight core (nodes 10^6 times the bead's mass: m* = m to 1e-6),
    pulled along the axis with P, translation only (fix nve: the spring alone holds it); with `release` the
    pull is removed after `release` steps and the run goes on for `steps` more."""
    core = cc.straight_core(10)
    delta = hertz_overlap(F)
    x0 = 4.5 * cc.DX  # mid-segment: the bead stays on one segment
    deck = (cc.body(core, [(x0, RC + RB - delta, 0.0)], cc.hertz_props(e=e, mu=0.9),
                    cc.contact_line(law="hertz", tangential="history"))
            + f"set type 1 density {1e6 * M_B / (4.0 / 3.0 * math.pi * RC ** 3):.17g}\n"
            + f"fix pressn beads addforce 0 {-F} 0\nfix pull beads addforce {P} 0 0\n"
            + f"fix integ beads nve\ntimestep {dt:.17g}\n")
    if release:
        deck += cc.dump_lines(release, name="dump.pull") + f"run {release}\nunfix pull\nundump d\n"
    return deck + cc.dump_lines(dump_every) + cc.thermo("f_cc", "f_cc[3]", every=dump_every) + f"run {steps}\n"


def test_static_friction_stretch_is_the_pull_over_mindlins_stiffness(run_deck):
    # F = 0.5 N presses, P = 0.05 N < mu F pulls along the axis: at rest the spring holds the pull,
    # k_t xi = P, and xi is the bead's displacement (the spring starts at the first contact and grows by
    # the contact point's motion). The normal and tangential transients (zeta ~ 0.5 at e = 0.1) have decayed
    # by e^-40 after 20 ms: tolerance 1e-9 relative (round-off; measured 2e-11). The overlap is Hertz's for F
    # (1e-9). A stiffness off by its factor 8 or its sqrt(R_e delta) moves the stretch by tens of per cent.
    F, P = 0.5, 0.05
    run = run_deck(pulled_bead_deck(0.1, F, P, steps=10000, dump_every=10000))
    traj, x, v, *_ = cc.frames(run)
    b = 10
    stretch = x[-1, b, 0] - x[0, b, 0]
    kt = mindlin_kt(hertz_overlap(F))
    assert stretch == pytest.approx(P / kt, rel=1e-9)
    assert abs(v[-1, b, 0]) < 1e-9
    delta = RC + RB - x[-1, b, 1]
    assert delta == pytest.approx(hertz_overlap(F), rel=1e-9)
    # energy: a step load on a damped spring stores P^2 / (2 k_t) and its dashpot dissipates as much (the
    # load's work is P^2 / k_t); the normal contact starts at its equilibrium overlap and stores 2/5 F delta.
    # Tolerances: the stored energy 1e-9 (the state), the dissipated 1 % (the fix's per-step account is first
    # order in omega dt = 7e-3 over the transient: measured 3.3e-3)
    t = read_log(run.log_path)[-1]
    assert column(t, "f_cc").iloc[-1] == pytest.approx(0.4 * F * delta + P ** 2 / (2 * kt), rel=1e-9)
    assert column(t, "f_cc[3]").iloc[-1] == pytest.approx(P ** 2 / (2 * kt), rel=0.01)


def test_tangential_oscillation_rings_and_decays_at_mindlins_rates(run_deck):
    # Released from its static stretch (e = 0.5), the bead (translation only, m) rings on k_t about the
    # contact's start: x(t) = A exp(-zeta omega t) cos(omega_d t + phi). Reference: omega = sqrt(k_t / m),
    # zeta = g_t / (2 sqrt(k_t m)) = sqrt(5/6) |beta| (m* = m), omega_d = omega sqrt(1 - zeta^2) = 3.4e3 rad/s.
    # Measured from the zero crossings (the damped period) and the decay of the peaks over four periods.
    # dt = 2e-6 s = T / 900: velocity Verlet's own frequency error (omega dt)^2 / 24 is 2e-6, but the dashpot
    # acts on the half-step velocity v(t - dt/2) ~ v - (dt/2) a, a spring c omega^2 dt / 2 in parallel that
    # raises the frequency by zeta omega dt / 2 = 7e-4 (measured 6.7e-4): tolerance 1.5e-3 on omega_d, 1 % on
    # the decay rate (measured 1.4e-3). A dashpot missing or off by sqrt(5/6) (9.5 %) fails the rate.
    e, F, P = 0.5, 0.5, 0.05
    release = 5000
    run = run_deck(pulled_bead_deck(e, F, P, steps=4000, release=release, dump_every=2))
    traj, x, v, *_ = cc.frames(run)
    b = 10
    first = cc.frames(run, name="dump.pull")[1][0, b, 0]
    u = x[:, b, 0] - first
    t = (traj.steps - traj.steps[0]) * 2e-6
    kt = mindlin_kt(hertz_overlap(F))
    omega = math.sqrt(kt / M_B)
    zeta = math.sqrt(5.0 / 6.0) * abs(beta(e))
    omega_d = omega * math.sqrt(1.0 - zeta ** 2)
    zc = crossings(t, u)
    assert len(zc) >= 4
    period = 2.0 * np.mean(np.diff(zc[:4]))
    assert 2.0 * math.pi / period == pytest.approx(omega_d, rel=1.5e-3)
    # successive extremes of |u| (one per half period), their log decrement
    peaks = []
    for a, bnd in zip(zc[:-1], zc[1:]):
        m = (t > a) & (t < bnd)
        peaks.append(np.abs(u[m]).max())
    rate = -np.polyfit(np.arange(len(peaks)) * period / 2.0, np.log(peaks), 1)[0]
    assert rate == pytest.approx(zeta * omega, rel=0.01)
