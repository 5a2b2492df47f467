"""Strain and stress of each skin triangle of a bag, from node positions: fix membrane/bag's own law.

Each triangle is a constant-strain element (src/fix_membrane_bag.cpp; Bonet & Wood, Nonlinear
Continuum Mechanics for Finite Element Analysis, 2nd ed. 2008, ch. 6 and sec. 9.4). Its reference
edges X2 - X1, X3 - X1 in the reference plane's orthonormal basis (a along X2 - X1, b = n0 x a)
form Dm = [[|E1|, E2.a], [0, E2.b]]; with the current edges Ds = [x2 - x1, x3 - x1] (3 x 2):

    F = Ds Dm^-1,  C = F^T F,  E = (C - I) / 2                  (Green strain, reference plane)
    S = lambda tr(E) I + 2 mu E,  lambda = Y nu / (1 - nu^2),  mu = Y / (2 (1 + nu))
                                                                 (plane-stress St Venant-Kirchhoff)
    E33 = -nu / (1 - nu) tr E,  lambda3 = sqrt(1 + 2 E33)        (thickness stretch, S33 = 0)
    sigma = F S F^T / (J lambda3),  J = area / area0             (Cauchy stress, world axes)
    W = A0 t (lambda / 2 (tr E)^2 + mu E:E)                      (elastic energy, J)

The fix's thermo scalar f_bag is the sum of W over its elastic triangles (those with a skin node),
which the tests check this module against. Imports nothing from jamrod.
"""
from __future__ import annotations

import numpy as np


def lame_plane_stress(youngs: float, poisson: float) -> tuple[float, float]:
    """(lambda, mu) in Pa of the plane-stress St Venant-Kirchhoff law."""
    return youngs * poisson / (1.0 - poisson ** 2), youngs / (2.0 * (1.0 + poisson))


def reference_frames(x0: np.ndarray, triangles: np.ndarray) -> dict:
    """Per triangle: the reference plane basis Q = [a b] (M, 3, 2), Dm^-1 (M, 2, 2) and the area A0 (M,)."""
    p = np.asarray(x0, dtype=float)[triangles]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    cr = np.cross(e1, e2)
    twice_area = np.linalg.norm(cr, axis=1)
    l1 = np.linalg.norm(e1, axis=1)
    a = e1 / l1[:, None]
    b = np.cross(cr / twice_area[:, None], a)
    d12, d22 = np.einsum("ij,ij->i", e2, a), np.einsum("ij,ij->i", e2, b)
    dinv = np.zeros((len(p), 2, 2))
    dinv[:, 0, 0] = 1.0 / l1
    dinv[:, 0, 1] = -d12 / (l1 * d22)
    dinv[:, 1, 1] = 1.0 / d22
    return {"Q": np.stack([a, b], axis=2), "dinv": dinv, "area0": 0.5 * twice_area}


def facet_fields(x0, x, triangles, youngs: float, poisson: float, thickness: float) -> dict:
    """Strain, stress and energy of every triangle (arrays over the M triangles):

    green_strain (M, 3, 3): E in world axes of the reference plane, Q E Q^T;
    strain_principal (M, 2): the eigenvalues of E, larger first;
    cauchy_stress (M, 3, 3) Pa, world axes; stress_principal (M, 2) Pa, larger first (the in-plane ones);
    von_mises_stress (M,) Pa, sqrt(s1^2 - s1 s2 + s2^2) of the plane stress state;
    area_ratio (M,) J; elastic_energy (M,) J.
    """
    triangles = np.asarray(triangles)
    ref = reference_frames(x0, triangles)
    p = np.asarray(x, dtype=float)[triangles]
    ds = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], axis=2)  # (M, 3, 2)
    F = ds @ ref["dinv"]
    E = 0.5 * (np.einsum("mki,mkj->mij", F, F) - np.eye(2))
    lam, mu = lame_plane_stress(youngs, poisson)
    tr = E[:, 0, 0] + E[:, 1, 1]
    S = lam * tr[:, None, None] * np.eye(2) + 2.0 * mu * E
    J = 0.5 * np.linalg.norm(np.cross(ds[:, :, 0], ds[:, :, 1]), axis=1) / ref["area0"]
    lambda3 = np.sqrt(np.maximum(1e-12, 1.0 - 2.0 * poisson / (1.0 - poisson) * tr))  # the fix's floor
    sigma = F @ S @ np.transpose(F, (0, 2, 1)) / (J * lambda3)[:, None, None]
    energy = ref["area0"] * thickness * (0.5 * lam * tr ** 2 + mu * np.einsum("mij,mij->m", E, E))
    strain_pr = np.linalg.eigvalsh(E)[:, ::-1]
    # sigma = F S F^T: its two in-plane eigenvalues are those of S C / (J lambda3) (the third is 0)
    stress_pr = np.sort(np.linalg.eigvals(S @ np.einsum("mki,mkj->mij", F, F)).real, axis=1)[:, ::-1]
    stress_pr /= (J * lambda3)[:, None]
    s1, s2 = stress_pr[:, 0], stress_pr[:, 1]
    Q = ref["Q"]
    return {"green_strain": Q @ E @ np.transpose(Q, (0, 2, 1)), "strain_principal": strain_pr,
            "cauchy_stress": sigma, "stress_principal": stress_pr,
            "von_mises_stress": np.sqrt(np.maximum(s1 ** 2 - s1 * s2 + s2 ** 2, 0.0)),
            "area_ratio": J, "elastic_energy": energy}
