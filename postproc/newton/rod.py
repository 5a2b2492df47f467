"""The discrete rod of the Newton solver: geometry of the reference state, stiffness, masses.

Clamp convention (docs/model.md, "Clamp"): nodes 0 and 1 are held, so the discrete
cantilever is clamped at the *midpoint of the first edge*. ``length`` is the
free length from that clamp to the tip. With ``n_nodes = N`` the rest spacing is

    dx = length / (N - 1.5),    x_k = (k - 1/2) dx,  k = 0 .. N-1,

all on the +x axis: node 0 at -dx/2, node 1 at +dx/2 (the clamp midpoint is the
origin) and the tip at x = length. Arc length from the clamp: s_k = (k - 1/2) dx.

Stiffness arrays (SI units):

* ``EA`` (N): scalar or one value per edge, shape ``(N-1,)``; the axial spring
  constant of edge j is k_bond_j = EA_j / |e_bar_j| (geometry.stretch_energy_per_edge).
* ``EI`` (N m^2): scalar, one value per interior node ``(N-2,)`` (used as is), or
  one value per edge ``(N-1,)`` (an interior node then takes the mean of its two
  edges). EI = 0 everywhere is the seed's bending-free chain.

Lumped masses: line_density times the Voronoi length of each node (dx for the
interior nodes, dx/2 for the tip); the clamp nodes' masses carry no load because
their DOFs are held.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

VacuumProfile = Callable[[np.ndarray], np.ndarray]


def _as_per(values, n: int, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be finite and non-negative")
    return arr


@dataclass
class Rod:
    """A straight, clamped discrete elastic rod along +x (see the module docstring).

    Parameters
    ----------
    n_nodes : number of nodes N >= 4 (two held, at least two free).
    length : free length from the clamp (midpoint of the first edge) to the tip, m.
    EA : axial stiffness, N; scalar or ``(N-1,)`` per edge.
    EI : bending stiffness, N m^2; scalar, ``(N-2,)`` per interior node or ``(N-1,)`` per edge.
    line_density : mass per unit length of the core, kg/m.
    dim : 2 (motion in the x-y plane; DOFs x, y) or 3 (DOFs x, y, z).
    """

    n_nodes: int = 41
    length: float = 0.2
    EA: float | np.ndarray = 200.0
    EI: float | np.ndarray = 1e-4
    line_density: float = 7.6e-3
    dim: int = 2
    # derived, filled in __post_init__
    EA_edge: np.ndarray = field(init=False, repr=False)
    EI_node: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        n = int(self.n_nodes)
        if n != self.n_nodes or n < 4:
            raise ValueError(f"n_nodes must be an integer >= 4, got {self.n_nodes!r}")
        self.n_nodes = n
        if not (np.isfinite(self.length) and self.length > 0):
            raise ValueError(f"length must be positive, got {self.length!r}")
        if self.dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {self.dim!r}")
        if not (np.isfinite(self.line_density) and self.line_density >= 0):
            raise ValueError(f"line_density must be non-negative, got {self.line_density!r}")
        self.EA_edge = _as_per(self.EA, n - 1, "EA")
        ei = np.asarray(self.EI, dtype=float)
        if ei.ndim == 1 and ei.shape == (n - 1,):
            ei = 0.5 * (_as_per(ei, n - 1, "EI")[:-1] + ei[1:])
        self.EI_node = _as_per(ei, n - 2, "EI")

    # ---- reference geometry -------------------------------------------------
    @property
    def dx(self) -> float:
        """Rest edge length, m: length / (n_nodes - 1.5)."""
        return self.length / (self.n_nodes - 1.5)

    @property
    def rest_lengths(self) -> np.ndarray:
        """Rest edge lengths |e_bar_j|, shape ``(N-1,)``."""
        return np.full(self.n_nodes - 1, self.dx)

    @property
    def s_nodes(self) -> np.ndarray:
        """Arc length of each node from the clamp, s_k = (k - 1/2) dx, shape ``(N,)``."""
        return (np.arange(self.n_nodes) - 0.5) * self.dx

    @property
    def s_edges(self) -> np.ndarray:
        """Arc length of each edge midpoint from the clamp, s_j = j dx, shape ``(N-1,)``."""
        return np.arange(self.n_nodes - 1) * self.dx

    def reference_positions(self) -> np.ndarray:
        """Straight rest configuration along +x, shape ``(N, 3)``."""
        x = np.zeros((self.n_nodes, 3))
        x[:, 0] = self.s_nodes
        return x

    @property
    def kbond(self) -> np.ndarray:
        """Axial spring constants k_bond_j = EA_j / |e_bar_j|, N/m, shape ``(N-1,)``."""
        return self.EA_edge / self.rest_lengths

    def node_masses(self, extra_line_density: float = 0.0) -> np.ndarray:
        """Lumped masses (line_density + extra) * Voronoi length, kg, shape ``(N,)``.

        Interior nodes carry dx, the tip dx/2; the two clamp nodes get dx/2 and dx
        for completeness (their DOFs are held, so these masses load nothing).
        """
        mu = self.line_density + float(extra_line_density)
        m = np.full(self.n_nodes, mu * self.dx)
        m[0] = 0.5 * mu * self.dx
        m[-1] = 0.5 * mu * self.dx
        return m

    # ---- degrees of freedom ----------------------------------------------------
    @property
    def n_free_nodes(self) -> int:
        return self.n_nodes - 2

    def free_dofs(self) -> np.ndarray:
        """Flat indices into ``positions.reshape(-1)`` of the free DOFs, node-major, shape ``(n_free,)``.

        Nodes 2..N-1, components x, y (dim 2) or x, y, z (dim 3).
        """
        nodes = np.arange(2, self.n_nodes)
        comps = np.arange(self.dim)
        return (3 * nodes[:, None] + comps[None, :]).reshape(-1)

    # ---- constructors -------------------------------------------------------------
    @classmethod
    def from_material(cls, n_nodes: int, length: float, radius: float, density: float,
                      youngs_modulus: float, dim: int = 2, bend: bool = True) -> "Rod":
        """A solid circular core: EA = E pi r^2, EI = E pi r^4 / 4, line density rho pi r^2."""
        area = np.pi * radius**2
        EI = youngs_modulus * np.pi * radius**4 / 4.0 if bend else 0.0
        return cls(n_nodes=n_nodes, length=length, EA=youngs_modulus * area, EI=EI,
                   line_density=density * area, dim=dim)

    def with_vacuum(self, v_profile, law=None) -> "Rod":
        """A copy whose EA and EI are scaled by the stiffness law at the local vacuum level.

        ``v_profile``: a number in [0, 1], a callable v(s) of the arc length from the
        clamp (vectorised over a numpy array), or an array of one level per node
        ``(N,)``. Interior node i takes v(s_i); edge j takes the mean of its end nodes.
        ``law`` defaults to ``stiffness_law.StiffnessLaw()``.
        """
        from .stiffness_law import StiffnessLaw, vacuum_at_nodes

        law = law or StiffnessLaw()
        v_nodes = vacuum_at_nodes(v_profile, self.s_nodes)
        v_edges = 0.5 * (v_nodes[:-1] + v_nodes[1:])
        EI = self.EI_node * law.bending_factor(v_nodes[1:-1])
        EA = self.EA_edge * law.axial_factor(v_edges)
        return replace(self, EA=EA, EI=EI)
