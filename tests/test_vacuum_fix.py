"""fix vacuum/contact against analytic collisions, friction limits and conservation.

References (docs/verification.md): the linear spring-dashpot collision, tensile
tail included: the pair does not clip the force; Coulomb saturation of the viscous
tangential law and the sliding-to-rolling transition (5/7 of the launch speed for
any friction law), "Friction and rolling"; velocity Verlet energy bounds,
"Conservation"; and decomposition independence.
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from postproc import read_dump
from postproc.log import column, read_log

from deckkit import atom, atoms, bead_mass, critical_dt, crossings, header, linear_collision, materials, thermo

pytestmark = pytest.mark.liggghts

R, RHO, KBASE, GAIN = 0.004, 1500.0, 1000.0, 20.0
M = bead_mass(R, RHO)


def vacuum_deck(body: str, *, gamman=0.0, gammat=0.0, mu=0.0, ntypes=1, box=0.05, periodic="f f f",
                processors="") -> str:
    return (header(box=(-box, box) * 3, ntypes=ntypes, periodic=periodic, processors=processors)
            + materials(KBASE, gamman, gammat, mu, ntypes) + body)


def two_bead_collision(run_deck, level: str, c: float, x_centre=0.0, v0=0.2, dt=None, extra="", vac_args="",
                       types=(1, 1), group="type 1 2"):
    """Two beads approaching head-on along x; returns the measured contact duration, restitution
    and maximum overlap, and the fix's level column."""
    gap = 2e-4
    xa, xb = x_centre - R - gap / 2, x_centre + R + gap / 2
    if dt is None:
        dt = 1e-6
    steps = int(round((gap / v0 + 3e-3) / dt))
    body = (atom(types[0], xa) + atom(types[1], xb)
            + f"set group all diameter {2 * R} density {RHO}\n"
            + f"set atom 1 vx {v0 / 2}\nset atom 2 vx {-v0 / 2}\n"
            + extra
            + f"group beads {group}\n"
            + f"fix vac beads vacuum/contact kbase {KBASE} gain {GAIN} level {level} {vac_args}\n"
            + "fix integ all nve/sphere\n"
            + f"timestep {dt}\n"
            + "variable gap equal x[2]-x[1]\nvariable u1 equal vx[1]\nvariable u2 equal vx[2]\n"
            + thermo("time", "v_gap", "v_u1", "v_u2", "f_vac[1]", "f_vac[3]")
            + f"run {steps}\n")
    run = run_deck(vacuum_deck(body, gamman=c, ntypes=max(types)))
    t = read_log(run.log_path)[-1]
    time, gap_t = t["Time"].to_numpy(), column(t, "v_gap").to_numpy() - 2 * R
    on_off = crossings(time, gap_t)
    assert len(on_off) == 2, "expected one contact"
    u_rel_after = column(t, "v_u1").iloc[-1] - column(t, "v_u2").iloc[-1]
    return {"t_c": on_off[1] - on_off[0], "e": -u_rel_after / v0, "delta_max": -gap_t.min(),
            "ratio_max": column(t, "f_vac[3]").max(), "contacts": column(t, "f_vac[1]").to_numpy()}


@pytest.mark.parametrize("level", [0.0, 0.5, 1.0])
def test_head_on_collision_matches_spring_dashpot(run_deck, level):
    # Linear spring-dashpot with k = kbase (1 + gain v), m* = m/2, tensile tail included:
    # at dt = t_c/100 velocity Verlet is within ~1e-4 of t_c, e and delta_max: tolerance 0.5%.
    c = 0.05
    ref = linear_collision(KBASE * (1 + GAIN * level), c, M / 2, 0.2)
    got = two_bead_collision(run_deck, str(level), c, dt=ref["t_c"] / 100)
    assert got["t_c"] == pytest.approx(ref["t_c"], rel=5e-3)
    assert got["e"] == pytest.approx(ref["e"], rel=5e-3)
    assert got["delta_max"] == pytest.approx(ref["delta_max"], rel=5e-3)
    assert got["ratio_max"] == pytest.approx(ref["delta_max"] / R, rel=5e-3)
    assert got["contacts"].max() == 1


@pytest.mark.parametrize("level", [0.5, 1.0])
def test_ramped_level_reaches_the_same_collision(run_deck, level):
    # A ramp 0 -> level over 0.5 ms, finished before the contact starts at 1 ms:
    # the collision is the constant-level one (same reference, same tolerance).
    c = 0.05
    ref = linear_collision(KBASE * (1 + GAIN * level), c, M / 2, 0.2)
    dt = ref["t_c"] / 100
    # LIGGGHTS 3.8 variables have no binary min(): clamp with logical factors.
    extra = f"variable s equal step*dt/5e-4\nvariable ramp equal {level}*(v_s*(v_s<1)+(v_s>=1))\n"
    got = two_bead_collision(run_deck, "v_ramp", c, dt=dt, extra=extra)
    assert got["t_c"] == pytest.approx(ref["t_c"], rel=5e-3)
    assert got["e"] == pytest.approx(ref["e"], rel=5e-3)


def test_region_levels_inside_and_outside(run_deck):
    # Region x > 0.01 m carries level 1, the default is 0: the same collision inside and
    # outside gives k(1) and k(0), read from t_c = pi sqrt(m*/k) (undamped): tolerance 0.5%.
    extra = "region distal block 0.01 INF INF INF INF INF units box\n"
    args = "region distal level 1"
    out = two_bead_collision(run_deck, "0", 0.0, x_centre=-0.02, extra=extra, vac_args=args)
    inside = two_bead_collision(run_deck, "0", 0.0, x_centre=0.03, extra=extra, vac_args=args)
    k_of = lambda tc: (M / 2) * (math.pi / tc) ** 2
    assert k_of(out["t_c"]) == pytest.approx(KBASE, rel=5e-3)
    assert k_of(inside["t_c"]) == pytest.approx(KBASE * (1 + GAIN), rel=5e-3)


@pytest.mark.parametrize("tag", ["static", "dynamic"])
def test_static_and_dynamic_tagging(run_deck, tag):
    # A bead crossing x = 0 into a level-0.7 region: `static` keeps the level it had at
    # set-up (0), `dynamic` follows the position every step. Exact (no tolerance).
    body = (atom(1, -0.002) + atom(1, 0.03, 0.03)
            + f"set group all diameter {2 * R} density {RHO}\nset atom 1 vx 1.0\n"
            + "region distal block 0 INF INF INF INF INF units box\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 0 region distal level 0.7 tag {tag}\n"
            + "fix integ all nve/sphere\ntimestep 1e-4\n"
            + "dump d all custom 1 dump.lev id x y z f_vac\ndump_modify d sort id\n"
            + thermo("f_vac[2]", every=1) + "run 40\n")
    run = run_deck(vacuum_deck(body))
    traj = read_dump(run.path("dump.lev"))
    x, lev = traj.positions[:, 0, 0], traj["f_vac"][:, 0]
    assert x[0] < 0 < x[-1]
    if tag == "static":
        assert np.all(lev == 0.0)
        assert np.all(traj["f_vac"][:, 1] == 0.7)  # the bead that started inside keeps 0.7
    else:
        assert np.array_equal(lev, np.where(x > 0, 0.7, 0.0))


@pytest.mark.parametrize("level", [0.3, 1.0])
def test_friction_saturates_at_mu_times_scaled_normal_force(run_deck, level):
    # Bead 1 held, bead 2 dragged along x at 0.01 m/s with a fixed overlap along y.
    # With gamma_t |v_t| >> mu |F_n| the tangential force is mu |F_n| and
    # |F_n| = k(v) delta: relative tolerance 1e-6 (the overlap drifts by (v t)^2 / 2d ~ 1e-12 m).
    mu, delta = 0.4, 2e-5
    d = 2 * R - delta
    body = (atom(1, 0.0) + atom(1, 0.0, d)
            + f"set group all diameter {2 * R} density {RHO}\nset atom 2 vx 0.01\n"
            + "group mover id 2\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level {level}\n"
            + "fix integ mover nve\nfix hold mover setforce 0 0 0\ntimestep 1e-7\n"
            + "variable fx equal fx[1]\nvariable fy equal fy[1]\nvariable y equal y[2]-y[1]\n"
            + 'run 3\nprint "FR ${fx} ${fy} ${y}"\n')
    run = run_deck(vacuum_deck(body, gammat=1e3, mu=mu))
    line = [ln for ln in run.log.splitlines() if ln.startswith("FR ")][0]
    fx, fy, sep = (float(v) for v in line.split()[1:])
    fn = KBASE * (1 + GAIN * level) * (2 * R - sep)
    assert -fy == pytest.approx(fn, rel=1e-6)
    assert fx == pytest.approx(mu * fn, rel=1e-6)


def test_sliding_sphere_ends_rolling_at_five_sevenths(run_deck):
    # A bead launched sliding at v0 with no spin on a huge fixed sphere (R = 5 m, locally a
    # plane) under gravity: friction on the scaled contact, and the fix's torque correction,
    # must bring it to rolling at 5/7 v0 (angular momentum about the contact line), at
    # t* = 2 v0 / (7 mu g). Read at 3 t*: curvature of the big sphere changes v by < 1e-4.
    v0, mu, g, big = 0.1, 0.3, 9.81, 5.0
    level = 1.0
    k = KBASE * (1 + GAIN * level)
    sink = M * g / k
    t_star = 2 * v0 / (7 * mu * g)
    body = (atom(1, 0.0, -big) + atom(1, 0.0, R - sink)
            + f"set atom 1 diameter {2 * big} density 1\nset atom 2 diameter {2 * R} density {RHO}\n"
            + f"set atom 2 vx {v0}\ngroup bead id 2\n"
            + f"fix vac bead vacuum/contact kbase {KBASE} gain {GAIN} level {level}\n"
            + f"fix grav bead gravity {g} vector 0 -1 0\n"
            + "fix integ bead nve/sphere\ntimestep 2e-6\n"
            + "variable u equal vx[2]\nvariable w equal omegaz[2]\n"
            + thermo("time", "v_u", "v_w", every=50)
            + f"run {int(round(3 * t_star / 2e-6))}\n")
    deck = (header(box=(-6, 6, -11, 1, -6, 6), neighbor=0.002) + materials(KBASE, 2 * math.sqrt(k * M), 10.0, mu)
            + body)
    run = run_deck(deck)
    t = read_log(run.log_path)[-1]
    u, w = column(t, "v_u").iloc[-1], column(t, "v_w").iloc[-1]
    assert u == pytest.approx(5 / 7 * v0, rel=2e-3)
    assert -w * R == pytest.approx(u, rel=2e-3)  # rolling: contact point at rest


def test_bead_against_core_is_scaled_and_ground_is_not(run_deck):
    # Bead (group, type 2) against a core particle (type 1, outside the group): k(v), the
    # bead's level. Same bead on the ground wall: kbase. Undamped, t_c = pi sqrt(m*/k): 0.5%.
    core = two_bead_collision(run_deck, "1", 0.0, types=(1, 2), group="type 2")
    assert (M / 2) * (math.pi / core["t_c"]) ** 2 == pytest.approx(KBASE * (1 + GAIN), rel=5e-3)

    body = (atom(1, 0.0, R + 1e-4)
            + f"set group all diameter {2 * R} density {RHO}\nset atom 1 vy -0.1\n"
            + "fix ground all wall/gran model hooke/stiffness tangential no_history primitive type 1 yplane 0.0 "
              "absolute_damping on\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 1\n"
            + "fix integ all nve/sphere\ntimestep 1e-6\n"
            + "variable h equal y[1]\n" + thermo("time", "v_h") + "run 4000\n")
    run = run_deck(vacuum_deck(body))
    t = read_log(run.log_path)[-1]
    on_off = crossings(t["Time"].to_numpy(), column(t, "v_h").to_numpy() - R)
    assert M * (math.pi / (on_off[1] - on_off[0])) ** 2 == pytest.approx(KBASE, rel=5e-3)


def test_energy_conserved_without_damping_and_friction(run_deck):
    # 27 beads in a periodic box, random velocities, level 1, no dashpot, no friction:
    # kinetic + contact elastic energy is bounded (|dE| < 1% of E0 at dt = t_c/50, where
    # (omega dt)^2 / 4 ~ 1e-3) with no drift (fitted trend over the run < 0.2% of E0).
    rng = np.random.default_rng(11)
    g = np.arange(3) * 0.009 + 0.0045
    pts = np.array([(a, b, c) for a in g for b in g for c in g]) - 0.0135
    t_c = math.pi / math.sqrt(KBASE * (1 + GAIN) / (M / 2))
    dt = t_c / 50
    body = (atoms(1, pts) + f"set group all diameter {2 * R} density {RHO}\n"
            + "".join(f"set atom {i + 1} vx {v[0]:.6g} vy {v[1]:.6g} vz {v[2]:.6g}\n"
                      for i, v in enumerate(0.3 * rng.standard_normal((27, 3))))
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 1\n"
            + "fix integ all nve/sphere\n" + f"timestep {dt:.17g}\n"
            + "variable etot equal ke+f_vac\n"
            + thermo("time", "ke", "f_vac", "v_etot", "f_vac[1]", every=5) + "run 20000\n")
    run = run_deck(vacuum_deck(body, box=0.0135, periodic="p p p"))
    t = read_log(run.log_path)[-1]
    e = column(t, "v_etot").to_numpy()
    assert column(t, "f_vac[1]").sum() > 100  # many contacts happened
    assert np.abs(e - e[0]).max() < 1e-2 * e[0]
    slope = np.polyfit(t["Time"].to_numpy(), e, 1)[0]
    assert abs(slope * t["Time"].iloc[-1]) < 2e-3 * e[0]


# ---------------------------------------------------------------- stability

def stability_deck(dt: float, c: float, level="1", safety="") -> str:
    body = (atom(1, -0.005) + atom(1, 0.005) + f"set group all diameter {2 * R} density {RHO}\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level {level} {safety}\n"
            + f"fix integ all nve/sphere\ntimestep {dt:.17g}\n" + thermo("ke") + "run 5\n")
    return vacuum_deck(body, gamman=c)


@pytest.mark.parametrize("c", [0.0, 0.1])
def test_time_step_refused_above_safety_limit_only(run_deck, c):
    # Refusal at dt > 0.5 dt_crit with dt_crit = 2 (sqrt(1+z^2) - z) / omega, k(1), m* = m/2.
    dt_crit = critical_dt(KBASE * (1 + GAIN), c, M / 2)
    ok = run_deck(stability_deck(0.99 * 0.5 * dt_crit, c))
    assert ok.returncode == 0
    bad = run_deck(stability_deck(1.01 * 0.5 * dt_crit, c), expect_ok=False)
    # Every number of the message against the formula: printed with %g (6 significant
    # digits), so each must be the formula's own %g string (relative error below 5e-6).
    found = re.search(r"time step (\S+) s exceeds 0.5 x the critical step (\S+) s of the stiffest contact "
                      r"\(k = (\S+) N/m at level 1, m\* = (\S+) kg, damping ratio (\S+)\): use dt <= (\S+) s",
                      bad.error)
    assert found, bad.error
    k, m_eff = KBASE * (1 + GAIN), M / 2
    zeta = c / (2 * math.sqrt(k * m_eff))
    for text, ref in zip(found.groups(), (1.01 * 0.5 * dt_crit, dt_crit, k, m_eff, zeta, 0.5 * dt_crit)):
        assert text == f"{ref:g}", (text, ref)
        assert float(text) == pytest.approx(ref, rel=5e-6, abs=1e-300)
    assert "Step" not in bad.log.split("run 5")[-1]  # refused before the first step
    # a variable level counts as fully jammed
    bad_var = run_deck(stability_deck(1.01 * 0.5 * dt_crit, c, level="v_lv").replace(
        "fix vac", "variable lv equal 0.0\nfix vac"), expect_ok=False)
    assert "exceeds" in bad_var.error
    relaxed = run_deck(stability_deck(1.01 * 0.5 * dt_crit, c, safety="safety 0.9"))
    assert relaxed.returncode == 0


# ---------------------------------------------------------------- errors

ERRORS = [
    ("kbase 1000 gain 20 level 1.5", "keyword 'level' must be in [0, 1] (a vacuum level, or v_name), got 1.5"),
    ("kbase -1 gain 20 level 0", "keyword 'kbase' must be >= 0"),
    ("kbase 1000 gain -2 level 0", "keyword 'gain' must be >= 0"),
    ("gain 20 level 0", "missing keyword 'kbase'"),
    ("kbase 1000 level 0", "missing keyword 'gain'"),
    ("kbase 1000 gain 20", "missing keyword 'level'"),
    ("kbase 1000 gain 20 level 0 region nowhere level 1", "region 'nowhere' does not exist"),
    ("kbase 1000 gain 20 level v_nothere", "variable 'nothere' (level v_nothere) does not exist"),
    ("kbase 1000 gain 20 level 0 mix median", "keyword 'mix' must be max, mean or min, got 'median'"),
    ("kbase 1000 gain 20 level 0 tag sometimes", "keyword 'tag' must be static or dynamic"),
    ("kbase 1000 gain 20 level 0 colour red", "unknown keyword 'colour'"),
    ("kbase 900 gain 20 level 0", "kbase is 900 N/m but the pair's kn for types 1-1 is 1000"),
    ("kbase 1000 gain 20 level 0 safety 2", "keyword 'safety' must be in (0, 1]"),
]


def error_deck(args: str, pair: str | None = None, newton="off") -> str:
    deck = vacuum_deck(atom(1, -0.005) + atom(1, 0.005) + f"set group all diameter {2 * R} density {RHO}\n"
                       + f"fix vac all vacuum/contact {args}\nfix integ all nve/sphere\ntimestep 1e-6\nrun 2\n")
    if pair is not None:
        deck = deck.replace("pair_style gran model hooke/stiffness tangential no_history absolute_damping on", pair)
    return deck.replace("newton off", f"newton {newton}")


@pytest.mark.parametrize("args,message", ERRORS)
def test_argument_errors(run_deck, args, message):
    run = run_deck(error_deck(args), expect_ok=False)
    assert message in run.error


def test_variable_leaving_range_stops_the_run(run_deck):
    deck = error_deck("kbase 1000 gain 20 level v_ramp").replace(
        "fix vac", "variable ramp equal step*0.4\nfix vac").replace("run 2", "run 10")
    run = run_deck(deck, expect_ok=False)
    assert "variable 'ramp' gives level 1.2 at step 3, outside [0, 1]" in run.error


def test_level_round_off_is_clamped_not_fatal(run_deck):
    # The template's ramp, level x 0.5 (1 + t/T - |t/T - 1|), gives 1 + 2e-16 once t > T: round-off
    # within 1e-12 of [0, 1] is clamped (the run goes on), 1e-9 beyond it still stops the run.
    for excess, ok in ((2e-16, True), (1e-9, False)):
        deck = error_deck("kbase 1000 gain 20 level v_ramp").replace(
            "fix vac", f"variable ramp equal 1.0+{excess!r}*(step>=1)\nfix vac").replace("run 2", "run 4")
        run = run_deck(deck, expect_ok=False)
        assert (run.returncode == 0) == ok, run.error
        if not ok:
            assert "variable 'ramp' gives level 1.000000001 at step 1, outside [0, 1]" in run.error


def test_wrong_pair_style(run_deck):
    run = run_deck(error_deck("kbase 1000 gain 20 level 0",
                              pair="pair_style gran model hooke/stiffness tangential history absolute_damping on"),
                   expect_ok=False)
    assert "the pair must be 'pair_style gran model hooke/stiffness tangential no_history'" in run.error
    run = run_deck(error_deck("kbase 1000 gain 20 level 0", pair="pair_style none").replace("pair_coeff * *\n", ""),
                   expect_ok=False)
    assert "needs pair_style gran" in run.error


def test_newton_on_is_refused(run_deck):
    run = run_deck(error_deck("kbase 1000 gain 20 level 0", newton="on"), expect_ok=False)
    assert "needs 'newton off'" in run.error


# ---------------------------------------------------------------- MPI

@pytest.mark.mpi
def test_one_and_two_ranks_give_the_same_trajectory(run_deck):
    # 64 beads falling into a heap under gravity with friction, damping, two level zones
    # (dynamic tagging) and a ramp: positions after 4000 steps agree to round-off.
    rng = np.random.default_rng(5)
    g = np.arange(4) * 0.0095 - 0.014
    pts = np.array([(a, b, c) for a in g for b in g for c in g]) + 2e-4 * rng.standard_normal((64, 3))
    runs = []
    for np_, procs in ((1, ""), (2, "processors 2 1 1")):
        body = (atoms(1, pts) + f"set group all diameter {2 * R} density {RHO}\n"
                + "fix ground all wall/gran model hooke/stiffness tangential no_history primitive type 1 "
                  "yplane -0.03 absolute_damping on\n"
                + "region right block 0 INF INF INF INF INF units box\n"
                + "variable s equal step/2000\nvariable ramp equal v_s*(v_s<1)+(v_s>=1)\n"
                + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 0.2 region right level v_ramp "
                  "tag dynamic\n"
                + "fix grav all gravity 9.81 vector 0 -1 0\nfix integ all nve/sphere\ntimestep 2e-5\n"
                + "dump d all custom 1000 dump.beads id x y z vx vy vz omegax f_vac\ndump_modify d sort id\n"
                + thermo("ke", "f_vac", every=1000) + "run 4000\n")
        runs.append(run_deck(vacuum_deck(body, gamman=0.02, gammat=0.05, mu=0.5, processors=procs), np=np_))
    a, b = (read_dump(r.path("dump.beads")) for r in runs)
    assert np.abs(a.positions - b.positions).max() < 1e-10
    assert np.abs(a["f_vac"] - b["f_vac"]).max() == 0.0
    assert np.abs(a.positions[-1] - a.positions[0]).max() > 1e-3
    # the scaled contacts' energy, summed over ranks (a pair across the split counted half by each): the same
    # rows to 1e-9 relative (the heap's contacts straddle x = 0; a pair counted once per rank moves it by far more)
    e1, e2 = (column(read_log(r.log_path)[-1], "f_vac").to_numpy() for r in runs)
    assert e1[-1] > 0 and np.allclose(e1, e2, rtol=1e-9, atol=0.0)


def test_wall_only_material_may_have_its_own_stiffness(run_deck):
    # Type 2 is the ground's material and no atom has it: its kn (5000) is not a bead
    # contact, so it need not equal kbase. The bead's ground contact then lasts
    # pi sqrt(m / 5000) (unscaled): 0.5%.
    props = ("fix m1 all property/global kn peratomtypepair 2 1000 5000 5000 5000\n"
             "fix m2 all property/global kt peratomtypepair 2 1000 1000 1000 1000\n"
             "fix m3 all property/global gamman_abs peratomtypepair 2 0 0 0 0\n"
             "fix m4 all property/global gammat_abs peratomtypepair 2 0 0 0 0\n"
             "fix m5 all property/global coefficientFriction peratomtypepair 2 0 0 0 0\n"
             "pair_style gran model hooke/stiffness tangential no_history absolute_damping on\npair_coeff * *\n")
    body = (atom(1, 0.0, R + 1e-4) + f"set group all diameter {2 * R} density {RHO}\nset atom 1 vy -0.1\n"
            + "fix ground all wall/gran model hooke/stiffness tangential no_history primitive type 2 yplane 0.0 "
              "absolute_damping on\n"
            + f"fix vac all vacuum/contact kbase {KBASE} gain {GAIN} level 1\n"
            + "fix integ all nve/sphere\ntimestep 1e-6\n"
            + "variable h equal y[1]\n" + thermo("time", "v_h") + "run 3000\n")
    run = run_deck(header(box=(-0.05, 0.05) * 3, ntypes=2) + props + body)
    t = read_log(run.log_path)[-1]
    on_off = crossings(t["Time"].to_numpy(), column(t, "v_h").to_numpy() - R)
    assert on_off[1] - on_off[0] == pytest.approx(math.pi * math.sqrt(M / 5000.0), rel=5e-3)
