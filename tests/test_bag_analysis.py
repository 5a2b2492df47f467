"""postproc.bag_analysis's geometry helpers against closed forms (no LIGGGHTS run)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from postproc import bag_analysis


def test_sphere_slices_sum_to_the_sphere_and_a_half_is_a_hemisphere():
    """Slices between planes sum to 4/3 pi r^3; a plane through the centre leaves 2/3 pi r^3; a cap of height h
    is pi h^2 (3 r - h) / 3 (closed forms, 1e-12 relative: round-off of a cubic)."""
    r = np.array([1e-3, 2e-3])
    c = np.array([0.0, 5e-3])
    planes = np.linspace(-3e-3, 8e-3, 12)
    total = sum(bag_analysis.sphere_volume_between(c, r, a, b) for a, b in zip(planes[:-1], planes[1:]))
    assert total == pytest.approx(4.0 / 3.0 * math.pi * r ** 3, rel=1e-12)
    assert bag_analysis.sphere_volume_between(c, r, -1.0, c[0])[0] == pytest.approx(2.0 / 3.0 * math.pi * r[0] ** 3,
                                                                                   rel=1e-12)
    h = 0.5e-3
    cap = bag_analysis.sphere_volume_between(c, r, c[1] + r[1] - h, 1.0)[1]
    assert cap == pytest.approx(math.pi * h ** 2 * (3.0 * r[1] - h) / 3.0, rel=1e-12)


def test_polyline_coords_of_a_bent_line():
    """Nearest points on an L-shaped polyline: arc length and distance by hand (exact up to round-off)."""
    nodes = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    pts = np.array([[0.25, 0.5, 0.0], [1.5, 0.75, 0.0], [2.0, -1.0, 0.0]])
    k, s, arc, d = bag_analysis.polyline_coords(pts, nodes)
    assert k[:2].tolist() == [0, 1]  # the third point is nearest to the joint, on either segment
    assert arc == pytest.approx([0.25, 1.75, 1.0], abs=1e-15)
    assert d == pytest.approx([0.5, 0.5, math.sqrt(2.0)], abs=1e-15)


def test_hertz_core_contact_of_one_bead_at_rest():
    """A bead at rest on a straight core: F = 4/3 Y* sqrt(R_e) delta^1.5 with R_e = sqrt(r r_c / (r + r_c) r)
    (docs/core_contact.md), the dashpot idle (v = 0): 1e-11 relative (the overlap is a difference of millimetre
    lengths: 1e-13 of it is round-off)."""
    r, r_c, delta, y = 1e-3, 3e-3, 2e-6, 1e7
    x = np.array([[0.5, 0.0, r + r_c - delta]])
    core = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    out = bag_analysis.core_contacts(x, np.zeros((1, 3)), np.array([r]), np.array([1e-5]), core, np.zeros((2, 3)),
                                     np.array([1e-4, 1e-4]), r_c, y, 0.5)
    r_e = math.sqrt(r * r_c / (r + r_c) * r)
    assert out["force"][0] == pytest.approx(4.0 / 3.0 * y * math.sqrt(r_e) * delta ** 1.5, rel=1e-11)
    assert out["normal"][0] == pytest.approx([0.0, 0.0, 1.0])
