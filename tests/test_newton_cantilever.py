"""Newton solver against cantilever references (docs/verification.md, "Linear cantilever" to "Post-buckled column").

Tolerance 0.5 % everywhere: the discretisation error of the clamp-at-midpoint
convention is ~0.1 % at N = 41 (docs/verification.md, "Clamp position"), so 0.5 % separates a correct
solver from a wrong clamp convention (~4 %) or a wrong energy factor (>= 100 %).
EA is chosen so that axial strain (P/EA <= 1e-4) is negligible against the tables,
which are for an inextensible rod.
"""
import numpy as np
import pytest

from postproc.newton import Rod, solve

EI = 1e-4
L = 0.2


def test_small_tip_load_matches_linear_theory():
    P = 1e-3 * EI / L**2  # alpha = 1e-3: geometric nonlinearity ~ alpha^2, far below 0.5 %
    rod = Rod(n_nodes=21, length=L, EA=1e3, EI=EI, line_density=0.0)
    sol = solve(rod, gravity=(0, 0, 0), tip_force=(0, -P, 0))
    assert sol.converged
    assert -sol.tip[1] == pytest.approx(P * L**3 / (3 * EI), rel=5e-3)
    # Slope of the last edge. Against the tip slope P L^2 / (2 EI) it is read half an edge early,
    # O(dx / L): 0.07 % at N = 21, tolerance 0.5 %. Against the linear-theory slope
    # P (L s - s^2 / 2) / EI at the edge's midpoint s = L - dx/2 it agrees to 9e-9 (measured):
    # the 0.07 % is where the slope is read, not solver error. Tolerance 1e-6 (the geometric
    # nonlinearity at alpha = 1e-3 is ~ alpha^2).
    e = sol.positions[-1] - sol.positions[-2]
    assert -e[1] / e[0] == pytest.approx(P * L**2 / (2 * EI), rel=5e-3)
    s_mid = L - rod.dx / 2
    assert -e[1] / e[0] == pytest.approx(P * (L * s_mid - s_mid**2 / 2) / EI, rel=1e-6)


def test_small_uniform_load_matches_linear_theory():
    w = 1e-3 * EI / L**3  # gamma = 1e-3
    rod = Rod(n_nodes=41, length=L, EA=1e3, EI=EI, line_density=w / 9.81)
    sol = solve(rod)
    assert -sol.tip[1] == pytest.approx(w * L**4 / (8 * EI), rel=5e-3)


# alpha = P L^2 / EI: (delta_v / L, (L - x_tip) / L), docs/verification.md "Tip-load elastica"
TIP_ELASTICA = {1: (0.30172, 0.05643), 3: (0.60325, 0.25442), 5: (0.71379, 0.38763), 10: (0.81061, 0.55500)}
# gamma = w L^3 / EI: (delta_v / L, (L - x_tip) / L), heavy elastica table
HEAVY_ELASTICA = {1: (0.12347, 0.00875), 3: (0.33965, 0.06849), 8: (0.64063, 0.27558), 20: (0.82988, 0.55477)}


@pytest.mark.parametrize("alpha", sorted(TIP_ELASTICA))
def test_tip_load_elastica(alpha):
    rod = Rod(n_nodes=41, length=L, EA=1e3, EI=EI, line_density=0.0)
    sol = solve(rod, gravity=(0, 0, 0), tip_force=(0, -alpha * EI / L**2, 0))
    dv, dx = TIP_ELASTICA[alpha]
    assert -sol.tip[1] / L == pytest.approx(dv, rel=5e-3)
    assert (L - sol.tip[0]) / L == pytest.approx(dx, rel=5e-3)


@pytest.mark.parametrize("gamma", sorted(HEAVY_ELASTICA))
def test_heavy_elastica(gamma):
    rod = Rod(n_nodes=41, length=L, EA=1e3, EI=EI, line_density=gamma * EI / L**3 / 9.81)
    sol = solve(rod)
    dv, dx = HEAVY_ELASTICA[gamma]
    assert -sol.tip[1] / L == pytest.approx(dv, rel=5e-3)
    assert (L - sol.tip[0]) / L == pytest.approx(dx, rel=5e-3)


def test_3d_rod_loaded_out_of_plane_matches_the_planar_elastica():
    # An isotropic rod: a load in any direction normal to the axis gives the same elastica,
    # turned about x. alpha = 3 along (0, -cos 30deg, sin 30deg).
    alpha, ang = 3.0, np.deg2rad(30.0)
    P = alpha * EI / L**2
    rod = Rod(n_nodes=41, length=L, EA=1e3, EI=EI, line_density=0.0, dim=3)
    sol = solve(rod, gravity=(0, 0, 0), tip_force=(0, -P * np.cos(ang), P * np.sin(ang)))
    dv, dx = TIP_ELASTICA[3]
    assert np.hypot(sol.tip[1], sol.tip[2]) / L == pytest.approx(dv, rel=5e-3)
    assert (L - sol.tip[0]) / L == pytest.approx(dx, rel=5e-3)
    # the deflection stays in the plane of the load
    assert np.arctan2(sol.tip[2], -sol.tip[1]) == pytest.approx(ang, abs=1e-6)


def test_clamp_convention_rod_starts_at_origin_along_x():
    rod = Rod(n_nodes=11, length=0.3)
    x = rod.reference_positions()
    assert x[-1, 0] == pytest.approx(0.3)
    assert 0.5 * (x[0, 0] + x[1, 0]) == pytest.approx(0.0, abs=1e-15)
    assert np.allclose(np.diff(x[:, 0]), 0.3 / 9.5)
    # lumped masses: interior dx, tip dx/2, so the free nodes 2..N-1 carry (N - 2.5) dx = L - dx;
    # the first dx of the span (0 <= s <= dx) is lumped on the held node 1
    m = rod.node_masses()
    assert m[2:].sum() == pytest.approx(rod.line_density * (0.3 - rod.dx))
    assert m.sum() == pytest.approx(rod.line_density * (rod.n_nodes - 1) * rod.dx)


@pytest.mark.parametrize("alpha", [3.0, 5.0])
def test_post_buckled_cantilever_matches_euler_elastica(alpha):
    # Axial compression past the Euler load alpha_cr = pi^2/4: the straight state is a saddle,
    # so Newton meets an indefinite Hessian (Levenberg-Marquardt path). A 0.1 % lateral
    # imperfection selects the branch. Reference: Euler's elastica for a clamped-free column,
    # alpha = K(m)^2, lateral tip deflection 2 p L / K, axial tip position (2 E(m)/K - 1) L,
    # p^2 = m (elliptic integrals). Tolerance 0.5 % of L (x_tip is only 0.06 L at alpha = 5).
    from scipy.optimize import brentq
    from scipy.special import ellipe, ellipk

    m = brentq(lambda m: ellipk(m) - np.sqrt(alpha), 1e-9, 1 - 1e-12)
    K, E = ellipk(m), ellipe(m)
    P = alpha * EI / L**2
    rod = Rod(n_nodes=41, length=L, EA=1e3, EI=EI, line_density=0.0)
    sol = solve(rod, gravity=(0, 0, 0), tip_force=(-P, -1e-3 * P, 0))
    assert -sol.tip[1] / L == pytest.approx(2 * np.sqrt(m) / K, abs=5e-3)
    assert sol.tip[0] / L == pytest.approx(2 * E / K - 1, abs=5e-3)
