"""The seed report's core (docs/model.md, "Scene"): far past small deflection, from the straight rod.

L = 0.15 m, r = 5 mm, rho = 900 kg/m3, E = 50 kPa: gamma = w L^3 / EI ~ 95 under its own
weight, ~ 550 with the sleeve's 126 beads (r = 4 mm, 1500 kg/m3) carried by the core.
References: the gamma values from the parameters; the envelope theorem for the load
path (d Pi*/d lam = -f . (x*(lam) - x_ref) <= 0 when every node moves along gravity, so
the equilibrium potential must fall monotonically); and monotonicity in the stiffness.
"""
import numpy as np
import pytest

from postproc.newton import ConvergenceError, Rod, StiffnessLaw, half_jammed, solve

L, R = 0.15, 0.005
SLEEVE = 126 * (4 / 3) * np.pi * 0.004**3 * 1500 / L  # kg/m


def core(n=21, dim=2):
    return Rod.from_material(n, L, R, 900.0, 5e4, dim=dim)


@pytest.mark.parametrize("sleeve, gamma", [(0.0, 95.35), (SLEEVE, 551.0)])
def test_report_core_hangs_under_its_weight(sleeve, gamma):
    rod = core()
    w = (rod.line_density + sleeve) * 9.81
    assert w * L**3 / rod.EI_node[0] == pytest.approx(gamma, rel=1e-3)
    sol = solve(rod, sleeve_line_density=sleeve, n_load_steps=16)
    assert sol.converged and sol.residual < 1e-6
    assert sol.n_load_steps >= 5
    assert sol.tip[1] < -0.9 * L  # hangs below the base, nearly vertical
    assert np.all(np.diff(sol.energy_history) < 0)
    assert abs(sol.energy_history[0]) < 1e-20 and sol.load_history[-1] == 1.0
    # at equilibrium the elastic energy is half the load's work for a linear system; here
    # only the sign relation holds: Pi = U - W < 0 and U > 0
    assert sol.stretch_energy > 0 and sol.bend_energy > 0 and sol.energy < 0


def test_3d_report_core_agrees_with_2d():
    s2 = solve(core(dim=2), sleeve_line_density=SLEEVE)
    s3 = solve(core(dim=3), sleeve_line_density=SLEEVE)
    assert np.allclose(s3.positions, s2.positions, atol=1e-9)


@pytest.mark.parametrize("profile", ["uniform", "half"])
def test_vacuum_levels_stiffen_monotonically(profile):
    levels = np.linspace(0.0, 1.0, 6)
    deflection = []
    for v in levels:
        vp = v if profile == "uniform" else half_jammed(0.0, v, L)
        sol = solve(core(), v_profile=vp)
        assert sol.converged
        deflection.append(np.linalg.norm(sol.tip - [L, 0, 0]))
    deflection = np.array(deflection)
    assert np.all(np.diff(deflection) < -1e-7)  # solver precision is ~1e-10 m
    if profile == "half":  # stiffening half the rod helps less than stiffening all of it
        uniform_1 = solve(core(), v_profile=1.0)
        assert deflection[-1] > np.linalg.norm(uniform_1.tip - [L, 0, 0])


def test_sleeve_loaded_rod_converges_at_every_level():
    for v in np.linspace(0.0, 1.0, 6):
        for vp in (v, half_jammed(0.0, v, L)):
            assert solve(core(), sleeve_line_density=SLEEVE, v_profile=vp).converged


def test_vacuum_law_scales_stiffness_as_documented():
    law = StiffnessLaw(gain=20.0, exponent=2.0, axial_gain=1.0)
    rod = core(n=11).with_vacuum(0.5, law)
    assert np.allclose(rod.EI_node, core(n=11).EI_node * (1 + 20 * 0.25))
    assert np.allclose(rod.EA_edge, core(n=11).EA_edge * (1 + 0.25))


def test_zero_stiffness_raises_convergence_error():
    rod = Rod(n_nodes=11, length=L, EA=0.0, EI=0.0, line_density=0.07)
    with pytest.raises(ConvergenceError) as info:
        solve(rod, max_iter=20)
    assert isinstance(info.value, RuntimeError)
    assert len(info.value.residual_history) > 0
    assert info.value.load_factor == 0.0


def test_ground_contact_holds_the_rod_within_the_penalty_tolerance():
    ground, k_ground = -0.03, 1e4
    rod = core()
    sol = solve(rod, sleeve_line_density=SLEEVE, ground=ground, ground_stiffness=k_ground,
                contact_radius=R)
    weight = (rod.line_density + SLEEVE) * 9.81 * L
    # no node can press on the ground with more than the whole weight: penetration <= W / k
    tolerance = weight / k_ground
    lowest = sol.positions[:, 1].min() - R
    assert lowest > ground - tolerance
    assert sol.tip[1] - R < ground + 1e-3  # and the tip does lie on the floor (seed's finding)
    assert sol.ground_energy > 0
    # the reaction balances what the clamp does not carry: vertical equilibrium of the free nodes
    pen = np.maximum(ground + R - sol.positions[2:, 1], 0)
    assert k_ground * pen.sum() < weight


def test_bending_free_chain_is_the_seeds_singular_case_but_still_solvable():
    # EI = 0: transverse stiffness vanishes at the straight state (docs/model.md, "Quasi-static model");
    # the Levenberg-Marquardt fallback must still reach the hanging chain, which is vertical.
    rod = Rod.from_material(11, L, R, 900.0, 5e4, bend=False)
    sol = solve(rod)
    assert sol.converged
    x = sol.positions[2:]
    assert np.allclose(x[:, 0], x[0, 0], atol=1e-6)  # straight down below node 2


def test_dim2_rejects_out_of_plane_loads():
    with pytest.raises(ValueError, match="x-y plane"):
        solve(core(), tip_force=(0, 0, 1e-3))
