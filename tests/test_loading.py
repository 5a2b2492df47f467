"""The loading protocol: fix load/cycle, the case keys, and the force-deflection figures.

Unit tests check postproc.loading against curves whose figures are known in closed form;
the LIGGGHTS tests run the protocol on the bare core, whose response is the cantilever's
(linear theory at small deflection, the tip-load elastica at large), and check the
protocol's work against an energy balance built from the dump (docs/loading.md).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from jamrod.case import cases, stability
from jamrod.run import runner
from postproc import loading, read_dump
from postproc.errors import UserError
from postproc.log import column, thermo

from deckkit import atoms, header, thermo as thermo_line

# ---------------------------------------------------------------------------- curve analysis


def _bilinear(k0=2.0, k1=0.2, d_y=0.01, d_max=0.04, n=4001):
    """An elastic-plastic loading branch: slope k0 up to d_y, k1 beyond (N/m, m)."""
    d = np.linspace(0.0, d_max, n)
    f = np.where(d <= d_y, k0 * d, k0 * d_y + k1 * (d - d_y))
    return d, f


def test_initial_secant_and_yield_of_a_bilinear_branch():
    # Closed form: k0 = 2 over the initial range (exact: d0 = d_y, the range 0.1 d_y .. d_y);
    # secant at d: F(d) / d; the tangent (window 0.1 d_max = 4 mm centred on the point) falls
    # below k0 / 2 once more than 3/8 of the window lies past the kink, i.e. at
    # d_y + (0.5 - 0.375 ... ) of it: the first grid point with d > d_y + w/2 (1 - 2 (k0/2 - k1) /
    # (k0 - k1)) -- within one window of d_y. Tolerances: exact (1e-9) where linear algebra
    # is exact, a window (4 mm) for the yield point.
    d, f = _bilinear()
    k0 = loading.initial_stiffness(d, f, 0.01)
    assert k0 == pytest.approx(2.0, rel=1e-9)
    assert loading.secant_stiffness(d, f, 0.03) == pytest.approx((2.0 * 0.01 + 0.2 * 0.02) / 0.03, rel=1e-9)
    d_yield, f_yield = loading.yield_point(d, f, k0, 0.01)
    assert abs(d_yield - 0.01) < 0.004 and f_yield == pytest.approx(np.interp(d_yield, d, f), rel=1e-12)
    # an elastic branch does not yield
    assert loading.yield_point(d, 2.0 * d, 2.0, 0.01) == (None, None)


def test_work_of_a_closed_parallelogram_loop_is_its_area():
    # Load along F = k d + h, unload along F = k d - h, joined by vertical segments at the
    # ends: the loop's area is 2 h d_max exactly (trapezoidal rule exact on straight lines).
    k, h, d_max = 3.0, 0.1, 0.05
    d = np.concatenate([np.linspace(0, d_max, 101), np.linspace(d_max, 0, 101)])
    f = np.concatenate([k * np.linspace(0, d_max, 101) + h, k * np.linspace(d_max, 0, 101) - h])
    assert loading.work(d, f) == pytest.approx(2 * h * d_max, rel=1e-12)


def test_phases_and_analysis_of_a_two_cycle_synthetic_run():
    # Two cycles of a linear-elastic spring with a friction offset +-h (a Coulomb slider in
    # series would show the same loop): each cycle's work is the loop area 2 h d_max (to the
    # trapezoid's error on the vertical jumps, one sample wide: 1e-3), residual 0.
    proto = loading.Protocol(start=1.0, phase_time=2.0, cycles=2)
    t = np.linspace(0.0, 12.0, 24001)
    names = proto.phase_names(t)
    assert names[t < 1.0].tolist() == [""] * int((t < 1.0).sum())
    assert set(names[(t > 1.0) & (t < 3.0)]) == {"load"} and set(names[(t > 3.0) & (t < 5.0)]) == {"unload"}
    assert set(names[(t > 5.0) & (t < 7.0)]) == {"reload"} and set(names[t > 9.0]) == {"unload"}
    u = (t - 1.0) / 2.0
    w = np.where((u > 0) & (u < 4), 1 - np.abs(u - 2 * np.floor(u / 2) - 1), 0.0)
    d_max, k, h = 0.02, 5.0, 0.01
    d = d_max * w
    rising = np.gradient(d) > 0
    f = np.where(w > 0, k * d + np.where(rising, h, -h), 0.0)
    resp = loading.analyse(t, d, f, np.zeros_like(t), proto, initial_range=0.0)
    assert resp.initial_stiffness_N_per_m == pytest.approx(k, rel=1e-6)
    assert resp.residual_deflection_m == 0.0
    for loop in resp.hysteresis_per_cycle_J:
        assert loop == pytest.approx(2 * h * d_max, rel=2e-3)
    assert resp.quasi_static  # no kinetic energy at all


# ---------------------------------------------------------------------------- case keys and refusals


def _core_protocol(**extra) -> dict:
    """The bare core (cases/core_only.toml) weightless, 41 nodes, a displacement cycle at a constant rate.

    Constant rate: the drag c v is then a constant offset that leaves the slopes alone (a
    cosine cycle's varying rate would tilt them); the core's damping kills the start-up
    ringing within a period. Initial stiffness over 0.25-2.5 mm.
    """
    ov = dict(n_core=41, dt=5e-5, gravity=[0.0, 0.0, 0.0], tip_force=[0.0, 0.0, 0.0], load_mode="displacement",
              load_max=0.01, load_rate=5e-4, tip_force_start=0.2, load_hold=3.0, thermo_count=4000,
              dump_interval=1.0, load_shape="triangle", load_initial_range=0.0025)
    ov.update(extra)
    return ov


def _free_length(p) -> float:
    return (p["n_core"] - 1.5) * p["rest_length"]


def test_protocol_case_keys_resolve_and_render():
    p = cases.load_case("core_only", _core_protocol())
    assert p.load_protocol and p.load_phase_time == pytest.approx(20.0)
    assert p.duration == pytest.approx(0.2 + 2 * 20.0 + 3.0)          # the protocol sets the run's length
    assert p.load_pusher_k == pytest.approx(100 * 3 * p.bend_EI / _free_length(p) ** 3)
    from jamrod.deck.scene import render_case
    deck = render_case(p)
    assert "fix load tip load/cycle mode displacement max ${load_max} rate ${load_rate} cycles ${load_cycles}" in deck
    assert " f_load[1] f_load[2] f_load[3]" in deck
    probe = cases.load_case("core_only")                                 # load_max = 0: the constant tip-force probe
    assert not probe.load_protocol and "load/cycle" not in render_case(probe)


@pytest.mark.parametrize("overrides, culprit", [
    ({"load_max": 0.2}, "key 'load_max' = 0.2 m: a tip displacement beyond the segment's free length"),
    ({"load_cycles": 0}, "key 'load_cycles' = 0 out of range: must be >= 1"),
    ({"load_direction": [0.0, 0.0, 0.0]}, "key 'load_direction' = [0.0, 0.0, 0.0] is the zero vector"),
    ({"load_max": 0.0}, "key 'load_max' = 0 with load_mode = 'displacement'"),
    ({"bend": False}, "key 'load_max' > 0 needs bend = true"),
    ({"tip_force": [0.0, -0.01, 0.0]}, "with load_max > 0: the protocol is the tip's load"),
    ({"duration": 5.0}, "--set duration: with a loading protocol (load_max > 0) the run lasts"),
])
def test_protocol_errors_name_the_key(overrides, culprit):
    with pytest.raises(UserError, match=None) as exc:
        cases.load_case("core_only", _core_protocol(**overrides))
    assert culprit in str(exc.value)


def test_a_rate_too_fast_for_quasi_static_is_refused_with_both_numbers(tmp_path):
    # T1 = 2 pi / (1.8751^2 sqrt(EI / (mu L^4))) (Euler-Bernoulli, clamped-free); the runner
    # refuses a phase shorter than 3 T1 and names the rate, the phase, the period and the
    # largest rate allowed; --force runs it anyway.
    p = cases.load_case("core_only", _core_protocol(load_rate=0.01))
    mu = p.core_node_mass / p.rest_length
    period = 2 * math.pi / (1.8751 ** 2 * math.sqrt(p.bend_EI / (mu * _free_length(p) ** 4)))
    assert stability.first_mode_period(p) == pytest.approx(period, rel=1e-12)
    info = runner.run_case(p, run_dir=tmp_path / "fast", quiet=True, analyze=False, plot=False)
    assert info["status"] == "refused"
    assert (f"load_rate 0.01 m/s is too high to be quasi-static: a phase lasts 1 s, under 3 x the first bending "
            f"period {period:.4g} s") in info["message"]
    assert f"load_rate <= {0.01 / (3 * period):.4g} m/s" in info["message"]
    assert stability.loading_rate_message(cases.load_case("core_only", _core_protocol())) is None


# ---------------------------------------------------------------------------- the bare core under the protocol


def _run(tmp_path, name, force=False, **extra):
    p = cases.load_case("core_only", _core_protocol(**extra))
    info = runner.run_case(p, run_dir=tmp_path / name, quiet=True, plot=False, force=force, timeout=300)
    assert info["status"] == "ok", info["message"]
    run_dir = tmp_path / name
    return p, run_dir, json.loads((run_dir / "summary.json").read_text()), pd.read_csv(run_dir / "force_deflection.csv")


@pytest.mark.liggghts
def test_bare_core_protocol_gives_the_cantilever_stiffness_and_no_hysteresis(tmp_path):
    # Linear theory: k = 3 EI / L^3, L = (n - 1.5) dx the free length. At the peak deflection
    # 0.01 m = 0.07 L the elastica differs from it by < 0.3 % over the initial range (0.25-2.5
    # mm), the 41-node rod by ~1e-3 (docs/verification.md), a phase of 10 first-mode
    # periods at a constant rate leaves an inertial error ~ (T1 / 2 pi T)^2 ~ 3e-4: tolerance 1 %.
    # Elastic and slow: the unloaded tip returns (residual < 1 % of the peak), and the cycle's
    # work is only what the drag c v takes from the nodes moving in the static shape
    # phi(xi) = xi^2 (3 - xi) / 2 at the rate v phi: 2 c v d_max sum_i phi_i^2 over the free
    # nodes (the rod's own dashpots add < 1 %, the shape's change with load ~1 %): 10 %.
    c = 1e-3
    p, run_dir, s, curve = _run(tmp_path, "small", viscous_damping=c)
    L = _free_length(p)
    k_linear = 3 * p.bend_EI / L ** 3
    assert s["initial_stiffness_N_per_m"] == pytest.approx(k_linear, rel=1e-2)
    assert abs(s["residual_deflection_m"]) < 1e-2 * s["peak_deflection_m"]
    xi = (np.arange(2, p.n_core) - 0.5) * p.rest_length / L      # free nodes from the clamp at dx / 2
    drag_loop = 2 * c * p.load_rate * s["peak_deflection_m"] * np.sum((xi ** 2 * (3 - xi) / 2) ** 2)
    assert s["hysteresis_J"] == pytest.approx(drag_loop, rel=0.1)
    assert s["yield_force_N"] is None and s["quasi_static"] is True
    assert set(curve.phase) == {"load", "unload"} and list(curve.columns) == ["time_s", "deflection_m", "force_N", "phase"]
    assert s["peak_deflection_m"] == pytest.approx(0.01, rel=2e-2)   # the pusher is 100x stiffer than the rod


@pytest.mark.liggghts
def test_bare_core_large_deflection_follows_the_tip_load_elastica(tmp_path):
    # Tip-load elastica (docs/verification.md): at alpha = F L^2 / EI = 3 the deflection along
    # the load is 0.60325 L. The pusher acts along -y only (a dead load's direction, the tip
    # free along x). The loading and unloading branches at F straddle the static curve by the
    # drag c v; their mean cancels it. Model error (41 nodes, axial strain ~1e-4) ~1e-3,
    # inertia ~(T1 / 2 pi T)^2 ~ 1e-4: tolerance 1 % on each branch and on their mean.
    p, run_dir, s, curve = _run(tmp_path, "large", load_max=0.1, load_rate=2.5e-3, viscous_damping=5e-4)
    L = _free_length(p)
    force = 3 * p.bend_EI / L ** 2

    def deflection_at(branch):
        b = curve[curve.phase == branch].sort_values("force_N")
        return float(np.interp(force, b.force_N, b.deflection_m))

    loaded, unloaded = deflection_at("load"), deflection_at("unload")
    for d in (loaded, unloaded, 0.5 * (loaded + unloaded)):
        assert d / L == pytest.approx(0.60325, rel=1e-2)
    assert abs(s["residual_deflection_m"]) < 1e-2 * s["peak_deflection_m"]


@pytest.mark.liggghts
def test_loop_area_equals_the_dissipated_energy(tmp_path):
    # Energy balance over the cycle (t0 to the end of the unloading): the load's work, the
    # loop's area on the force-deflection curve, equals the energy the drag dissipated,
    # D = c sum_i int |v_i|^2 dt over the free nodes (from the dumped velocities), plus the
    # change of elastic (fix chain/kelvinvoigt) and kinetic energy. Bond and bending dashpots
    # are off, so the drag is the only dissipation. A fast cycle (1 s phases, refused as not
    # quasi-static and run with --force) makes the loop large. The curve's samples (1.3 ms)
    # and the dump's (1 ms) integrate smooth signals to ~1e-4: tolerance 2 %.
    c = 3e-3
    p, run_dir, s, curve = _run(tmp_path, "fast", force=True, load_rate=0.01, viscous_damping=c, bond_damping=0.0,
                                bend_damping=0.0, load_hold=0.5, dump_interval=1e-3, thermo_count=2000)
    t0, t1 = p.tip_force_start, p.load_end_time
    traj = read_dump(run_dir / "dump.atoms", dt=p.dt)
    free = traj.select(type=1)
    v2 = (free["vx"] ** 2 + free["vy"] ** 2 + free["vz"] ** 2)[:, 2:].sum(axis=1)  # nodes 1 and 2 are the clamp
    m = (traj.times >= t0 - 1e-9) & (traj.times <= t1 + 1e-9)
    dissipated = c * np.trapezoid(v2[m], traj.times[m])
    table = thermo(run_dir / "log.liggghts")
    tt = table["Time"].to_numpy()

    def at(keyword, t):
        return float(np.interp(t, tt, column(table, keyword).to_numpy()))

    stored = (at("f_core", t1) - at("f_core", t0)) + (at("KinEng", t1) - at("KinEng", t0))
    loop = s["hysteresis_J"]
    assert dissipated > 0.1 * loop                                    # the drag's share is not negligible
    assert loop == pytest.approx(dissipated + stored, rel=2e-2)
    assert at("f_load[3]", t1) == pytest.approx(loop, rel=2e-2)       # the fix's own per-step work integral


# ---------------------------------------------------------------------------- fix load/cycle itself


def _tiny_deck(fix_args: str, extra: str = "", n_atoms: int = 1) -> str:
    return (header(sort=False) + atoms(1, [(0.01 * i, 0.0, 0.0) for i in range(n_atoms)])
            + "set type 1 diameter 0.002\nset type 1 density 1000\ngroup tip id 1\n"
            + f"fix load tip load/cycle {fix_args}\n" + extra + "fix nve all nve\ntimestep 1e-3\n"
            + thermo_line("f_load[1]", "f_load[2]", "f_load[3]", "f_load[4]") + "run 10\n")


@pytest.mark.liggghts
@pytest.mark.parametrize("args, message", [
    ("mode push max 1 rate 1 cycles 1 start 0 dir 0 -1 0", "Fix load/cycle: keyword 'mode' must be force or displacement, got 'push'"),
    ("mode force max 1 rate 1 cycles 1 dir 0 -1 0", "Fix load/cycle: missing keyword 'start'"),
    ("mode force max 0 rate 1 cycles 1 start 0 dir 0 -1 0", "Fix load/cycle: keyword 'max' must be > 0"),
    ("mode force max 1 rate 1 cycles 0 start 0 dir 0 -1 0", "Fix load/cycle: keyword 'cycles' must be an integer >= 1"),
    ("mode force max 1 rate 1 cycles 1 start 0 dir 0 0 0", "Fix load/cycle: dir is the zero vector"),
    ("mode displacement max 1 rate 1 cycles 1 start 0 dir 0 -1 0",
     "Fix load/cycle: mode displacement needs 'pusher K' with K > 0 (got -1)"),
    ("mode force max 1 rate 1 cycles 1 start 0 dir 0 -1 0 pusher 5", "Fix load/cycle: 'pusher' is for mode displacement only"),
    ("mode force max 1 rate 1 cycles 1 start 0 dir 0 -1 0 shape square", "Fix load/cycle: keyword 'shape' must be cosine or triangle, got 'square'"),
    ("mode force max 1 rate 1 cycles 1 start 0 dir 0 -1 0 speed 2", "Fix load/cycle: unknown keyword 'speed'"),
])
def test_fix_errors_name_the_keyword(run_deck, args, message):
    run = run_deck(_tiny_deck(args), expect_ok=False)
    assert run.returncode != 0 and message in run.error


@pytest.mark.liggghts
def test_fix_refuses_a_group_of_more_than_one_atom(run_deck):
    deck = _tiny_deck("mode force max 1 rate 1 cycles 1 start 0 dir 0 -1 0", n_atoms=2).replace("group tip id 1", "group tip id 1 2")
    run = run_deck(deck, expect_ok=False)
    assert "Fix load/cycle: group 'tip' holds 2 atoms; it must hold exactly one (the tip)" in run.error


@pytest.mark.liggghts
def test_force_mode_is_the_dead_load_of_the_wave_and_its_work_is_exact(run_deck):
    # A free particle under the dead load F(t) = M w(t), w the triangle of phase T = M / R,
    # sampled at each step's time (F within M dt / T = 2e-3 M of the formula). After the cycle
    # its velocity is the impulse M T over its mass, and the fix's work integral equals the
    # kinetic energy it gave, the only force being the load's: both to the second-order
    # error of the step in dt / T = 2e-3 (velocity Verlet, trapezoidal work): tolerance 2e-3.
    m_particle = 1000 * 4 / 3 * math.pi * 0.001 ** 3
    deck = (header(sort=False) + atoms(1, [(0.0, 0.0, 0.0)]) + "set type 1 diameter 0.002\nset type 1 density 1000\n"
            + "group tip id 1\nfix load tip load/cycle mode force max 1e-6 rate 2e-5 cycles 1 start 0.01 dir 0 -1 0 shape triangle\n"
            + "fix nve all nve\ntimestep 1e-4\nvariable vy equal vy[1]\nvariable ke equal 0.5*mass[1]*vy[1]*vy[1]\n"
            + thermo_line("time", "f_load[1]", "f_load[2]", "f_load[3]", "v_ke", "v_vy") + "run 1200\n")
    run = run_deck(deck)
    from postproc.log import read_log
    table = read_log(run.log_path)[-1]
    t = table["Time"].to_numpy()
    F = column(table, "f_load[2]").to_numpy()
    T = 1e-6 / 2e-5
    u = (t - 0.01) / T
    w = np.where((u > 0) & (u < 2), 1 - np.abs(u - 1), 0.0)
    assert np.allclose(F, 1e-6 * w, rtol=0, atol=1e-6 * 2e-3)   # sampled at the step's time: dt / T = 2e-3
    # impulse of the full triangle: M T; velocity after it M T / m
    assert column(table, "v_vy").iloc[-1] == pytest.approx(-1e-6 * T / m_particle, rel=2e-3)
    assert column(table, "f_load[3]").iloc[-1] == pytest.approx(column(table, "v_ke").iloc[-1], rel=2e-3)


@pytest.mark.liggghts
def test_displacement_pusher_only_pushes(run_deck):
    # mode displacement: a pusher at M w(t) along d acts through a spring K that only pushes,
    # F = K max(M w - delta, 0). A free particle (no other force) is pushed out during the loading phase and
    # keeps its speed once the pusher retracts: from then on the gap M w - delta is negative and the force
    # exactly 0. Reference: the formula from the logged deflection [1] and set point [4], to 1e-12 of K M
    # (the fix's own arithmetic); the rows where the pusher has lost the particle are checked to exist.
    K, M, R = 1e-3, 1e-3, 0.02
    deck = (header(sort=False) + atoms(1, [(0.0, 0.0, 0.0)]) + "set type 1 diameter 0.002\nset type 1 density 1000\n"
            + f"group tip id 1\nfix load tip load/cycle mode displacement max {M} rate {R} cycles 1 start 0.01 "
              f"dir 1 0 0 pusher {K} shape triangle\n"
            + "fix nve all nve\ntimestep 1e-4\n" + thermo_line("time", "f_load[1]", "f_load[2]", "f_load[4]")
            + "run 1500\n")
    from postproc.log import read_log
    table = read_log(run_deck(deck).log_path)[-1]
    delta, F, setpoint = (column(table, k).to_numpy() for k in ("f_load[1]", "f_load[2]", "f_load[4]"))
    assert np.abs(F - K * np.maximum(setpoint - delta, 0.0)).max() < 1e-12 * K * M
    lost = setpoint < delta
    assert lost.sum() > 100 and np.all(F[lost] == 0.0)
    assert F.max() > 0.1 * K * M  # it did push


@pytest.mark.liggghts
def test_cosine_wave_is_its_formula_and_the_particle_follows_its_integral(run_deck):
    # The default shape, two cycles of (1 - cos(pi s)) / 2 (s the phase fraction, T = M / R): a free particle
    # under the dead load F = M w(t). Reference: the formula at each step's time (thermo's Time, the time
    # the fix reads), to 1e-12 of M (round-off); the velocity against the impulse of the wave so far in
    # closed form: M T / 2 per full phase, plus M T / 2 (f - sin(pi f) / pi) into a rising phase and
    # M T / 2 (f + sin(pi f) / pi) into a falling one (f the time fraction of the phase), to velocity
    # Verlet's error on a smooth load ((dt / T)^2 = 4e-6 of the impulse): tolerance 1e-4 of M T / m. The
    # triangle, the other shape, is up to 0.1 M away from the cosine: far outside the bound. The set
    # point [4] is the same wave. `dir 0 -2 0`: the load's direction is the unit vector
    # of `dir`, whatever its length.
    M, R, start, dt = 1e-6, 2e-5, 0.01, 1e-4
    T = M / R
    m_particle = 1000 * 4 / 3 * math.pi * 0.001 ** 3
    steps = int((start + 4 * T) / dt) + 100
    deck = (header(sort=False) + atoms(1, [(0.0, 0.0, 0.0)]) + "set type 1 diameter 0.002\nset type 1 density 1000\n"
            + f"group tip id 1\nfix load tip load/cycle mode force max {M} rate {R} cycles 2 start {start} dir 0 -2 0\n"
            + f"fix nve all nve\ntimestep {dt}\nvariable vy equal vy[1]\n"
            + thermo_line("time", "f_load[2]", "f_load[4]", "v_vy") + f"run {steps}\n")
    from postproc.log import read_log
    table = read_log(run_deck(deck).log_path)[-1]
    t = table["Time"].to_numpy()
    u = (t - start) / T                       # phases: [0, 1) load, [1, 2) unload, ...
    inside = (u > 0) & (u < 4)
    k = np.floor(u)
    s = np.where(k % 2 == 0, u - k, 1 - (u - k))
    w = np.where(inside, 0.5 * (1 - np.cos(math.pi * s)), 0.0)
    F = column(table, "f_load[2]").to_numpy()
    assert np.abs(F - M * w).max() < 1e-12 * M
    assert np.abs(column(table, "f_load[4]").to_numpy() - M * w).max() < 1e-12 * M
    # impulse: each full phase gives T/2; within a rising phase T/2 (s - sin(pi s)/pi), a falling one
    # T/2 (s + sin(pi s)/pi) with s the time fraction of the phase (u - k)
    frac = np.clip(u, 0, 4) - np.clip(k, 0, 4)
    within = np.where(k % 2 == 0, frac - np.sin(math.pi * frac) / math.pi, frac + np.sin(math.pi * frac) / math.pi)
    impulse = 0.5 * T * (np.clip(k, 0, 4) + np.where(inside, within, 0.0)) * M
    vy = column(table, "v_vy").to_numpy()
    assert np.abs(vy + impulse / m_particle).max() < 1e-4 * M * T / m_particle
    assert vy[-1] == pytest.approx(-2 * M * T / m_particle, rel=1e-4)   # two cycles: 2 M T
    triangle = np.where(inside, s, 0.0)
    assert np.abs(triangle - w).max() > 0.1    # the bound above tells the shapes apart


@pytest.mark.liggghts
def test_a_run_that_ends_before_the_load_is_analysed_with_a_note(tmp_path):
    # A protocol deck cut short (-var steps) before tip_force_start: no curve, no protocol
    # figures, a note that says why; the rest of the summary as for any run.
    p = cases.load_case("core_only", _core_protocol())
    info = runner.run_case(p, run_dir=tmp_path / "short", quiet=True, plot=False, variables={"steps": 200})
    assert info["status"] == "ok"
    s = json.loads((tmp_path / "short" / "summary.json").read_text())
    assert "the run ended before the load started: no force-deflection curve" in s["notes"]
    assert "initial_stiffness_N_per_m" not in s and not (tmp_path / "short" / "force_deflection.csv").exists()


@pytest.mark.liggghts
@pytest.mark.mpi
@pytest.mark.parametrize("processors", ["processors 2 1 1", "processors 1 2 1"])
def test_one_and_two_ranks_give_the_same_protocol_run(run_deck, tmp_path, processors):
    # The bare core's protocol deck split across two ranks along x (the tip on the second) and
    # along y (the tip starts on the split at y = 0 and is pushed down across it): the tip's
    # position is reduced over ranks every step; the same trajectory to 1e-10 m.
    p = cases.load_case("core_only", _core_protocol(load_rate=0.01, tip_force_start=0.01, load_hold=0.0,
                                                    load_max=0.005, dump_interval=0.01))
    from jamrod.deck.scene import render_case
    deck = render_case(p)
    out = []
    for np_, procs in ((1, ""), (2, processors + "\n")):
        text = deck.replace("region box block", procs + "region box block", 1)
        run = run_deck(text, np=np_, variables={"steps": 4000})
        out.append(read_dump(run.path("dump.atoms")).positions)
    assert out[0].shape == out[1].shape and np.abs(out[0] - out[1]).max() < 1e-10
    assert np.abs(out[0][-1] - out[0][0]).max() > 1e-4   # it did move


# ---------------------------------------------------------------------------- a sleeve under the protocol


def _short_membrane(pressure: float, friction: float) -> dict:
    """The membrane probe halved (11 nodes, 75 mm, 12 rings of 6 beads) under one displacement cycle.

    Its bare core's first period is 1.1 s, so 4 s phases are quasi-static by the runner's
    rule; dt = 5e-5 s is 0.21 of the scene's critical step (the membrane cases' limit 0.25).
    """
    return dict(n_core=11, core_length=0.075, sleeve_rings=12, tip_force=[0.0, 0.0, 0.0], load_mode="displacement",
                load_max=0.01, load_rate=2.5e-3, tip_force_start=1.0, load_hold=1.0, thermo_count=2000,
                membrane_pressure=pressure, friction=friction, dump_interval=1.0, dt=5e-5)


def _run_membrane(args):
    pressure, friction, run_dir = args
    info = runner.run_case(cases.load_case("3d_membrane_jammed", _short_membrane(pressure, friction)),
                           run_dir=run_dir, quiet=True, plot=False, timeout=600)
    summary = json.loads((run_dir / "summary.json").read_text())
    return info["status"], info["message"], summary


@pytest.mark.liggghts
def test_sleeve_without_friction_leaves_no_residual_and_friction_yields_more_under_more_vacuum(tmp_path):
    # Without friction nothing in the sleeve can hold a deformation: after unloading the tip
    # returns to within 1 % of the peak deflection (the drag's slow return over the 1 s hold
    # leaves ~1e-3). With friction the jammed sleeve yields (tangent below half the initial
    # stiffness) and its yield load rises with the confining pressure (400, 800, 1600 Pa), as
    # a cohesionless material's strength rises with its confinement; it also keeps a
    # residual deflection.
    from concurrent.futures import ProcessPoolExecutor

    jobs = [(800.0, 0.0, tmp_path / "frictionless")] + [(p, 0.5, tmp_path / f"p{int(p)}") for p in (400.0, 800.0, 1600.0)]
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(_run_membrane, jobs))
    for status, message, _ in results:
        assert status == "ok", message
    frictionless = results[0][2]
    assert abs(frictionless["residual_deflection_m"]) < 1e-2 * frictionless["peak_deflection_m"]
    yields = [r[2]["yield_force_N"] for r in results[1:]]
    assert None not in yields, yields
    assert yields[0] < yields[1] < yields[2], yields
    stiffness = [r[2]["initial_stiffness_N_per_m"] for r in results[1:]]
    assert stiffness[0] < stiffness[1] < stiffness[2], stiffness
    for r in results[1:]:
        assert r[2]["residual_deflection_m"] > 0.2 * r[2]["peak_deflection_m"]
