"""Quasi-static Newton-Raphson solver for the clamped discrete rod.

Minimises the total potential on the free DOFs (nodes 2..N-1; x, y or x, y, z)

    Pi(q) = E_stretch + E_bend + E_ground - lam * sum_k f_k . (x_k - x_ref_k)

with f_k = m_k g (+ the dead tip force at the tip node) and lam the load factor.
x_ref is the straight reference configuration, so Pi = 0 there for every lam.

* Gradient and Hessian are analytic (``energies.py``), assembled into symmetric
  band storage (half-bandwidth 3 dim - 1: the bending stencil spans three nodes)
  and factorised with ``scipy.linalg.cholesky_banded``: O(N) per iteration.
* Indefinite Hessian (compressed bonds, large rotations): Levenberg-Marquardt,
  (H + mu I) dq = -g with mu raised tenfold until the Cholesky succeeds.
* Backtracking (Armijo) line search on Pi; a configuration with a fold-back
  (infinite bending energy) is rejected like any energy increase.
* Load continuation from the straight rod: lam = 0 -> 1 in adaptive increments,
  each warm-started from the last equilibrium; an increment whose Newton loop fails is
  halved and retried; below ``min_load_step`` a ``ConvergenceError`` is raised.

Convergence of one increment: ||grad Pi||_2 <= tol * lam * ||f||_2 (free DOFs), or a
full, unregularised Newton step smaller than 1e-11 * length (the residual is then at
its round-off floor: with bonds of k = EA/dx ~ 1e6 N/m the bond forces carry an
absolute error ~ k * 1e-16 * L, which can exceed tol times tiny nodal loads at large N).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded

from .. import geometry
from .energies import BendEnergy, StretchEnergy, element_grad_hess
from .rod import Rod


class ConvergenceError(RuntimeError):
    """The solver could not reach equilibrium.

    Attributes: ``residual_history`` (relative residual of every Newton iteration),
    ``load_factor`` (last converged load factor), ``positions`` (last converged
    configuration, ``(N, 3)``).
    """

    def __init__(self, message: str, residual_history, load_factor: float, positions):
        super().__init__(message)
        self.residual_history = list(residual_history)
        self.load_factor = float(load_factor)
        self.positions = positions


@dataclass
class Solution:
    """Equilibrium of a rod under the full load.

    positions : ``(N, 3)`` node positions, m.   tip : ``(3,)`` tip position, m.
    iterations : total Newton iterations (all load increments, failed attempts included).
    energy : total potential Pi at equilibrium, J (measured from the straight rod).
    residual : final ||grad Pi||_2 / ||f||_2 on the free DOFs (dimensionless).
    energy_history, load_history : Pi and lam at every converged increment, lam = 0 first.
    residual_history : relative residual of every Newton iteration.
    stretch_energy, bend_energy, ground_energy : parts of the elastic energy, J.
    """

    positions: np.ndarray
    tip: np.ndarray
    iterations: int
    energy: float
    residual: float
    energy_history: np.ndarray
    load_history: np.ndarray
    residual_history: list
    stretch_energy: float
    bend_energy: float
    ground_energy: float
    n_load_steps: int
    rod: Rod = field(repr=False)
    converged: bool = True

    def to_dict(self) -> dict:
        """JSON-ready summary (no arrays but the tip and the load path)."""
        return {"status": "converged" if self.converged else "failed",
                "tip": self.tip.tolist(), "iterations": self.iterations,
                "residual": self.residual, "energy": self.energy,
                "stretch_energy": self.stretch_energy, "bend_energy": self.bend_energy,
                "ground_energy": self.ground_energy, "n_load_steps": self.n_load_steps,
                "energy_history": self.energy_history.tolist(),
                "load_history": self.load_history.tolist()}


class _System:
    """The discrete problem on the free DOFs: energy, gradient, banded Hessian."""

    def __init__(self, rod: Rod, f_ext: np.ndarray, ground_y, ground_stiffness: float,
                 contact_radius: float):
        self.rod = rod
        self.x_ref = rod.reference_positions()
        self.free = rod.free_dofs()
        self.n = len(self.free)
        self.u = 3 * rod.dim - 1  # half-bandwidth
        dof_map = -np.ones(3 * rod.n_nodes, dtype=int)
        dof_map[self.free] = np.arange(self.n)
        self.f = f_ext.reshape(-1)[self.free]  # (n,)
        self.energies = [StretchEnergy(rod.kbond, rod.rest_lengths)]
        if np.any(rod.EI_node > 0):
            self.energies.append(BendEnergy(rod.EI_node, rod.rest_lengths))
        self.maps = []
        for en in self.energies:
            idx = dof_map[(3 * en.nodes[:, :, None] + np.arange(3)).reshape(len(en.nodes), -1)]
            gmask = idx >= 0
            r, c = idx[:, :, None], idx[:, None, :]
            hmask = (r >= 0) & (c >= 0) & (r <= c)
            flat = ((self.u + r - c) * self.n + c)[hmask]
            self.maps.append((idx[gmask], gmask, flat, hmask))
        self.ground_y = ground_y
        self.k_ground = float(ground_stiffness)
        self.radius = float(contact_radius)
        if ground_y is not None:
            ydofs = dof_map[3 * np.arange(rod.n_nodes) + 1]
            self.ground_dofs = ydofs[ydofs >= 0]
        scales = [np.max(rod.kbond, initial=0.0), np.max(rod.EI_node, initial=0.0) / rod.dx**3,
                  self.k_ground if ground_y is not None else 0.0]
        self.k_scale = max(scales) if max(scales) > 0 else 1.0

    def positions(self, q: np.ndarray) -> np.ndarray:
        x = self.x_ref.reshape(-1).copy()
        x[self.free] = q
        return x.reshape(-1, 3)

    def retract(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """q moved by dq along a curved path that turns edges instead of stretching them.

        Each free edge e_j (node j -> j+1, j >= 1) changes by de_j = dx_{j+1} - dx_j.
        Split it into a stretch t.de_j and a rotation omega_j = t x de_j / |e_j|; the new
        edge is (|e_j| + t.de_j) times t rotated by |omega_j| about omega_j (Rodrigues),
        and nodes are rebuilt from the clamp. To first order this is q + dq, so the
        Newton direction and the Armijo test are unchanged, but a step that rotates the
        rod by a finite angle no longer stretches its stiff bonds by O(angle^2): Newton
        then converges in a few iterations even when EA L^2 / EI ~ 1e6.
        """
        x = self.positions(q)
        dx = np.zeros_like(x).reshape(-1)
        dx[self.free] = dq
        dx = dx.reshape(-1, 3)
        e = x[2:] - x[1:-1]                       # free edges (n_nodes - 2, 3)
        de = dx[2:] - dx[1:-1]
        length = np.linalg.norm(e, axis=1)
        t = e / length[:, None]
        omega = np.cross(t, de) / length[:, None]  # rotation vector of each edge
        angle = np.linalg.norm(omega, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            axis = np.where(angle[:, None] > 0, omega / angle[:, None], 0.0)
        t_new = t * np.cos(angle)[:, None] + np.cross(axis, t) * np.sin(angle)[:, None]
        l_new = length + np.einsum("nk,nk->n", t, de)
        x_new = x.copy()
        x_new[2:] = x[1] + np.cumsum(l_new[:, None] * t_new, axis=0)
        return x_new.reshape(-1)[self.free]

    def penetration(self, q: np.ndarray) -> np.ndarray:
        return np.maximum(self.ground_y + self.radius - q[self.ground_dofs], 0.0)

    def parts(self, q: np.ndarray, lam: float) -> dict:
        """Energy parts at q, J: stretch, bend, ground, load (= -lam f.(x - x_ref))."""
        x = self.positions(q)
        out = {"stretch": float(geometry.stretch_energy(x, self.rod.kbond, self.rod.rest_lengths)),
               "bend": float(geometry.bend_energy(x, self.rod.EI_node, self.rod.rest_lengths))
               if len(self.energies) > 1 else 0.0,
               "ground": 0.0,
               "load": -lam * float(self.f @ (q - self.x_ref.reshape(-1)[self.free]))}
        if self.ground_y is not None:
            out["ground"] = 0.5 * self.k_ground * float(np.sum(self.penetration(q) ** 2))
        return out

    def energy(self, q: np.ndarray, lam: float) -> tuple[float, float]:
        """Pi(q) and a round-off allowance for comparing two values of it."""
        p = self.parts(q, lam)
        total = sum(p.values())
        if not np.isfinite(total):
            return np.inf, 0.0
        return total, 1e-12 * sum(abs(v) for v in p.values())

    def gradient(self, q: np.ndarray, lam: float, with_hessian: bool = True):
        """grad Pi ``(n,)`` and, optionally, its Hessian in upper band storage ``(u+1, n)``."""
        x = self.positions(q)
        g = -lam * self.f
        ab = np.zeros((self.u + 1) * self.n) if with_hessian else None
        for en, (gidx, gmask, flat, hmask) in zip(self.energies, self.maps):
            g_el, h_el = element_grad_hess(en, x)
            g += np.bincount(gidx, weights=g_el[gmask], minlength=self.n)
            if with_hessian:
                ab += np.bincount(flat, weights=h_el[hmask], minlength=ab.size)
        if with_hessian:
            ab = ab.reshape(self.u + 1, self.n)
        if self.ground_y is not None:
            pen = self.penetration(q)
            np.subtract.at(g, self.ground_dofs, self.k_ground * pen)
            if with_hessian:
                ab[self.u, self.ground_dofs] += self.k_ground * (pen > 0)
        return g, ab

    def newton_step(self, g: np.ndarray, ab: np.ndarray, mu: float):
        """Solve (H + mu I) dq = -g, raising mu until H + mu I is positive definite.

        Returns (dq, mu_used); mu_used = 0 for a pure Newton step.
        """
        if not np.all(np.isfinite(ab)):
            raise LinAlgError("non-finite Hessian")
        shift = 0.0
        for _ in range(40):
            a = ab.copy()
            a[self.u] += shift
            try:
                cb = cholesky_banded(a, lower=False, check_finite=False)
                return cho_solve_banded((cb, False), -g, check_finite=False), shift
            except LinAlgError:
                shift = max(10.0 * shift, mu, 1e-10 * self.k_scale)
        raise LinAlgError("Hessian could not be regularised")


def _newton(system: _System, q: np.ndarray, lam: float, tol: float, max_iter: int,
            history: list, state: dict):
    """Newton iterations at fixed lam. Returns (q, converged, iterations)."""
    f_norm = np.linalg.norm(system.f)
    scale = lam * f_norm if f_norm > 0 else 1.0
    step_tol = 1e-11 * system.rod.length
    max_step = 0.25 * system.rod.length
    for it in range(1, max_iter + 1):
        g, ab = system.gradient(q, lam)
        res = float(np.linalg.norm(g)) / scale
        history.append(res)
        if not np.isfinite(res):
            return q, False, it
        if res <= tol:
            return q, True, it
        try:
            dq, mu = system.newton_step(g, ab, state["mu"])
        except LinAlgError:
            return q, False, it
        state["mu"] = 0.1 * mu
        big = np.max(np.abs(dq))
        if big > max_step:
            dq *= max_step / big
        slope = float(g @ dq)
        if slope >= 0:  # not a descent direction (round-off at the floor)
            return q, False, it
        e0, noise = system.energy(q, lam)
        alpha = 1.0
        for _ in range(40):
            q_new = system.retract(q, alpha * dq)
            e1, _ = system.energy(q_new, lam)
            if e1 <= e0 + 1e-4 * alpha * slope + noise:
                break
            alpha *= 0.5
        else:
            return q, False, it
        q = q_new
        if mu == 0.0 and alpha == 1.0 and big * alpha <= step_tol:
            return q, True, it
    return q, False, max_iter


def solve(rod: Rod, gravity=(0.0, -9.81, 0.0), tip_force=(0.0, 0.0, 0.0), *,
          ground: float | None = None, ground_stiffness: float = 1e4, contact_radius: float = 0.0,
          sleeve_line_density: float = 0.0, v_profile=None, stiffness_law=None,
          tol: float = 1e-8, max_iter: int = 50, n_load_steps: int = 8,
          min_load_step: float = 1e-4) -> Solution:
    """Static equilibrium of ``rod`` under gravity, a dead tip force and an optional ground.

    Parameters
    ----------
    rod : the discrete rod (clamp at the origin, straight along +x).
    gravity : (gx, gy, gz), m/s^2, acting on lumped node masses.
    tip_force : (fx, fy, fz), N, a dead load on the tip node.
    ground : y of a ground plane (unilateral), m, or None.
    ground_stiffness : penalty stiffness per node, N/m: E = 1/2 k pen^2 with
        pen = max(ground + contact_radius - y, 0). A node bearing a load F sinks F/k.
    contact_radius : node radius seen by the ground, m.
    sleeve_line_density : extra mass per length carried by the core (the sleeve), kg/m.
    v_profile : vacuum level (number, callable v(s), or ``(N,)`` array); with it the
        stiffness is scaled by ``stiffness_law`` (default ``StiffnessLaw()``).
    tol : relative residual ||grad Pi|| / ||f|| at convergence.
    max_iter : Newton iterations per load increment before it is halved.
    n_load_steps : initial number of load increments (adapted as the solve goes).
    min_load_step : smallest load increment before giving up.

    Returns a ``Solution``; raises ``ConvergenceError`` when equilibrium is not reached.
    """
    if v_profile is not None:
        rod = rod.with_vacuum(v_profile, stiffness_law)
    g = np.asarray(gravity, dtype=float)
    p = np.asarray(tip_force, dtype=float)
    if g.shape != (3,) or p.shape != (3,):
        raise ValueError("gravity and tip_force must be 3-vectors")
    if rod.dim == 2 and (g[2] != 0 or p[2] != 0):
        raise ValueError("a 2-D rod moves in the x-y plane: gravity and tip_force need z = 0")
    if ground is not None and not ground_stiffness > 0:
        raise ValueError("ground_stiffness must be positive")
    if ground is not None and ground + contact_radius > 0:
        raise ValueError(f"the ground (y = {ground} m, contact radius {contact_radius} m) cuts the clamped base at y = 0")
    if not (int(n_load_steps) == n_load_steps and n_load_steps >= 1):
        raise ValueError(f"n_load_steps must be an integer >= 1, got {n_load_steps!r}")
    if not (tol > 0 and max_iter >= 1 and 0 < min_load_step < 1):
        raise ValueError("need tol > 0, max_iter >= 1 and 0 < min_load_step < 1")
    f_ext = rod.node_masses(sleeve_line_density)[:, None] * g[None, :]
    f_ext[-1] += p
    system = _System(rod, f_ext, ground, ground_stiffness, contact_radius)

    q = system.x_ref.reshape(-1)[system.free].copy()
    lam, dlam = 0.0, 1.0 / n_load_steps
    history: list = []
    energies = [system.energy(q, 0.0)[0]]
    loads = [0.0]
    iterations = 0
    state = {"mu": 0.0}
    while lam < 1.0:
        dlam = min(dlam, 1.0 - lam)
        target = 1.0 if 1.0 - (lam + dlam) < 1e-12 else lam + dlam
        q_new, ok, its = _newton(system, q.copy(), target, tol, max_iter, history, state)
        iterations += its
        if ok:
            q, lam = q_new, target
            energies.append(system.energy(q, lam)[0])
            loads.append(lam)
            if its <= 6:
                dlam *= 2.0
        else:
            dlam *= 0.5
            state["mu"] = 0.0
            if dlam < min_load_step:
                raise ConvergenceError(
                    f"Newton solver did not converge: stuck at load factor {lam:.4g} "
                    f"(increment {dlam:.2g} < min_load_step {min_load_step:g}; "
                    f"last residual {history[-1] if history else float('nan'):.3g}, "
                    f"{iterations} iterations). Is the rod stiff enough to carry the load?",
                    history, lam, system.positions(q))
    x = system.positions(q)
    grad, _ = system.gradient(q, 1.0, with_hessian=False)
    f_norm = np.linalg.norm(system.f)
    parts = system.parts(q, 1.0)
    return Solution(positions=x, tip=x[-1].copy(), iterations=iterations,
                    energy=float(sum(parts.values())),
                    residual=float(np.linalg.norm(grad) / (f_norm if f_norm > 0 else 1.0)),
                    energy_history=np.array(energies), load_history=np.array(loads),
                    residual_history=history, stretch_energy=parts["stretch"],
                    bend_energy=parts["bend"], ground_energy=parts["ground"],
                    n_load_steps=len(loads) - 1, rod=rod)
