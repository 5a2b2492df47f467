"""Curvature and bond energy of Trajectory (via postproc.geometry) against closed-form answers."""
from __future__ import annotations

import numpy as np
import pytest

from postproc import geometry
from postproc.trajectory import Trajectory


def chain(x):
    """A Trajectory of chain nodes x (n_frames, n, 3), ids 1..n, type 1."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 2:
        x = x[None]
    F, n = x.shape[:2]
    data = np.concatenate([np.broadcast_to(np.arange(1, n + 1.0)[None, :, None], (F, n, 1)),
                           np.ones((F, n, 1)), x], axis=2)
    return Trajectory(np.arange(F), np.arange(1, n + 1), ["id", "type", "x", "y", "z"], data)


def arc(R, h, n):
    """n points on a circle of radius R with chord spacing h (a planar arc in x-y)."""
    alpha = 2 * np.arcsin(h / (2 * R))
    th = alpha * np.arange(n)
    return np.stack([R * np.sin(th), -R * (1 - np.cos(th)), np.zeros(n)], axis=1)


def ring(N, R=1.0):
    """Regular N-gon, closed by repeating two nodes so that all N vertices are interior."""
    th = 2 * np.pi * np.arange(N + 2) / N
    return np.stack([R * np.cos(th), R * np.sin(th), np.zeros(N + 2)], axis=1)


@pytest.mark.parametrize("R,h", [(0.05, 0.0075), (1.0, 0.1), (0.2, 0.15)])
def test_arc_curvature_matches_the_discretisation(R, h):
    kappa = chain(arc(R, h, 12)).curvature()
    exact = (2 / h) * np.tan(np.arcsin(h / (2 * R)))
    assert kappa.shape == (1, 10)
    np.testing.assert_allclose(kappa, exact, rtol=1e-12)
    # and it tends to 1/R with the known O(h^2) error 1/R (1 + h^2 / (8 R^2))
    assert abs(kappa[0, 0] * R - 1 - h**2 / (8 * R**2)) < (h / R) ** 4


def test_straight_chain_has_zero_curvature_and_energy():
    x = np.stack([np.linspace(0, 0.15, 21), np.full(21, 0.3), np.full(21, -0.2)], axis=1)
    core = chain(x)
    np.testing.assert_allclose(core.curvature(), 0.0, atol=1e-12)
    e = core.bond_energy(kbond=524.0, bend=2.45e-5)
    np.testing.assert_allclose([e.stretch[0], e.bend[0], e.total[0]], 0.0, atol=1e-18)


@pytest.mark.parametrize("N,energy", [(8, 3.5867), (32, 3.1670), (128, 3.1432)])
def test_regular_polygon_curvature_and_ring_energy(N, energy):
    core = chain(ring(N))
    edge = 2 * np.sin(np.pi / N)
    np.testing.assert_allclose(core.curvature(), 2 * np.tan(np.pi / N) / edge, rtol=1e-12)
    e = core.bond_energy(kbond=1.0, bend=1.0)  # EI = R = 1; rest = current edges: no stretch
    np.testing.assert_allclose(e.stretch, 0.0, atol=1e-24)
    assert e.bend[0] == pytest.approx(energy, abs=6e-5)  # docs/verification.md "Discrete curvature", 4 decimals
    assert e.bend[0] == pytest.approx(np.pi, rel=0.15 if N == 8 else 1e-2)  # -> pi EI / R


def test_energies_against_hand_computation():
    # frame 0 at rest (edges 0.01 m); frame 1: first edge stretched by 1 mm, a right-angle kink at node 2
    x0 = np.array([[0, 0, 0], [0.01, 0, 0], [0.02, 0, 0], [0.03, 0, 0]], dtype=float)
    x1 = np.array([[0, 0, 0], [0.011, 0, 0], [0.021, 0, 0], [0.021, -0.01, 0]], dtype=float)
    core = chain(np.stack([x0, x1]))
    k, EI = 500.0, 2e-5
    e = core.bond_energy(kbond=k, bend=EI)  # rest lengths: the first frame
    assert e.stretch[1] == pytest.approx(0.5 * k * 0.001**2, rel=1e-9)
    # node 1 straight, node 2: phi = 90 deg -> |kappa b| = 2 tan 45 = 2; E = EI |kb|^2 / (l0 + l1)
    assert e.bend[1] == pytest.approx(EI * 4 / (0.01 + 0.01), rel=1e-12)
    assert e.total[1] == pytest.approx(e.stretch[1] + e.bend[1], rel=1e-15)
    assert e["total"][0] == 0.0
    kappa = core.curvature()
    np.testing.assert_allclose(kappa[1], [0.0, 2 / 0.01], atol=1e-9)
    # explicit rest lengths override the first frame
    e2 = core.bond_energy(kbond=k, bend=0.0, rest_lengths=[0.011, 0.01, 0.01])
    assert e2.stretch[1] == pytest.approx(0.0, abs=1e-20) and e2.bend[1] == 0.0


def test_curvature_is_vectorised_over_frames():
    frames = np.stack([arc(R, 0.01, 6) for R in (0.1, 0.2, 0.4)])
    kappa = chain(frames).curvature(rest_lengths=np.full(5, 0.01))
    want = [(2 / 0.01) * np.tan(np.arcsin(0.01 / (2 * R))) for R in (0.1, 0.2, 0.4)]
    np.testing.assert_allclose(kappa, np.repeat(np.array(want)[:, None], 4, axis=1), rtol=1e-12)
    # same call as the shared kernel
    np.testing.assert_array_equal(kappa, geometry.curvature(frames, np.full(5, 0.01)))
