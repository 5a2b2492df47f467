"""Hysteresis of a section by the Iwan parallel-series model: Masing's rule, exactly.

A piecewise-linear backbone through (0, 0), (kappa_1, M_1), ..., (kappa_n, M_n), with
slopes s_m = (M_m - M_{m-1}) / (kappa_m - kappa_{m-1}) and s_n continued past kappa_n,
is the monotonic response of n - 1 elastic-perfectly-plastic elements in parallel with
one elastic spring (Iwan, J. Appl. Mech. 34, 1967):

    element j = 1 .. n-1:  stiffness k_j = s_j - s_{j+1}, yield curvature kappa_j,
                           moment  m_j = k_j clip(kappa - p_j, -kappa_j, kappa_j)
    spring:                stiffness s_n (it never yields)
    M = sum_j m_j + s_n kappa

On loading from the virgin state (p_j = 0) the elements with kappa_j < kappa have
yielded and M has slope s_1 - sum_{j < m} k_j = s_m on [kappa_{m-1}, kappa_m]: the
backbone, exactly. Each element's state is its plastic curvature p_j; an element slips
(p_j moves) only while |kappa - p_j| = kappa_j and kappa moves away from p_j.

Masing's rule (Masing 1926). After a reversal at (kappa_r, M_r), element j is elastic
again until kappa has travelled 2 kappa_j back, so the branch is
M_r - sum_j k_j min(kappa_r - kappa, 2 kappa_j) - s_n (kappa_r - kappa) = M_r - 2 B((kappa_r - kappa) / 2),
B the backbone: the branch is the backbone scaled by two about the reversal. Each element
remembers its own last slip, so the extended rules follow (Pyke 1979): a branch that meets
the branch it came from (or the backbone) continues on it, since at that point every
element is back in the state it had on the earlier branch.

Yield is stated in curvature (|kappa - p_j| <= kappa_j), so an element with k_j < 0 (a
backbone whose slope rises) keeps the rule; a rising slope makes that element's energy
concave, a falling last slope (s_n < 0) a softening section (see docs/section_law.md).

Per node: each node has its own backbone (its own vacuum level), all on the law's common
curvature grid, so the yield curvatures are shared and the stiffnesses are a
``(n_nodes, n - 1)`` array. Curvatures are signed (the odd extension).
"""
from __future__ import annotations

import numpy as np


class IwanSection:
    """Iwan elements at every node: stiffnesses, yield curvatures and the committed plastic curvatures.

    ``grid`` ``(n,)``: the curvature points, grid[0] = 0. ``moments`` ``(n_nodes, n)``:
    each node's backbone on the grid. ``length`` ``(n_nodes,)``: each node's Voronoi
    length (m), the weight of its energy in the rod.
    """

    def __init__(self, grid: np.ndarray, moments: np.ndarray):
        grid = np.asarray(grid, dtype=float)
        moments = np.atleast_2d(np.asarray(moments, dtype=float))
        if grid.ndim != 1 or len(grid) < 2 or grid[0] != 0.0 or np.any(np.diff(grid) <= 0):
            raise ValueError("the curvature grid must start at 0 and increase strictly")
        if moments.shape[-1] != len(grid):
            raise ValueError(f"moments need one value per grid point ({len(grid)}), got {moments.shape}")
        slopes = np.diff(moments, axis=-1) / np.diff(grid)               # (n_nodes, n - 1)
        self.yield_curvature = grid[1:-1].copy()                          # (n_el,)
        self.stiffness = slopes[:, :-1] - slopes[:, 1:]                   # (n_nodes, n_el)
        self.final_slope = slopes[:, -1].copy()                           # (n_nodes,)
        self.initial_slope = slopes[:, 0].copy()                          # (n_nodes,) = EI0
        self.plastic = np.zeros_like(self.stiffness)                      # committed p_j

    @property
    def n_nodes(self) -> int:
        return self.stiffness.shape[0]

    def elastic_strain(self, kappa: np.ndarray) -> np.ndarray:
        """Each element's clipped elastic curvature clip(kappa - p_j, -kappa_j, kappa_j), ``(n_nodes, n_el)``."""
        y = self.yield_curvature
        return np.clip(np.asarray(kappa, dtype=float)[:, None] - self.plastic, -y, y)

    def response(self, kappa: np.ndarray, need_tangent: bool = True):
        """Moment M ``(n_nodes,)`` N m and tangent dM/dkappa ``(n_nodes,)`` N m^2 from the committed state.

        The state is not changed (call ``commit`` once a load step has converged).
        """
        kappa = np.asarray(kappa, dtype=float)
        trial = kappa[:, None] - self.plastic
        y = self.yield_curvature
        m = np.einsum("ij,ij->i", self.stiffness, np.clip(trial, -y, y)) + self.final_slope * kappa
        if not need_tangent:
            return m, None
        # elastic where |kappa - p| < kappa_j; on the yield surface the element slips (tangent 0)
        c = np.einsum("ij,ij->i", self.stiffness, np.abs(trial) < y) + self.final_slope
        return m, c

    def energy(self, kappa: np.ndarray) -> np.ndarray:
        """Incremental energy density W(kappa) per node, J/m, from the committed state.

        W = sum_j k_j w(kappa - p_j; kappa_j) + s_n kappa^2 / 2 with w(e; y) = e^2 / 2 for
        |e| <= y and y |e| - y^2 / 2 beyond: an element's stored energy plus the work its
        slider would dissipate to reach kappa (min over p of k [(kappa - p)^2 / 2 + y |p - p_n|]).
        dW/dkappa = ``response``'s M: the rod's equilibrium in a load step minimises the rod's
        sum of length x W, so Newton can line-search on it.
        """
        kappa = np.asarray(kappa, dtype=float)
        e = np.abs(kappa[:, None] - self.plastic)
        y = self.yield_curvature
        elastic = np.minimum(e, y)
        w = elastic * (e - 0.5 * elastic)     # e^2 / 2 for e <= y, y e - y^2 / 2 beyond
        return np.einsum("ij,ij->i", self.stiffness, w) + 0.5 * self.final_slope * kappa * kappa

    def commit(self, kappa: np.ndarray) -> None:
        """Accept ``kappa`` as the converged state: each slipping element's p_j follows."""
        kappa = np.asarray(kappa, dtype=float)
        self.plastic = kappa[:, None] - self.elastic_strain(kappa)

    def state(self) -> np.ndarray:
        """A copy of the plastic curvatures ``(n_nodes, n_el)`` (restore with ``restore``)."""
        return self.plastic.copy()

    def restore(self, plastic: np.ndarray) -> None:
        self.plastic = np.array(plastic, dtype=float)
