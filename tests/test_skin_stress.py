"""postproc.skin_stress against closed forms of the plane-stress St Venant-Kirchhoff triangle.

References: a rigid motion strains nothing (the law depends on C = F^T F only); an equibiaxial
stretch s of a flat triangle has E = e I, e = (s^2 - 1)/2, S = Y/(1 - nu) e I (lambda + mu = Y/(2(1 - nu))
in plane stress), sigma = S / lambda3 in the plane with lambda3 = sqrt(1 - 4 nu e/(1 - nu)), and
W = A0 t e^2 Y/(1 - nu); a uniaxial stretch has E_xx = (s^2 - 1)/2 and nothing else. Tolerances are
round-off (1e-12 relative) on O(1) arithmetic.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc.skin_stress import facet_fields

Y, NU, T = 1.4e6, 0.49, 3e-4
X0 = np.array([[0.0, 0.0, 0.0], [2e-3, 0.0, 0.0], [0.7e-3, 1.6e-3, 0.0]])
TRI = np.array([[0, 1, 2]])
AREA0 = 0.5 * 2e-3 * 1.6e-3


def rotation(axis, angle):
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_a_rigid_motion_strains_nothing():
    x = X0 @ rotation([1, 2, 3], 1.1).T + [0.3, -0.2, 0.1]
    f = facet_fields(X0, x, TRI, Y, NU, T)
    assert np.abs(f["green_strain"]).max() < 1e-12
    assert np.abs(f["cauchy_stress"]).max() < 1e-12 * Y
    assert f["elastic_energy"][0] == pytest.approx(0.0, abs=1e-12 * Y * T * AREA0)
    assert f["area_ratio"][0] == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("s", [1.01, 1.2, 0.97])
def test_an_equibiaxial_stretch_matches_the_closed_form(s):
    R = rotation([0.2, -1.0, 0.4], 0.7)  # the plane tilted in space: the result is frame-independent
    x = (s * X0) @ R.T
    f = facet_fields(X0, x, TRI, Y, NU, T)
    e = 0.5 * (s * s - 1.0)
    lambda3 = math.sqrt(1.0 - 4.0 * NU * e / (1.0 - NU))
    S = Y / (1.0 - NU) * e
    np.testing.assert_allclose(f["strain_principal"][0], [e, e], rtol=1e-12)
    np.testing.assert_allclose(f["stress_principal"][0], [S / lambda3] * 2, rtol=1e-12)
    sigma_plane = S / lambda3 * (np.eye(3) - np.outer(R[:, 2], R[:, 2]))  # in the stretched plane, world axes
    np.testing.assert_allclose(f["cauchy_stress"][0], sigma_plane, atol=1e-12 * abs(S))
    assert f["elastic_energy"][0] == pytest.approx(AREA0 * T * e * e * Y / (1.0 - NU), rel=1e-12)
    assert f["area_ratio"][0] == pytest.approx(s * s, rel=1e-12)
    assert f["von_mises_stress"][0] == pytest.approx(abs(S / lambda3), rel=1e-12)


def test_a_uniaxial_stretch_strains_one_direction():
    s = 1.05
    x = X0 * [s, 1.0, 1.0]
    f = facet_fields(X0, x, TRI, Y, NU, T)
    expect = np.zeros((3, 3))
    expect[0, 0] = 0.5 * (s * s - 1.0)
    np.testing.assert_allclose(f["green_strain"][0], expect, atol=1e-14)
