"""Analytic gradient and Hessian of the rod energies against independent references.

References: central finite differences of the energy *values* of postproc.geometry
(the shared definition, also used by the C++ fix), and the published mae-263F test
vector (docs/verification.md, "Discrete-elastic-rod test vector"), which is rounded to 4-5 digits: rtol 2e-3.
"""
import numpy as np
import pytest

from postproc import geometry
from postproc.newton import Rod
from postproc.newton.energies import BendEnergy, StretchEnergy, assemble_dense
from postproc.newton.solver import _System


def _bent(n, dim, seed):
    rng = np.random.default_rng(seed)
    steps = np.zeros((n - 1, 3))
    steps[:, 0] = 1.0
    steps[:, :dim] += 0.4 * rng.normal(size=(n - 1, dim))
    x = np.zeros((n, 3))
    x[1:] = np.cumsum(0.05 * steps, axis=0)
    return x


def _fd(fun, x, h):
    """Central differences of fun (scalar or vector valued) over every coordinate of x."""
    flat = x.reshape(-1)
    cols = []
    for k in range(flat.size):
        xp, xm = flat.copy(), flat.copy()
        xp[k] += h
        xm[k] -= h
        cols.append((np.asarray(fun(xp.reshape(x.shape))) - np.asarray(fun(xm.reshape(x.shape)))) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("seed", [0, 1])
def test_gradient_hessian_match_finite_differences(dim, seed):
    # FD with h = 1e-6 m on edges of 5 cm: truncation ~ h^2 relative, round-off ~ 1e-16/h:
    # agreement to 1e-6 of the largest entry is a strict check of every term.
    n = 7
    x = _bent(n, dim, seed)
    rng = np.random.default_rng(seed + 10)
    rest = 0.05 * rng.uniform(0.9, 1.1, n - 1)
    kbond = rng.uniform(1e2, 2e2, n - 1)
    EI = rng.uniform(1e-4, 2e-4, n - 2)
    cases = [
        (StretchEnergy(kbond, rest), lambda y: geometry.stretch_energy(y, kbond, rest)),
        (BendEnergy(EI, rest), lambda y: geometry.bend_energy(y, EI, rest)),
    ]
    for energy, reference in cases:
        g, H = assemble_dense(energy, x)
        g_fd = _fd(reference, x, 1e-6)
        H_fd = _fd(lambda y: assemble_dense(energy, y)[0], x, 1e-6)
        assert np.allclose(g, g_fd, rtol=0, atol=1e-6 * np.abs(g).max())
        assert np.allclose(H, H_fd, rtol=0, atol=1e-6 * np.abs(H).max())
        assert np.allclose(H, H.T, atol=1e-12 * np.abs(H).max())
        if dim == 2:  # planar configuration: no force and no coupling out of the plane
            assert np.abs(g[2::3]).max() < 1e-12 * np.abs(g).max()


def test_mae263f_bending_and_stretching_vector():
    q = np.array([0.0062, -0.0420, 0.0500, -0.0661, 0.0938, -0.0420])
    x = np.zeros((3, 3))
    x[:, :2] = q.reshape(3, 2)
    planar = [0, 1, 3, 4, 6, 7]
    g, H = assemble_dense(BendEnergy(np.array([7.8540e-4]), np.array([0.05, 0.05])), x)
    force = -g[planar]
    jac = -H[np.ix_(planar, planar)]
    expected = np.array([-0.2174, -0.3948, 0.0, 0.7897, 0.2174, -0.3948])
    assert np.allclose(force, expected, rtol=2e-3, atol=2e-3 * 0.7897)
    assert jac[0, 0] == pytest.approx(-11.2515, rel=2e-3)
    assert jac[3, 3] == pytest.approx(-32.7448, rel=2e-3)
    gs, Hs = assemble_dense(StretchEnergy(np.array([3.1416e3 / 0.05]), np.array([0.05])), x[:2])
    assert np.allclose(gs[[0, 1, 3, 4]], [0.4129, -0.2272, -0.4129, 0.2272], rtol=2e-3)
    assert Hs[0, 0] == pytest.approx(4.8228e4, rel=2e-3)


def test_bending_hessian_at_straight_lifts_transverse_zero_modes():
    # docs/verification.md, "Straight chain spectrum": a 6-node chain with two nodes clamped has 4 transverse
    # zero modes with springs alone; bending (EI = 1e-3) makes the Hessian positive definite.
    rod = Rod(n_nodes=6, length=4.5, EA=10.0, EI=0.0, line_density=0.0)
    sys0 = _System(rod, np.zeros((6, 3)), None, 1.0, 0.0)
    q = sys0.x_ref.reshape(-1)[sys0.free]

    def dense(system):
        _, ab = system.gradient(q, 0.0)
        n, u = system.n, system.u
        H = np.zeros((n, n))
        for k in range(u + 1):  # upper band storage: ab[u + i - j, j] = H[i, j]
            off = u - k
            H[np.arange(n - off), np.arange(off, n)] = ab[k, off:]
        return np.triu(H) + np.triu(H, 1).T

    ev0 = np.linalg.eigvalsh(dense(sys0))
    assert np.sum(np.abs(ev0) < 1e-12) == 4
    assert np.allclose(ev0[4:], [1.21, 10.0, 23.5, 35.3], rtol=5e-3)  # quoted to 3 figures
    rod_b = Rod(n_nodes=6, length=4.5, EA=10.0, EI=1e-3, line_density=0.0)
    sys_b = _System(rod_b, np.zeros((6, 3)), None, 1.0, 0.0)
    H = dense(sys_b)
    # At the straight state transverse (bending) and axial (spring) modes decouple, so the
    # transverse eigenvalues are exactly proportional to EI: the lowest is 0.020636 EI / (1 N m^2),
    # 2.06e-5 at EI = 1e-3 (docs/verification.md, "Straight chain spectrum").
    lowest = np.linalg.eigvalsh(H).min()
    assert lowest == pytest.approx(0.0206 * 1e-3, rel=3e-3)
    # and the band assembly equals the dense assembly of both energies on the free DOFs
    x = rod_b.reference_positions()
    dense_full = sum(assemble_dense(e, x)[1] for e in sys_b.energies)
    assert np.allclose(H, dense_full[np.ix_(sys_b.free, sys_b.free)], atol=1e-12)
