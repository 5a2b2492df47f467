"""The solver's fast path: the fused RodKernel, the planar reduction, the load strategy.

References: the element energies' dense assembly (``assemble_dense``, itself checked
against finite differences in test_newton_energies.py) and ``postproc.geometry``'s
energy values; the full continuation path (``n_load_steps=8``, the former default).
"""
import numpy as np
import pytest

from postproc import geometry
from postproc.newton import Rod, solve
from postproc.newton.energies import BendEnergy, RodKernel, StretchEnergy, assemble_dense


def _band_to_dense(ab, u):
    n = ab.shape[1]
    H = np.zeros((n, n))
    for k in range(u + 1):  # upper band storage: ab[u + i - j, j] = H[i, j]
        off = u - k
        H[np.arange(n - off), np.arange(off, n)] = ab[k, off:]
    return np.triu(H) + np.triu(H, 1).T


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("bend", [True, False])
def test_kernel_equals_the_dense_element_assembly(dim, bend):
    rng = np.random.default_rng(3 + dim)
    n = 9
    steps = np.zeros((n - 1, 3))
    steps[:, 0] = 1.0
    steps[:, :dim] += 0.4 * rng.normal(size=(n - 1, dim))
    x = np.zeros((n, 3))
    x[1:] = np.cumsum(0.05 * steps, axis=0)
    rest = 0.05 * rng.uniform(0.9, 1.1, n - 1)
    kbond = rng.uniform(1e2, 2e2, n - 1)
    EI = rng.uniform(1e-4, 2e-4, n - 2)
    kernel = RodKernel(kbond, rest, EI if bend else None, dim)
    X = x[:, :dim].copy()
    es, eb = kernel.energy(X)
    assert es == pytest.approx(geometry.stretch_energy(x, kbond, rest), rel=1e-13)
    assert eb == pytest.approx(geometry.bend_energy(x, EI, rest) if bend else 0.0, rel=1e-13)
    energies = [StretchEnergy(kbond, rest)] + ([BendEnergy(EI, rest)] if bend else [])
    g_ref = sum(assemble_dense(en, x)[0] for en in energies)
    H_ref = sum(assemble_dense(en, x)[1] for en in energies)
    free = (3 * np.arange(2, n)[:, None] + np.arange(dim)).reshape(-1)
    g, ab = kernel.grad_hess(X)
    assert ab.shape == (3 * dim, dim * (n - 2))
    assert np.allclose(g, g_ref[free], rtol=0, atol=1e-12 * np.abs(g_ref).max())
    H = _band_to_dense(ab, kernel.u)
    assert np.allclose(H, H_ref[np.ix_(free, free)], rtol=0, atol=1e-12 * np.abs(H_ref).max())
    g2, none = kernel.grad_hess(X, with_hessian=False)
    assert none is None and np.array_equal(g2, g)


def test_kernel_energy_is_infinite_at_a_fold_back():
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    kernel = RodKernel(np.ones(3), np.ones(3), np.ones(2), 2)
    assert not np.isfinite(sum(kernel.energy(X)))


def test_planar_3d_problem_is_solved_in_plane_and_matches_2d():
    kw = dict(gravity=(0, -9.81, 0), tip_force=(0, -0.01, 0))
    s2 = solve(Rod(n_nodes=31, dim=2), **kw)
    s3 = solve(Rod(n_nodes=31, dim=3), **kw)
    assert np.array_equal(s3.positions[:, 2], np.zeros(31))
    assert np.allclose(s3.positions, s2.positions, atol=1e-12)
    # an out-of-plane load still moves z
    s3z = solve(Rod(n_nodes=31, dim=3), gravity=(0, -9.81, 0), tip_force=(0, 0, 0.01))
    assert s3z.tip[2] > 0.01


@pytest.mark.parametrize("rod, kw", [
    (Rod(n_nodes=41, length=0.2, EA=1e3, EI=1e-4, line_density=20 * 1e-4 / 0.2**3 / 9.81), {}),
    (Rod(n_nodes=21), dict(tip_force=(0, -0.01, 0))),
    (Rod.from_material(21, 0.15, 0.005, 900.0, 5e4, dim=3), dict(ground=-0.03, contact_radius=0.005)),
])
def test_full_load_first_reaches_the_continuation_equilibrium(rod, kw):
    auto = solve(rod, **kw)
    steps = solve(rod, n_load_steps=8, **kw)
    assert np.allclose(auto.positions, steps.positions, atol=1e-9 * rod.length)
    assert auto.iterations < steps.iterations


def test_failed_full_load_falls_back_to_continuation(monkeypatch):
    # the report's core (gamma ~ 95) needs ~10 iterations at the full load: with a budget
    # of 3 the first try fails, and continuation from the straight rod in increments of
    # 1/8 takes over, with the equilibrium potential falling along the load path
    import postproc.newton.solver as solver

    rod = Rod.from_material(21, 0.15, 0.005, 900.0, 5e4)
    reference = solve(rod)
    assert reference.n_load_steps == 1
    monkeypatch.setattr(solver, "FIRST_TRY_ITER", 3)
    sol = solve(rod)
    assert sol.converged and sol.n_load_steps > 1
    assert sol.load_history[1] == pytest.approx(1 / 8)
    assert np.all(np.diff(sol.energy_history) < 0)
    assert np.allclose(sol.positions, reference.positions, atol=1e-9 * rod.length)
    assert sol.iterations > reference.iterations + 3
