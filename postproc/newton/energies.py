"""Elastic energies of the discrete rod with analytic gradients and Hessians (DisMech style).

Each energy supplies only its *strain* per element and the strain's derivatives on
the element's stencil; ``element_grad_hess`` combines them with dE/ds and d2E/ds2:

    grad E_el = E'(s) grad s,     hess E_el = E''(s) grad s grad s^T + E'(s) hess s

(dismech-python, ``elastics/elastic_energy.py``). Energy *values* come from
``postproc.geometry`` (the one definition, shared with the C++ fix); the tests check
these derivatives against finite differences of those values.

Shapes: positions ``x`` are ``(N, 3)``; an energy with stencil of k nodes returns
per-element gradients ``(n_el, 3k)`` and Hessians ``(n_el, 3k, 3k)`` ordered
node-major (x, y, z of the first stencil node, then the second, ...).
"""
from __future__ import annotations

import functools

import numpy as np

from .. import geometry

_I3 = np.eye(3)


class StretchEnergy:
    """Axial springs 1/2 k_j (|e_j| - |e_bar_j|)^2 on the edges j = (j, j+1).

    Strain eps_j = |e_j| - |e_bar_j| (m); E = 1/2 k eps^2, k = EA / |e_bar| (N/m).
    d eps / d e = t,  d2 eps / d e2 = (I - t t^T) / |e|   (e = x_{j+1} - x_j, t = e/|e|).
    """

    def __init__(self, kbond: np.ndarray, rest_lengths: np.ndarray):
        self.kbond = np.asarray(kbond, dtype=float)          # (n_el,)
        self.rest_lengths = np.asarray(rest_lengths, dtype=float)  # (n_el,)
        n_el = self.rest_lengths.shape[0]
        self.nodes = np.stack([np.arange(n_el), np.arange(1, n_el + 1)], axis=1)  # (n_el, 2)

    def energy(self, x: np.ndarray) -> float:
        return float(geometry.stretch_energy(x, self.kbond, self.rest_lengths))

    def strain(self, x: np.ndarray) -> np.ndarray:
        return geometry.edge_lengths(x) - self.rest_lengths

    def grad_hess_strain(self, x: np.ndarray):
        """d eps/dq ``(n_el, 6)`` and d2 eps/dq2 ``(n_el, 6, 6)`` on (x_j, x_{j+1})."""
        e = geometry.edges(x)
        length = np.linalg.norm(e, axis=-1)
        t = e / length[:, None]
        g = np.concatenate([-t, t], axis=1)
        h_e = (_I3[None] - t[:, :, None] * t[:, None, :]) / length[:, None, None]
        h = np.empty((len(length), 6, 6))
        h[:, :3, :3] = h_e
        h[:, 3:, 3:] = h_e
        h[:, :3, 3:] = -h_e
        h[:, 3:, :3] = -h_e
        return g, h

    def energy_derivatives(self, strain: np.ndarray):
        """dE/deps = k eps and d2E/deps2 = k, each ``(n_el,)``."""
        return self.kbond * strain, self.kbond.copy()


# Map from the stencil's node DOFs (x_{i-1}, x_i, x_{i+1}) to its edges (a, b):
# a = x_i - x_{i-1}, b = x_{i+1} - x_i.   shape (6, 9)
_T_BEND = np.zeros((6, 9))
_T_BEND[0:3, 0:3] = -_I3
_T_BEND[0:3, 3:6] = _I3
_T_BEND[3:6, 3:6] = -_I3
_T_BEND[3:6, 6:9] = _I3


class BendEnergy:
    """Discrete-elastic-rod bending EI_i |(kappa b)_i|^2 / (|e_bar_{i-1}| + |e_bar_i|).

    Bergou et al. 2008; formula of ``geometry.bend_energy_per_node``. The strain is
    s_i = |(kappa b)_i|^2 (dimensionless) and E_i = c_i s_i with
    c_i = EI_i / (|e_bar_{i-1}| + |e_bar_i|), so E' = c and E'' = 0.

    Derivatives. With a = e_{i-1}, b = e_i, P = |a||b| and d = a.b, the identity
    |a x b|^2 = P^2 - d^2 gives

        s = 4 |a x b|^2 / (P + d)^2 = 4 (P - d) / (P + d) = 4 f(P, d)   (= 4 tan^2(phi/2)),

    a scalar function of two scalars, valid in 2-D and 3-D. With u = P + d:

        f_P = 2d/u^2, f_d = -2P/u^2, f_PP = -4d/u^3, f_Pd = 2(P - d)/u^3, f_dd = 4P/u^3
        dP/da = |b| t_a, dP/db = |a| t_b, dd/da = b, dd/db = a
        d2P/da2 = (|b|/|a|)(I - t_a t_a^T), d2P/db2 = (|a|/|b|)(I - t_b t_b^T),
        d2P/dadb = t_a t_b^T, d2d/dadb = I,  d2d/da2 = d2d/db2 = 0

    and the chain rule to the nodes through a = x_i - x_{i-1}, b = x_{i+1} - x_i.
    """

    def __init__(self, EI_node: np.ndarray, rest_lengths: np.ndarray):
        self.EI = np.asarray(EI_node, dtype=float)                 # (n_el,)
        self.rest_lengths = np.asarray(rest_lengths, dtype=float)  # (n_el + 1,)
        self.coef = self.EI / (self.rest_lengths[:-1] + self.rest_lengths[1:])
        n_el = self.EI.shape[0]
        i = np.arange(1, n_el + 1)
        self.nodes = np.stack([i - 1, i, i + 1], axis=1)           # (n_el, 3)

    def energy(self, x: np.ndarray) -> float:
        return float(geometry.bend_energy(x, self.EI, self.rest_lengths))

    def strain(self, x: np.ndarray) -> np.ndarray:
        kb = geometry.curvature_binormal(x)
        return np.einsum("nk,nk->n", kb, kb)

    def grad_hess_strain(self, x: np.ndarray):
        """ds/dq ``(n_el, 9)`` and d2s/dq2 ``(n_el, 9, 9)`` on (x_{i-1}, x_i, x_{i+1})."""
        e = geometry.edges(x)
        a, b = e[:-1], e[1:]
        la = np.linalg.norm(a, axis=-1)
        lb = np.linalg.norm(b, axis=-1)
        ta, tb = a / la[:, None], b / lb[:, None]
        P = la * lb
        d = np.einsum("nk,nk->n", a, b)
        u = P + d
        with np.errstate(divide="ignore", invalid="ignore"):
            fP, fd = 2 * d / u**2, -2 * P / u**2
            fPP, fPd, fdd = -4 * d / u**3, 2 * (P - d) / u**3, 4 * P / u**3
        n = len(P)
        gP = np.concatenate([lb[:, None] * ta, la[:, None] * tb], axis=1)  # (n, 6)
        gd = np.concatenate([b, a], axis=1)                                # (n, 6)
        HP = np.zeros((n, 6, 6))
        HP[:, :3, :3] = (lb / la)[:, None, None] * (_I3 - ta[:, :, None] * ta[:, None, :])
        HP[:, 3:, 3:] = (la / lb)[:, None, None] * (_I3 - tb[:, :, None] * tb[:, None, :])
        HP[:, :3, 3:] = ta[:, :, None] * tb[:, None, :]
        HP[:, 3:, :3] = tb[:, :, None] * ta[:, None, :]
        Hd = np.zeros((6, 6))
        Hd[:3, 3:] = _I3
        Hd[3:, :3] = _I3
        outer = lambda p, q: p[:, :, None] * q[:, None, :]  # noqa: E731
        g_e = 4 * (fP[:, None] * gP + fd[:, None] * gd)
        h_e = 4 * (fPP[:, None, None] * outer(gP, gP)
                   + fPd[:, None, None] * (outer(gP, gd) + outer(gd, gP))
                   + fdd[:, None, None] * outer(gd, gd)
                   + fP[:, None, None] * HP + fd[:, None, None] * Hd[None])
        g = g_e @ _T_BEND                                   # (n, 9)
        h = np.einsum("ji,njk,kl->nil", _T_BEND, h_e, _T_BEND, optimize=True)
        return g, h

    def energy_derivatives(self, strain: np.ndarray):
        """dE/ds = c and d2E/ds2 = 0, each ``(n_el,)``."""
        return self.coef.copy(), np.zeros_like(self.coef)


def element_grad_hess(energy, x: np.ndarray):
    """Per-element gradient ``(n_el, 3k)`` and Hessian ``(n_el, 3k, 3k)`` of an energy."""
    s = energy.strain(x)
    gs, hs = energy.grad_hess_strain(x)
    d1, d2 = energy.energy_derivatives(s)
    g = d1[:, None] * gs
    h = d2[:, None, None] * gs[:, :, None] * gs[:, None, :] + d1[:, None, None] * hs
    return g, h


def assemble_dense(energy, x: np.ndarray):
    """Full gradient ``(3N,)`` and dense Hessian ``(3N, 3N)`` of one energy (for tests and small N)."""
    n = x.shape[0]
    g_el, h_el = element_grad_hess(energy, x)
    dofs = (3 * energy.nodes[:, :, None] + np.arange(3)).reshape(len(energy.nodes), -1)
    g = np.zeros(3 * n)
    np.add.at(g, dofs, g_el)
    h = np.zeros((3 * n, 3 * n))
    np.add.at(h, (dofs[:, :, None], dofs[:, None, :]), h_el)
    return g, h


@functools.lru_cache(maxsize=32)
def _band_index(nf: int, D: int) -> np.ndarray:
    """Scatter of the node blocks B[f, m] = H_{f, f+m} ``(nf, 3, D, D)`` into upper band storage.

    Flat indices into ``ab.reshape(-1)`` (``ab`` of shape ``(3D, D nf)``); entries outside
    the matrix or below the diagonal go to a dummy slot at the end, ``3 D * D nf``.
    """
    n, u = D * nf, 3 * D - 1
    f, m, r, c = np.meshgrid(np.arange(nf), np.arange(3), np.arange(D), np.arange(D), indexing="ij")
    flat = (u - D * m + r - c) * n + D * (f + m) + c
    ok = (f + m < nf) & ((m > 0) | (r <= c))
    out = np.where(ok, flat, (u + 1) * n).reshape(-1)
    out.setflags(write=False)
    return out


class RodKernel:
    """Stretch + bending energy, gradient and banded Hessian of a clamped rod in one pass.

    The solver's fast path: the same energies as ``StretchEnergy`` and ``BendEnergy``
    (the tests check it against ``assemble_dense`` and ``postproc.geometry``), but
    written edge by edge so that an iteration costs a few dozen numpy calls whatever N,
    with no per-element scatter.

    Positions are ``X`` ``(N, D)``: the first D coordinates of the nodes (D = 2 for a
    planar problem, 3 in space). Nodes 0 and 1 are held; the unknowns are nodes
    2..N-1, node-major, n = D (N - 2) of them.

    Derivatives are taken with respect to the edges e_j = x_{j+1} - x_j first:
    F_j = dE/de_j ``(N-1, D)``, and the edge Hessian, block tridiagonal with diagonal
    blocks D_j and off-diagonal blocks O_j = d2E/de_j de_{j+1} (bending couples two
    consecutive edges). The node quantities follow from de_j = dx_{j+1} - dx_j:

        g_k = F_{k-1} - F_k
        H_kk = D_{k-1} + D_k - O_{k-1} - O_{k-1}^T,  H_k,k+1 = O_{k-1} - D_k + O_k,
        H_k,k+2 = -O_k

    (block pentadiagonal: half-bandwidth 3 D - 1 in upper band storage
    ``ab[u + i - j, j] = H[i, j]``, filled by one precomputed scatter).
    The bending terms are those of ``BendEnergy`` (s = 4 (P - d)/(P + d)).
    """

    def __init__(self, kbond: np.ndarray, rest_lengths: np.ndarray, EI_node, dim: int):
        self.k = np.asarray(kbond, dtype=float)                # (N-1,)
        self.l0 = np.asarray(rest_lengths, dtype=float)        # (N-1,)
        n_nodes = self.l0.shape[0] + 1
        self.dim = D = int(dim)
        self.bend = EI_node is not None and np.any(np.asarray(EI_node) > 0)
        if self.bend:
            ei = np.asarray(EI_node, dtype=float)
            self.coef = ei / (self.l0[:-1] + self.l0[1:])      # E_i = coef_i s_i
            self.coef4 = 4.0 * self.coef
        self.nf = nf = n_nodes - 2
        self.n = n = D * nf
        self.u = u = 3 * D - 1
        self.eye = np.eye(D)
        self.band_size = (u + 1) * n
        self.band_index = _band_index(nf, D)
        # buffers for the padded edge blocks: Dp[j] = D_j (j < N-1), Op[j] = O_j (j < N-2)
        self._Dp = np.zeros((n_nodes, D, D))
        self._Op = np.zeros((n_nodes, D, D))
        self._ab = np.zeros(self.band_size + 1)

    # -- values ---------------------------------------------------------------------
    def edges(self, X: np.ndarray):
        e = X[1:] - X[:-1]
        return e, np.sqrt(np.einsum("ij,ij->i", e, e))

    def energy(self, X: np.ndarray, e=None, length=None) -> tuple[float, float]:
        """(stretch, bend) energies, J; bend is inf or nan for a fold-back."""
        if e is None:
            e, length = self.edges(X)
        eps = length - self.l0
        es = 0.5 * float((self.k * eps) @ eps)
        if not self.bend:
            return es, 0.0
        a, b = e[:-1], e[1:]
        chi = length[:-1] * length[1:] + np.einsum("ij,ij->i", a, b)
        if self.dim == 2:
            cr2 = np.square(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        else:
            cr = a[:, (1, 2, 0)] * b[:, (2, 0, 1)] - a[:, (2, 0, 1)] * b[:, (1, 2, 0)]
            cr2 = np.einsum("ij,ij->i", cr, cr)
        with np.errstate(divide="ignore", invalid="ignore"):
            eb = float(self.coef4 @ (cr2 / (chi * chi)))   # 4 |a x b|^2 / chi^2 = |kappa b|^2
        return es, eb

    # -- derivatives ------------------------------------------------------------------
    def grad_hess(self, X: np.ndarray, with_hessian: bool = True, e=None, length=None):
        """Gradient ``(n,)`` on the free DOFs and, optionally, the upper band Hessian ``(u+1, n)``."""
        D = self.dim
        if e is None:
            e, length = self.edges(X)
        t = e / length[:, None]
        ke = self.k * (length - self.l0)
        F = ke[:, None] * t                                   # dE/de_j, (N-1, D)
        if with_hessian:
            sigma = ke / length                               # coefficient of (I - t t^T)
            tau = self.k                                      # coefficient of t t^T
        if self.bend:
            a, b = e[:-1], e[1:]
            la, lb = length[:-1], length[1:]
            P = la * lb
            d = np.einsum("ij,ij->i", a, b)
            uu = P + d
            with np.errstate(divide="ignore", invalid="ignore"):
                iu2 = self.coef4 / (uu * uu)
                ra = lb / la
            fP, fd = 2.0 * d * iu2, -2.0 * P * iu2
            gPa = ra[:, None] * a                              # dP/da = |b| t_a
            gPb = b / ra[:, None]                              # dP/db = |a| t_b
            F[:-1] += fP[:, None] * gPa + fd[:, None] * b
            F[1:] += fP[:, None] * gPb + fd[:, None] * a
        g = self.node_gradient(F)
        if not with_hessian:
            return g, None
        tt = t[:, :, None] * t[:, None, :]
        Dp, Op = self._Dp, self._Op
        nE = length.shape[0]
        if self.bend:
            iu3 = iu2 / uu
            fm = np.empty((len(P), 2, 2))
            fm[:, 0, 0] = -4.0 * d * iu3
            fm[:, 0, 1] = fm[:, 1, 0] = 2.0 * (P - d) * iu3
            fm[:, 1, 1] = 4.0 * P * iu3
            G = np.empty((len(P), 2, 2 * D))                   # rows: grad P, grad d on (a, b)
            G[:, 0, :D] = gPa
            G[:, 0, D:] = gPb
            G[:, 1, :D] = b
            G[:, 1, D:] = a
            h = np.matmul(G.transpose(0, 2, 1), np.matmul(fm, G))   # (n_el, 2D, 2D)
            sigma = sigma.copy()
            sigma[:-1] += fP * ra
            sigma[1:] += fP / ra
            Dj = (tau - sigma)[:, None, None] * tt + sigma[:, None, None] * self.eye
            Dj[:-1] += h[:, :D, :D]
            Dj[1:] += h[:, D:, D:]
            Dp[:nE] = Dj
            Op[:nE - 1] = h[:, :D, D:] + fP[:, None, None] * (t[:-1, :, None] * t[1:, None, :]) \
                + fd[:, None, None] * self.eye
        else:
            Dp[:nE] = (tau - sigma)[:, None, None] * tt + sigma[:, None, None] * self.eye
        return g, self.node_band()

    # -- from edges to the free nodes ---------------------------------------------------
    @staticmethod
    def node_gradient(F: np.ndarray) -> np.ndarray:
        """Free-DOF gradient ``(n,)`` from the edge forces F_j = dE/de_j ``(N-1, D)``: g_k = F_{k-1} - F_k."""
        g = F[1:].copy()
        g[:-1] -= F[2:]
        return g.reshape(-1)

    def node_band(self) -> np.ndarray:
        """Upper band Hessian ``(u+1, n)`` from the edge blocks in ``_Dp`` (N-1 of them) and ``_Op`` (N-2)."""
        Dp, Op, D = self._Dp, self._Op, self.dim
        N = self.l0.shape[0] + 1
        O1 = Op[1:N - 1]
        blocks = np.empty((self.nf, 3, D, D))
        blocks[:, 0] = Dp[1:N - 1] + Dp[2:N] - O1 - O1.transpose(0, 2, 1)
        blocks[:, 1] = O1 - Dp[2:N] + Op[2:N]
        np.negative(Op[2:N], out=blocks[:, 2])
        ab = self._ab
        ab[self.band_index] = blocks.reshape(-1)
        return ab[:-1].reshape(self.u + 1, self.n).copy()
