"""Discrete-rod geometry and energies: the one definition of curvature and bond energy.

Shared by the dump analysis and the Newton solver, and written with exactly the
formulas of ``fix chain/kelvinvoigt`` (src/fix_chain_kelvinvoigt.cpp), so a
"curvature" or a "bond energy" means the same thing in C++ and in Python.

Conventions: positions ``x`` have shape ``(..., n_nodes, 3)``; any leading axes
(frames, say) are broadcast. Rest edge lengths ``rest_lengths`` have shape
``(n_nodes - 1,)``. SI units throughout.

References
----------
Bergou, Wardetzky, Robinson, Audoly, Grinspun, "Discrete elastic rods",
ACM TOG 27(3), 2008: curvature binormal (kappa b)_i and the bending energy
E = sum_i EI |(kappa b)_i|^2 / (|e_bar_{i-1}| + |e_bar_i|) (their l_i is the
*sum* of the two rest edge lengths, i.e. twice the Voronoi length).
"""
from __future__ import annotations

import numpy as np


def edges(x: np.ndarray) -> np.ndarray:
    """Edge vectors e_i = x_{i+1} - x_i, shape ``(..., n-1, 3)``."""
    x = np.asarray(x, dtype=float)
    return x[..., 1:, :] - x[..., :-1, :]


def edge_lengths(x: np.ndarray) -> np.ndarray:
    """|e_i|, shape ``(..., n-1)``."""
    return np.linalg.norm(edges(x), axis=-1)


def curvature_binormal(x: np.ndarray) -> np.ndarray:
    """(kappa b)_i = 2 e_{i-1} x e_i / (|e_{i-1}| |e_i| + e_{i-1} . e_i) at interior nodes.

    Shape ``(..., n-2, 3)``; its norm is 2 tan(phi_i / 2), phi_i the turning angle.
    A fold-back (phi = pi) makes the denominator vanish: the result is inf there,
    which is the right answer for a rod folded onto itself.
    """
    e = edges(x)
    e0, e1 = e[..., :-1, :], e[..., 1:, :]
    l0 = np.linalg.norm(e0, axis=-1)
    l1 = np.linalg.norm(e1, axis=-1)
    chi = l0 * l1 + np.einsum("...k,...k->...", e0, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 2.0 * np.cross(e0, e1) / chi[..., None]


def turning_angles(x: np.ndarray) -> np.ndarray:
    """Turning angle phi_i in [0, pi] between consecutive edges, shape ``(..., n-2)``."""
    e = edges(x)
    e0, e1 = e[..., :-1, :], e[..., 1:, :]
    cross = np.linalg.norm(np.cross(e0, e1), axis=-1)
    dot = np.einsum("...k,...k->...", e0, e1)
    return np.arctan2(cross, dot)


def voronoi_lengths(rest_lengths: np.ndarray) -> np.ndarray:
    """Voronoi length of each interior node, (|e_bar_{i-1}| + |e_bar_i|) / 2, shape ``(n-2,)``."""
    rest_lengths = np.asarray(rest_lengths, dtype=float)
    return 0.5 * (rest_lengths[..., :-1] + rest_lengths[..., 1:])


def curvature(x: np.ndarray, rest_lengths: np.ndarray | None = None) -> np.ndarray:
    """Discrete curvature kappa_i = 2 tan(phi_i / 2) / Voronoi length, 1/m, shape ``(..., n-2)``.

    ``rest_lengths`` defaults to the current edge lengths of each configuration.
    On points sampled from a circle of radius R with chord spacing h this gives
    (2/h) tan(asin(h/2R)) = 1/R (1 + h^2/(8 R^2) + ...).
    """
    if rest_lengths is None:
        rest_lengths = edge_lengths(x)
    kb = np.linalg.norm(curvature_binormal(x), axis=-1)
    return kb / voronoi_lengths(rest_lengths)


def stretch_energy_per_edge(x: np.ndarray, kbond, rest_lengths) -> np.ndarray:
    """Axial spring energy 1/2 k_bond (|e_i| - |e_bar_i|)^2 of each edge, J, shape ``(..., n-1)``.

    k_bond = E A / |e_bar| (N/m), scalar or one value per edge. Equivalent to
    DisMech's 1/2 EA |e_bar| (|e|/|e_bar| - 1)^2.
    """
    strain = edge_lengths(x) - np.asarray(rest_lengths, dtype=float)
    return 0.5 * np.asarray(kbond, dtype=float) * strain**2


def bend_energy_per_node(x: np.ndarray, EI, rest_lengths) -> np.ndarray:
    """Bending energy EI |(kappa b)_i|^2 / (|e_bar_{i-1}| + |e_bar_i|) of each interior node, J.

    Straight rest shape (rest curvature zero). ``EI`` (N m^2) scalar or one value
    per interior node. Shape ``(..., n-2)``.
    """
    rest_lengths = np.asarray(rest_lengths, dtype=float)
    kb2 = np.einsum("...k,...k->...", *(curvature_binormal(x),) * 2)
    lsum = rest_lengths[..., :-1] + rest_lengths[..., 1:]
    return np.asarray(EI, dtype=float) * kb2 / lsum


def stretch_energy(x: np.ndarray, kbond, rest_lengths) -> np.ndarray:
    """Total stretching energy, J, shape ``(...)``."""
    return stretch_energy_per_edge(x, kbond, rest_lengths).sum(axis=-1)


def bend_energy(x: np.ndarray, EI, rest_lengths) -> np.ndarray:
    """Total bending energy, J, shape ``(...)``."""
    return bend_energy_per_node(x, EI, rest_lengths).sum(axis=-1)
