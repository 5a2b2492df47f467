"""The rod with a section law through a loading protocol.

References: today's elastic solver and its energy gradient (a linear law must give them
to round-off); central differences of the incremental potential; the closed-form
elastic-plastic cantilever with a bilinear moment-curvature law under a tip load at small
deflection (curvature integrated along the span, unloading and reloading by Masing's
rule); force control as a second route to the curve of displacement control.

Closed form. With x the distance from the tip, M(x) = P x and the tip deflection is
delta_B(P) = int_0^L x B^-1(P x) dx, B the backbone (EI kappa to kappa_y, then
M_y + a EI (kappa - kappa_y)): for P L <= M_y, P L^3 / (3 EI); beyond, with x_y = M_y / P,

    delta_B = P x_y^3 / (3 EI) + kappa_y (L^2 - x_y^2) / 2 + [P (L^3 - x_y^3) / 3 - M_y (L^2 - x_y^2) / 2] / (a EI).

A branch from a reversal (P_r, delta_r) changes each section's curvature by 2 B^-1(dM / 2),
so delta = delta_r -/+ D(|P - P_r|) with D(Q) = 2 delta_B(Q / 2): the residual after
unloading from P_max is delta_B(P_max) - D(P_max), and the loop between 0 and P_max (reload
to P_max, unload to 0) has the area P_max D(P_max) - 2 int_0^P_max D(Q) dQ; between -P and P,
4 P delta_B(P) - 2 int_0^2P D(Q) dQ.
"""
import numpy as np
import pytest
from scipy.integrate import quad

from postproc import geometry, loading
from postproc.newton import (LoadProtocol, ProtocolConvergenceError, Rod, SectionLaw, StiffnessLaw,
                             half_jammed, section_law_from_backbones, solve, solve_protocol)
from postproc.newton.energies import RodKernel
from postproc.newton.iwan import IwanSection
from postproc.newton.section_kernel import SectionRodKernel
from postproc.newton.section_solver import section_of

L, EI, KAPPA_Y, HARDENING = 0.15, 1e-2, 0.05, 0.1
M_Y = EI * KAPPA_Y
P_Y = M_Y / L                      # first yield at the clamp
DELTA_Y = P_Y * L**3 / (3 * EI)    # tip deflection at first yield


def delta_backbone(P, a=HARDENING):
    if P * L <= M_Y:
        return P * L**3 / (3 * EI)
    xy = M_Y / P
    return (P * xy**3 / (3 * EI) + KAPPA_Y * (L**2 - xy**2) / 2
            + (P * (L**3 - xy**3) / 3 - M_Y * (L**2 - xy**2) / 2) / (a * EI))


def D(Q):
    return 2.0 * delta_backbone(Q / 2.0)


def integral_D(upper):
    return quad(D, 0.0, upper, limit=200, epsabs=0.0, epsrel=1e-12)[0]


def backbone(k, m, kappa):
    """The file's backbone written out: through the points, odd, the last slope continued."""
    a = abs(kappa)
    tail = m[-1] + (m[-1] - m[-2]) / (k[-1] - k[-2]) * (a - k[-1])
    return np.sign(kappa) * (np.interp(a, k, m) if a <= k[-1] else tail)


def cantilever(n=41):
    return Rod(n_nodes=n, length=L, EA=1e5, EI=EI, line_density=0.0)


def bilinear():
    return SectionLaw.bilinear(EI, KAPPA_Y, HARDENING)


def phase_ends(res):
    """Deflection at the end of each phase (the reversal samples)."""
    idx = res.protocol.timing().phase_index(res.time_s)
    return [res.deflection_m[idx == p][-1] for p in range(idx.max() + 1)]


# ---------------------------------------------------------------------- forces from the moments
def _bent(rod, rng, amplitude=0.05):
    X = rod.reference_positions()[:, :2].copy()
    X[2:] += amplitude * rod.dx * rng.standard_normal((rod.n_nodes - 2, 2))
    X[2:, 1] += 0.3 * X[2:, 0] ** 2 / rod.length
    return X


def test_a_linear_law_gives_todays_bending_forces_and_stiffness_to_round_off():
    rng = np.random.default_rng(7)
    rod = Rod(n_nodes=12, length=0.2, EA=50.0, EI=rng.uniform(1e-4, 3e-4, 10), line_density=0.0)
    section = IwanSection(np.array([0.0, 1.0]), np.stack([np.zeros(10), rod.EI_node], axis=1))
    voronoi = geometry.voronoi_lengths(rod.rest_lengths)
    ours = SectionRodKernel(rod.kbond, rod.rest_lengths, section, voronoi)
    today = RodKernel(rod.kbond, rod.rest_lengths, rod.EI_node, 2)
    for _ in range(5):
        X = _bent(rod, rng, amplitude=0.3)
        g0, h0 = today.grad_hess(X)
        g1, h1 = ours.grad_hess(X)
        # virtual work of M = EI kappa = the gradient of EI |kb|^2 / (l_a + l_b): equal to round-off
        assert np.max(np.abs(g1 - g0)) <= 1e-12 * np.max(np.abs(g0))
        assert np.max(np.abs(h1 - h0)) <= 1e-12 * np.max(np.abs(h0))
        es0, eb0 = today.energy(X)
        es1, eb1 = ours.energy(X)
        assert (es1, eb1) == pytest.approx((es0, eb0), rel=1e-12)
    # |kappa| is geometry.curvature with the rest lengths, the sign the z of the binormal
    x3 = np.zeros((rod.n_nodes, 3))
    x3[:, :2] = X
    kb = geometry.curvature_binormal(x3)[:, 2]
    assert ours.curvature(X) == pytest.approx(kb / voronoi, rel=1e-13)
    assert np.abs(ours.curvature(X)) == pytest.approx(geometry.curvature(x3, rod.rest_lengths), rel=1e-13)


def _dense(ab, u):
    n = ab.shape[1]
    H = np.zeros((n, n))
    for d in range(u + 1):
        idx = np.arange(n - d)
        H[idx, idx + d] = ab[u - d, d:]
        H[idx + d, idx] = ab[u - d, d:]
    return H


def test_section_forces_and_tangent_are_derivatives_of_the_incremental_potential():
    rng = np.random.default_rng(11)
    rod = Rod(n_nodes=9, length=0.1, EA=20.0, EI=1e-3, line_density=0.0)
    law = section_law_from_backbones([(0.0, [0, 1, 3, 6], [0, 1e-3, 2e-3, 2.4e-3]),
                                      (1.0, [0, 2, 5], [0, 4e-3, 6e-3])])
    section = section_of(rod, law, np.linspace(0, 1, rod.n_nodes))
    section.restore(rng.uniform(-2, 2, section.plastic.shape))   # some committed history
    kernel = SectionRodKernel(rod.kbond, rod.rest_lengths, section, geometry.voronoi_lengths(rod.rest_lengths))
    X = _bent(rod, rng, amplitude=0.2)
    g, ab = kernel.grad_hess(X)
    H = _dense(ab, kernel.u)
    q = X[2:].reshape(-1)
    h = 1e-7 * rod.dx

    def at(qq):
        Y = X.copy()
        Y[2:] = qq.reshape(-1, 2)
        return Y
    for i in range(len(q)):
        e = np.zeros_like(q)
        e[i] = h
        dE = (sum(kernel.energy(at(q + e))) - sum(kernel.energy(at(q - e)))) / (2 * h)
        dg = (kernel.grad_hess(at(q + e), False)[0] - kernel.grad_hess(at(q - e), False)[0]) / (2 * h)
        # central differences, h = 1e-7 dx: truncation ~ h^2, round-off ~ 1e-16 E / h
        assert dE == pytest.approx(g[i], rel=1e-6, abs=1e-7 * np.max(np.abs(g)))
        assert dg == pytest.approx(H[:, i], rel=1e-5, abs=1e-6 * np.max(np.abs(H)))


# ------------------------------------------------------------------------ against today's solver
def test_elastic_law_reproduces_todays_solver_half_jammed_and_along_a_force_protocol():
    rod = Rod.from_material(41, 0.15, 0.005, 900.0, 5e4, dim=2)
    ei = rod.EI_node[0]
    gain = 20.0
    law = SectionLaw.linear({0.0: ei, 1.0: ei * (1 + gain)})       # EI(v) = EI (1 + 20 v), as StiffnessLaw
    profile = half_jammed(0.0, 1.0, rod.length)
    kw = dict(gravity=(0, -9.81, 0), sleeve_line_density=0.05)
    today = solve(rod, tip_force=(0, -0.004, 0), v_profile=profile, stiffness_law=StiffnessLaw(gain=gain), **kw)
    ours = solve_protocol(rod, law, LoadProtocol(tip_force=(0, -0.004, 0)), v_profile=profile, **kw)
    # the same equilibrium; both converge to the round-off floor (1e-11 L steps)
    assert np.max(np.abs(ours.static - today.positions)) < 1e-10 * rod.length
    # a force-controlled cycle: every sample is today's solve under that tip force
    protocol = LoadProtocol(load_max=0.01, cycles=1, steps_per_phase=6, direction=(0.3, -1.0, 0.0))
    path = solve_protocol(rod, law, protocol, v_profile=profile, **kw)
    d = protocol.unit_direction
    for i in (3, 6, 9):
        ref = solve(rod, tip_force=tuple(path.load[i] * d), v_profile=profile,
                    stiffness_law=StiffnessLaw(gain=gain), **kw)
        assert np.max(np.abs(path.positions[i] - ref.positions)) < 1e-10 * rod.length
    assert path.deflection_m[-1] == pytest.approx(0.0, abs=1e-10 * rod.length)   # elastic: no residual


# ---------------------------------------------------------------- the elastic-plastic cantilever
def test_bilinear_cantilever_peak_residual_and_initial_stiffness_against_the_closed_form():
    p_max = 1.8 * P_Y          # unloading stays elastic (P_max L < 2 M_y)
    protocol = LoadProtocol(load_max=p_max, cycles=1, initial_range=0.8 * DELTA_Y, steps_per_phase=60)
    res = solve_protocol(cantilever(), bilinear(), protocol, gravity=(0, 0, 0))
    f = res.figures()
    peak = delta_backbone(p_max)
    residual = peak - D(p_max)
    assert residual == pytest.approx(peak - p_max * L**3 / (3 * EI), rel=1e-12)   # elastic unloading
    # tolerances of the issue: peak and residual 1 %, k0 0.5 % (measured ~0.1 %: dx^2 and (delta/L)^2)
    assert f["peak_deflection_m"] == pytest.approx(peak, rel=0.01)
    assert f["tip_deflection_max_m"] == pytest.approx(peak, rel=0.01)
    assert f["residual_deflection_m"] == pytest.approx(residual, rel=0.01)
    assert f["initial_stiffness_N_per_m"] == pytest.approx(3 * EI / L**3, rel=0.005)
    assert f["peak_force_N"] == pytest.approx(p_max, rel=1e-12)
    # the first loading is elastic to P_y, then softens: the force at a report deflection below
    # DELTA_Y is k0 x deflection (0.5 %: the same discretisation error as k0)
    assert f["force_at_deflection_N"]["0.0001"] == pytest.approx(3 * EI / L**3 * 1e-4, rel=0.005)
    assert "0.005" not in f["force_at_deflection_N"]           # beyond the push: left out
    # figures by postproc.loading's definitions on the same curve
    resp = loading.analyse(res.time_s, res.deflection_m, res.force_N, None, protocol.timing(), 0.8 * DELTA_Y)
    assert f["yield_force_N"] == resp.yield_force_N and f["hysteresis_J"] == resp.hysteresis_J
    table = res.to_frame()
    assert list(table.columns) == ["time_s", "deflection_m", "force_N", "phase"]
    assert table["phase"].iloc[protocol.steps_per_phase] == "load"     # the peak closes the loading
    assert table["phase"].iloc[-1] == "unload"


def test_force_cycle_past_reverse_yield_closes_its_masing_loop():
    p_max = 3.0 * P_Y          # unloading to zero reverse-yields the sections with P_max x > 2 M_y
    protocol = LoadProtocol(load_max=p_max, cycles=2, steps_per_phase=80)
    res = solve_protocol(cantilever(), bilinear(), protocol, gravity=(0, 0, 0))
    f = res.figures()
    peak, residual = delta_backbone(p_max), delta_backbone(p_max) - D(p_max)
    loop = p_max * D(p_max) - 2 * integral_D(p_max)
    first_peak, first_end, second_peak, second_end = phase_ends(res)
    assert residual < peak - p_max * L**3 / (3 * EI) - 0.05 * peak     # reverse yield took back > 5 % of the peak
    assert first_peak == pytest.approx(peak, rel=0.01)
    assert first_end == pytest.approx(residual, rel=0.01)
    # Masing: the reloading returns to the peak and the second unloading retraces the first
    # (exact in the discrete model too: 1e-7, the solver's tolerance on positions)
    assert second_peak == pytest.approx(first_peak, rel=1e-7)
    assert second_end == pytest.approx(first_end, rel=1e-7)
    assert f["hysteresis_J"] == pytest.approx(loop, rel=0.02)


def test_fully_reversed_force_cycle_against_the_closed_form_loop():
    p = 2.5 * P_Y
    protocol = LoadProtocol(load_max=p, turning_points=(p, -p, p, -p), steps_per_phase=80)
    res = solve_protocol(cantilever(), bilinear(), protocol, gravity=(0, 0, 0))
    ends = phase_ends(res)
    peak = delta_backbone(p)
    # each branch meets the opposite backbone at the opposite peak (Masing), then the loop repeats
    assert ends == pytest.approx([peak, -peak, peak, -peak], rel=0.01)
    assert ends[2] == pytest.approx(ends[0], rel=1e-7) and ends[3] == pytest.approx(ends[1], rel=1e-7)
    loop = 4 * p * peak - 2 * integral_D(2 * p)
    assert res.figures()["hysteresis_per_cycle_J"][1] == pytest.approx(loop, rel=0.02)


def test_displacement_control_follows_the_force_controlled_curve_and_releases_the_tip():
    rod = cantilever(21)
    travel = 6 * DELTA_Y
    pusher = LoadProtocol(mode="displacement", load_max=travel, cycles=1, steps_per_phase=40,
                          pusher_stiffness=30 * 3 * EI / L**3)
    a = solve_protocol(rod, bilinear(), pusher, gravity=(0, 0, 0))
    first = pusher.timing().phase_index(a.time_s) == 0
    # the pusher's force and the tip's deflection lie on the dead-load curve at the same peak force
    force = LoadProtocol(load_max=float(a.force_N[first].max()), cycles=1, steps_per_phase=200)
    b = solve_protocol(rod, bilinear(), force, gravity=(0, 0, 0))
    fb = force.timing().phase_index(b.time_s) == 0
    on_curve = np.interp(a.deflection_m[first], b.deflection_m[fb], b.force_N[fb])
    # interpolation on 200 steps of a curve with one kink per node: 1e-3 of the peak force
    assert np.max(np.abs(on_curve - a.force_N[first])) < 1e-3 * a.force_N.max()
    # the pusher only pushes: it leaves the tip at the dead load's residual, with no force
    assert a.force_N[-1] == 0.0
    assert a.deflection_m[-1] == pytest.approx(b.deflection_m[-1], rel=1e-6)


# -------------------------------------------------------------------------- vacuum along the rod
def test_each_node_carries_the_backbone_at_its_own_vacuum_level():
    weak = (0.0, [0.0, 0.1, 0.3], [0.0, 2e-4, 3e-4])
    strong = (1.0, [0.0, 0.05, 0.2, 0.6], [0.0, 5e-4, 8e-4, 9e-4])
    law = section_law_from_backbones([weak, strong])
    rod = cantilever(21)
    profile = half_jammed(1.0, 0.0, rod.length)
    section = section_of(rod, law, profile)
    jammed = rod.s_nodes[1:-1] < rod.length / 2
    for kappa in (0.03, 0.05, 0.17, 0.45, 1.2, -0.25):
        # from the virgin state, one step to kappa: each node on its own level's backbone
        m, _ = section.response(np.full(len(jammed), kappa))
        expected = np.where(jammed, backbone(*strong[1:], kappa), backbone(*weak[1:], kappa))
        assert m == pytest.approx(expected, rel=1e-12)
    # at v = 0.5 the node's backbone is the mean of the two at equal curvature
    mid = section_of(rod, law, 0.5)
    assert mid.initial_slope[0] == pytest.approx(0.5 * (2e-3 + 1e-2), rel=1e-12)
    # sag under its own weight, elastic (clamp moment w L^2 / 2 below both yield moments), against
    # the stepped cantilever by unit load: delta = int_0^L w (L - s)^3 / (2 EI(s)) ds, the step at the
    # boundary of the last jammed node's Voronoi cell (where the discrete EI changes)
    w_line = 0.001
    s_b = rod.s_nodes[1:-1][jammed][-1] + rod.dx / 2
    for prof, ei_near, ei_far in ((profile, 1e-2, 2e-3), (half_jammed(0.0, 1.0, rod.length), 2e-3, 1e-2)):
        res = solve_protocol(rod, law, LoadProtocol(), v_profile=prof, gravity=(0, -9.81, 0),
                             sleeve_line_density=w_line)
        w = 9.81 * w_line
        ref = (quad(lambda x: w * (L - x) ** 3 / (2 * ei_near), 0, s_b)[0]
               + quad(lambda x: w * (L - x) ** 3 / (2 * ei_far), s_b, L)[0])
        # 0.5 %: dx^2 at N = 21 and the lumped tip mass
        assert -res.static[-1, 1] == pytest.approx(ref, rel=0.005)


# ------------------------------------------------------------------------------------ bad input
def test_a_load_step_that_does_not_converge_is_cut_then_named():
    # one Newton iteration per attempt cannot reach any loaded equilibrium (the unloaded start,
    # with zero residual, can): the first load step is cut MAX_CUTS times, then named
    protocol = LoadProtocol(load_max=1.5 * P_Y, cycles=1, steps_per_phase=10)
    with pytest.raises(ProtocolConvergenceError,
                       match=r"load step 1 of 20 \(phase 'load', t = 0.0\d+ s, load 0.000\d+ N\): no equilibrium") as info:
        solve_protocol(cantilever(21), bilinear(), protocol, gravity=(0, 0, 0), max_iter=1)
    err = info.value
    assert (err.step, err.n_steps, err.phase) == (1, 20, "load")
    assert err.load == pytest.approx(1.5 * P_Y * protocol.wave(0.1), rel=1e-12)
    assert err.partial is not None and len(err.partial.time_s) == 1      # the start only
    # a dead load past the section's strength still has an equilibrium: the rod swings towards the
    # load until the arm is short enough; a perfectly plastic clamp gets there
    plastic = section_law_from_backbones([(1.0, [0.0, KAPPA_Y, 10 * KAPPA_Y], [0.0, M_Y, M_Y])])
    rod = cantilever(21)
    res = solve_protocol(rod, plastic, LoadProtocol(load_max=1.5 * P_Y, end="peak"), gravity=(0, 0, 0))
    x = res.positions[-1]
    m1, kb1 = res.moment[-1][0], res.curvature[-1][0] * rod.dx
    assert abs(m1) == pytest.approx(M_Y, rel=1e-12)                 # the clamp node is fully plastic
    # virtual work of a rigid turn of the rod beyond node 1: P x arm = M_1 d kb / d phi = M_1 (1 + kb^2 / 4)
    assert 1.5 * P_Y * (x[-1, 0] - x[1, 0]) == pytest.approx(abs(m1) * (1 + kb1**2 / 4), rel=1e-6)


@pytest.mark.parametrize("kwargs,message", [
    (dict(gravity=(0, -9.81, 0.5)), r"gravity = \[0.0, -9.81, 0.5\] has a z component"),
    (dict(protocol=LoadProtocol(load_max=0.01, direction=(0, -1, 1))), r"load direction \(load_direction\)"),
    (dict(protocol=LoadProtocol(tip_force=(0, 0, 0.01))), r"tip_force = \[0.0, 0.0, 0.01\] has a z component"),
])
def test_a_protocol_the_planar_rod_cannot_carry_is_named(kwargs, message):
    protocol = kwargs.pop("protocol", LoadProtocol())
    with pytest.raises(ValueError, match=message):
        solve_protocol(Rod(n_nodes=11, length=L, EI=EI, dim=3), bilinear(), protocol, **kwargs)


@pytest.mark.parametrize("kwargs,message", [
    (dict(mode="torque"), r"mode \(load_mode\) = 'torque'"),
    (dict(shape="square"), r"shape \(load_shape\) = 'square'"),
    (dict(cycles=0), r"cycles \(load_cycles\) = 0"),
    (dict(rate=0.0), r"rate \(load_rate\) = 0.0 must be positive"),
    (dict(mode="displacement"), r"load_max = 0 with mode 'displacement'"),
    (dict(load_max=-1.0), r"load_max = -1.0"),
])
def test_bad_protocols_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LoadProtocol(**kwargs)
