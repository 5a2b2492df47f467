"""Newton solver: vacuum levels and the ground against closed-form linear theory.

References (small loads, alpha = P L^2 / EI = 1e-3, so the geometric nonlinearity ~ alpha^2
is 1e-6): a uniform level scales EI by the law's factor, so the tip deflection is
P L^3 / (3 EI (1 + g v^n)); a stepped rod (EI_p on [0, a], EI_d on [a, L]) deflects
P / 3 [(L^3 - (L - a)^3) / EI_p + (L - a)^3 / EI_d] (unit-load method, M = P (L - s));
a tip resting on a penalty ground is the free cantilever and the penalty spring in series.
The clamp-at-midpoint rod is 1.6e-4 stiffer than the continuum at N = 41 (1.6e-4 measured
against P L^3 / 3 EI): tolerance 0.5 % for the closed forms.
"""
import numpy as np
import pytest

from postproc.newton import Rod, StiffnessLaw, solve

EI, L = 1e-4, 0.2
P = 1e-3 * EI / L**2
LAW = StiffnessLaw(gain=11.17, exponent=0.614, axial_gain=0.0)  # the membrane law's shape


def rod(n=41):
    return Rod(n_nodes=n, length=L, EA=1e3, EI=EI, line_density=0.0)


@pytest.mark.parametrize("v", [0.0, 0.25, 0.5, 1.0])
def test_uniform_level_deflects_as_the_scaled_cantilever(v):
    sol = solve(rod(), gravity=(0, 0, 0), tip_force=(0, -P, 0), v_profile=v, stiffness_law=LAW)
    factor = 1 + 11.17 * v**0.614
    assert -sol.tip[1] == pytest.approx(P * L**3 / (3 * EI * factor), rel=5e-3)


@pytest.mark.parametrize("v_prox, v_dist", [(0.0, 1.0), (1.0, 0.0), (0.25, 0.75)])
def test_stepped_levels_deflect_as_the_stepped_cantilever(v_prox, v_dist):
    # The step sits on a node-region boundary (a = 20 dx: node k covers [(k-1) dx, k dx] of the
    # span, and takes v(s_k) at its centre), so the rod represents exactly the stepped profile.
    r = rod()
    a = 20 * r.dx
    profile = lambda s: np.where(np.asarray(s) < a, v_prox, v_dist)  # noqa: E731
    sol = solve(r, gravity=(0, 0, 0), tip_force=(0, -P, 0), v_profile=profile, stiffness_law=LAW)
    ei_p, ei_d = (EI * (1 + 11.17 * v**0.614) for v in (v_prox, v_dist))
    ref = P / 3 * ((L**3 - (L - a) ** 3) / ei_p + (L - a) ** 3 / ei_d)
    assert -sol.tip[1] == pytest.approx(ref, rel=5e-3)


def test_tip_resting_on_the_ground_is_the_cantilever_and_penalty_in_series():
    # Ground half-way down the free deflection d0 = P c (c = L^3 / 3 EI), penalty k = 100 / c:
    # the tip sinks pen = (P c - d0/2) / (1 + k c) into it and only the tip touches (the
    # deflection grows toward the tip). Closed form: tip y = -(d0/2 + pen) at 0.5 %. With the
    # discrete rod's own compliance c_d (a free solve) superposition is exact for the linear
    # rod: pen and the ground energy k pen^2 / 2 to 1e-5 (nonlinearity 1e-6, residual 1e-8).
    c = L**3 / (3 * EI)
    k, ground = 100 / c, -0.5 * P * c
    r = rod()
    sol = solve(r, gravity=(0, 0, 0), tip_force=(0, -P, 0), ground=ground, ground_stiffness=k)
    pen = (P * c + ground) / (1 + k * c)
    assert sol.tip[1] == pytest.approx(ground - pen, rel=5e-3)
    depth = np.maximum(ground - sol.positions[2:, 1], 0.0)
    assert np.count_nonzero(depth) == 1 and depth[-1] > 0
    c_d = -solve(r, gravity=(0, 0, 0), tip_force=(0, -P, 0)).tip[1] / P
    pen_d = (P * c_d + ground) / (1 + k * c_d)
    assert depth[-1] == pytest.approx(pen_d, rel=1e-5)
    assert sol.ground_energy == pytest.approx(0.5 * k * pen_d**2, rel=1e-5)
