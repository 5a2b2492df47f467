"""A planar rod whose bending moment follows a section law with history (``iwan.IwanSection``).

Curvature. At interior node i, between edges a = e_{i-1} and b = e_i, the signed
curvature binormal is kb_i = 2 (a x b)_z / (|a||b| + a.b) = 2 tan(phi_i / 2), phi_i the
signed turning angle, and the curvature kappa_i = kb_i / l_i with l_i the node's Voronoi
length (rest): |kappa_i| is ``postproc.geometry.curvature`` with the rest lengths, and
the sign says which way the node bends (the z component of the binormal).

Internal forces: the virtual work of the moments. A node carrying M_i over its Voronoi
length does delta W = sum_i M_i l_i delta kappa_i = sum_i M_i delta kb_i, so

    F = sum_i M_i grad kb_i,    K = sum_i (dM_i/dkappa / l_i) grad kb_i grad kb_i^T + M_i hess kb_i.

For M = EI kappa this is the gradient of EI kb^2 / (2 l) = EI |kb|^2 / (|e_bar_{i-1}| +
|e_bar_i|), today's bending energy (``energies.BendEnergy``), exactly.

Derivatives of kb through the angle: kb = 2 tan(phi/2), phi = theta_b - theta_a with
theta = atan2(e_y, e_x) of an edge, so with sec2 = 1 + kb^2 / 4

    grad kb = sec2 grad phi,   hess kb = sec2 (hess phi + (kb / 2) grad phi grad phi^T)
    d theta / de = perp(e) / |e|^2,  perp(e) = (-e_y, e_x)
    d2 theta / de2 = [[2 e_x e_y, e_y^2 - e_x^2], [e_y^2 - e_x^2, -2 e_x e_y]] / |e|^4

and grad_a phi = -d theta_a / da, grad_b phi = d theta_b / db, no a-b cross term.

Energy (for the line search): sum_i l_i W_i(kappa_i), W the section's incremental energy
density from the committed state, whose derivative is M.
"""
from __future__ import annotations

import numpy as np

from .energies import RodKernel


def _theta_derivatives(e: np.ndarray, length2: np.ndarray):
    """d theta / de ``(n, 2)`` and d2 theta / de2 ``(n, 2, 2)`` of theta = atan2(e_y, e_x)."""
    ex, ey = e[:, 0], e[:, 1]
    inv2 = 1.0 / length2
    g = np.empty_like(e)
    g[:, 0] = -ey * inv2
    g[:, 1] = ex * inv2
    inv4 = inv2 * inv2
    h = np.empty((len(ex), 2, 2))
    h[:, 0, 0] = 2.0 * ex * ey * inv4
    h[:, 1, 1] = -h[:, 0, 0]
    h[:, 0, 1] = h[:, 1, 0] = (ey * ey - ex * ex) * inv4
    return g, h


class SectionRodKernel(RodKernel):
    """Stretch springs and section-law bending of a planar clamped rod (nodes 0 and 1 held).

    The interface of ``RodKernel`` (``edges``, ``energy``, ``grad_hess``), so the Newton
    loop of ``solver`` drives it unchanged. ``section``: an ``IwanSection`` with one row
    per interior node (N - 2). ``voronoi``: the interior nodes' rest Voronoi lengths.
    """

    def __init__(self, kbond: np.ndarray, rest_lengths: np.ndarray, section, voronoi: np.ndarray):
        super().__init__(kbond, rest_lengths, None, 2)
        self.section = section
        self.voronoi = np.asarray(voronoi, dtype=float)
        if section.n_nodes != len(self.voronoi) or len(self.voronoi) != len(self.l0) - 1:
            raise ValueError("the section needs one row per interior node")
        self.bend = True

    def curvature_binormal(self, e: np.ndarray, length: np.ndarray) -> np.ndarray:
        """Signed kb_i ``(N-2,)``; nan where a fold-back (a.b <= -|a||b|) leaves it undefined."""
        a, b = e[:-1], e[1:]
        chi = length[:-1] * length[1:] + a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
        cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
        if chi.min() > 0:
            return 2.0 * cross / chi
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(chi > 0, 2.0 * cross / chi, np.nan)

    def curvature(self, X: np.ndarray) -> np.ndarray:
        """Signed curvature kappa_i = kb_i / l_i (1/m) at the interior nodes."""
        e, length = self.edges(X)
        return self.curvature_binormal(e, length) / self.voronoi

    def energy(self, X: np.ndarray, e=None, length=None) -> tuple[float, float]:
        """(stretch, bending) parts of the incremental potential, J; bending inf past a fold-back."""
        if e is None:
            e, length = self.edges(X)
        eps = length - self.l0
        es = 0.5 * float((self.k * eps) @ eps)
        kappa = self.curvature_binormal(e, length) / self.voronoi
        if not np.all(np.isfinite(kappa)):
            return es, np.inf
        return es, float(self.voronoi @ self.section.energy(kappa))

    def grad_hess(self, X: np.ndarray, with_hessian: bool = True, e=None, length=None):
        """Gradient ``(n,)`` on the free DOFs and, optionally, the upper band Hessian ``(u+1, n)``."""
        if e is None:
            e, length = self.edges(X)
        t = e / length[:, None]
        ke = self.k * (length - self.l0)
        F = ke[:, None] * t
        kb = self.curvature_binormal(e, length)
        moment, tangent = self.section.response(kb / self.voronoi, with_hessian)
        a, b = e[:-1], e[1:]
        la2, lb2 = length[:-1] ** 2, length[1:] ** 2
        ga, ha = _theta_derivatives(a, la2)
        gb, hb = _theta_derivatives(b, lb2)
        sec2 = 1.0 + 0.25 * kb * kb
        dkb_a, dkb_b = -sec2[:, None] * ga, sec2[:, None] * gb        # grad kb on edges a and b
        F[:-1] += moment[:, None] * dkb_a
        F[1:] += moment[:, None] * dkb_b
        g = self.node_gradient(F)
        if not with_hessian:
            return g, None
        sigma = ke / length
        Dp, Op = self._Dp, self._Op
        nE = len(length)
        Dp[:nE] = (self.k - sigma)[:, None, None] * (t[:, :, None] * t[:, None, :]) + sigma[:, None, None] * self.eye
        # K_bend = (C / l) grad kb grad kb^T + M hess kb, hess kb = sec2 (hess phi + kb/2 grad phi grad phi^T)
        c_l = tangent / self.voronoi
        w = moment * sec2 * 0.5 * kb                                   # M sec2 kb / 2 on grad phi grad phi^T
        coef = c_l * sec2 * sec2 + w                                   # both terms on grad phi grad phi^T
        gpa, gpb = -ga, gb                                             # grad phi on a and b
        outer = lambda p, q: p[:, :, None] * q[:, None, :]             # noqa: E731
        msec = (moment * sec2)[:, None, None]
        Dp[:nE - 1] += coef[:, None, None] * outer(gpa, gpa) - msec * ha
        Dp[1:nE] += coef[:, None, None] * outer(gpb, gpb) + msec * hb
        Op[:nE - 1] = coef[:, None, None] * outer(gpa, gpb)
        return g, self.node_band()
