"""Quasi-static Newton-Raphson solver for the clamped discrete rod.

Minimises the total potential on the free DOFs (nodes 2..N-1; x, y or x, y, z)

    Pi(q) = E_stretch + E_bend + E_ground - lam * sum_k f_k . (x_k - x_ref_k)

with f_k = m_k g (+ the dead tip force at the tip node) and lam the load factor.
x_ref is the straight reference configuration, so Pi = 0 there for every lam.

* Gradient and Hessian are analytic (``energies.RodKernel``: stretch and bending in
  one pass, edge by edge), written into symmetric band storage (half-bandwidth
  3 dim - 1: the bending stencil spans three nodes) by one precomputed scatter and
  factorised with LAPACK's banded Cholesky (``dpbtrf``, what
  ``scipy.linalg.cholesky_banded`` calls): O(N) per iteration, a few dozen numpy calls.
* A 3-D rod whose loads lie in the x-y plane is solved on the x, y DOFs: it stays in
  the plane exactly anyway (zero z-gradient, no z coupling in the Hessian).
* Indefinite Hessian (compressed bonds, large rotations): Levenberg-Marquardt,
  (H + mu I) dq = -g with mu raised tenfold until the Cholesky succeeds.
* Backtracking (Armijo) line search on Pi; a configuration with a fold-back
  (infinite bending energy) is rejected like any energy increase.
* Load: by default (``n_load_steps=None``) the full load is tried first from the
  straight rod, on a budget of ``FIRST_TRY_ITER`` iterations; if that fails, load
  continuation starts over from the straight rod in increments of 1/``AUTO_LOAD_STEPS``.
  Continuation (also what an explicit ``n_load_steps`` asks for): lam = 0 -> 1 in
  adaptive increments, each warm-started from the last equilibrium; an increment whose
  Newton loop fails is halved and retried; below ``min_load_step`` a
  ``ConvergenceError`` is raised.

Convergence of one increment: ||grad Pi||_2 <= tol * lam * ||f||_2 (free DOFs), or a
full, unregularised Newton step smaller than 1e-11 * length (the residual is then at
its round-off floor: with bonds of k = EA/dx ~ 1e6 N/m the bond forces carry an
absolute error ~ k * 1e-16 * L, which can exceed tol times tiny nodal loads at large N).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import LinAlgError
from scipy.linalg.lapack import dpbtrf as _pbtrf, dpbtrs as _pbtrs

from .. import geometry
from .energies import BendEnergy, RodKernel, StretchEnergy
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
    """The discrete problem on the free DOFs: energy, gradient, banded Hessian.

    ``dim`` (default ``rod.dim``) is the number of coordinates per free node the
    solver moves: a 3-D problem whose loads lie in the x-y plane is solved with
    ``dim=2`` (see ``solve``). Values and derivatives come from ``RodKernel``.
    """

    def __init__(self, rod: Rod, f_ext: np.ndarray, ground_y, ground_stiffness: float,
                 contact_radius: float, dim: int | None = None):
        self.rod = rod
        self.dim = D = int(dim or rod.dim)
        self.x_ref = rod.reference_positions()
        nodes = np.arange(2, rod.n_nodes)
        self.free = (3 * nodes[:, None] + np.arange(D)[None, :]).reshape(-1)
        self.n = len(self.free)
        self.u = 3 * D - 1  # half-bandwidth
        self.f = f_ext.reshape(-1)[self.free]  # (n,)
        self.q_ref = self.x_ref.reshape(-1)[self.free]
        self.bend = bool(np.any(rod.EI_node > 0))
        self.kernel = RodKernel(rod.kbond, rod.rest_lengths, rod.EI_node if self.bend else None, D)
        self.X_held = self.x_ref[:2, :D].copy()  # nodes 0 and 1
        self.ground_y = ground_y
        self.k_ground = float(ground_stiffness)
        self.radius = float(contact_radius)
        if ground_y is not None:
            self.ground_dofs = D * np.arange(rod.n_nodes - 2) + 1  # y of every free node
        scales = [np.max(rod.kbond, initial=0.0), np.max(rod.EI_node, initial=0.0) / rod.dx**3,
                  self.k_ground if ground_y is not None else 0.0]
        self.k_scale = max(scales) if max(scales) > 0 else 1.0

    @property
    def energies(self) -> list:
        """The energies as element objects (``StretchEnergy``, ``BendEnergy``), for dense checks."""
        out = [StretchEnergy(self.rod.kbond, self.rod.rest_lengths)]
        if self.bend:
            out.append(BendEnergy(self.rod.EI_node, self.rod.rest_lengths))
        return out

    def positions(self, q: np.ndarray) -> np.ndarray:
        x = self.x_ref.reshape(-1).copy()
        x[self.free] = q
        return x.reshape(-1, 3)

    def nodes(self, q: np.ndarray) -> np.ndarray:
        """The solver's coordinates of all nodes, ``(N, dim)``."""
        return np.concatenate((self.X_held, q.reshape(-1, self.dim)))

    def direction(self, q: np.ndarray, dq: np.ndarray, geom=None):
        """Precompute the curved path of ``retract`` along dq (``geom``: nodes, edges, lengths at q)."""
        X, e, length = geom if geom is not None else (self.nodes(q), *self.kernel.edges(self.nodes(q)))
        dX = dq.reshape(-1, self.dim)
        de = dX.copy()               # de_j = dx_{j+1} - dx_j on the free edges j >= 1 (dx_1 = 0)
        de[1:] -= dX[:-1]
        lf = length[1:]
        t = e[1:] / lf[:, None]
        dpar = np.einsum("ij,ij->i", t, de)        # stretch part t . de
        dperp = de - dpar[:, None] * t             # rotation part, normal to the edge
        pn = np.sqrt(np.einsum("ij,ij->i", dperp, dperp))
        normal = dperp / np.maximum(pn, 1e-300)[:, None]
        return X[1], t, normal, lf, dpar, pn / lf

    def trial(self, path, alpha: float) -> np.ndarray:
        """The point at step length alpha along a ``direction`` path, as free DOFs."""
        x1, t, normal, lf, dpar, angle = path
        c, s = np.cos(alpha * angle), np.sin(alpha * angle)
        steps = (lf + alpha * dpar)[:, None] * (t * c[:, None] + normal * s[:, None])
        return (x1 + np.cumsum(steps, axis=0)).reshape(-1)

    def retract(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """q moved by dq along a curved path that turns edges instead of stretching them.

        Each free edge e_j (node j -> j+1, j >= 1) changes by de_j = dx_{j+1} - dx_j.
        Split it into a stretch t.de_j and a rotation by |de_perp| / |e_j| towards
        de_perp = de_j - (t.de_j) t (the rotation vector t x de_j / |e_j| of Rodrigues'
        formula); the new edge is (|e_j| + t.de_j) times t so rotated, and nodes are
        rebuilt from the clamp. To first order this is q + dq, so the Newton direction
        and the Armijo test are unchanged, but a step that rotates the rod by a finite
        angle does not stretch its stiff bonds by O(angle^2) (the plain update q + dq
        does): Newton then converges
        in a few iterations even when EA L^2 / EI ~ 1e6.
        """
        return self.trial(self.direction(q, dq), 1.0)

    def penetration(self, q: np.ndarray) -> np.ndarray:
        return np.maximum(self.ground_y + self.radius - q[self.ground_dofs], 0.0)

    def parts(self, q: np.ndarray, lam: float) -> dict:
        """Energy parts at q, J: stretch, bend, ground, load (= -lam f.(x - x_ref)).

        Computed with ``postproc.geometry`` (the shared definition): for reports.
        """
        x = self.positions(q)
        out = {"stretch": float(geometry.stretch_energy(x, self.rod.kbond, self.rod.rest_lengths)),
               "bend": float(geometry.bend_energy(x, self.rod.EI_node, self.rod.rest_lengths))
               if self.bend else 0.0,
               "ground": 0.0,
               "load": -lam * float(self.f @ (q - self.q_ref))}
        if self.ground_y is not None:
            out["ground"] = 0.5 * self.k_ground * float(np.sum(self.penetration(q) ** 2))
        return out

    def energy(self, q: np.ndarray, lam: float, geom=None) -> tuple[float, float]:
        """Pi(q) and a round-off allowance for comparing two values of it.

        ``geom``: (nodes, edges, lengths) at q when already known.
        """
        if geom is None:
            es, eb = self.kernel.energy(self.nodes(q))
        else:
            es, eb = self.kernel.energy(geom[0], geom[1], geom[2])
        load = -lam * float(self.f @ (q - self.q_ref))
        eg = 0.0
        if self.ground_y is not None:
            pen = self.penetration(q)
            eg = 0.5 * self.k_ground * float(pen @ pen)
        total = es + eb + eg + load
        if not np.isfinite(total):
            return np.inf, 0.0
        return total, 1e-12 * (abs(es) + abs(eb) + eg + abs(load))

    def gradient(self, q: np.ndarray, lam: float, with_hessian: bool = True, geom=None):
        """grad Pi ``(n,)`` and, optionally, its Hessian in upper band storage ``(u+1, n)``."""
        if geom is None:
            g, ab = self.kernel.grad_hess(self.nodes(q), with_hessian)
        else:
            g, ab = self.kernel.grad_hess(geom[0], with_hessian, geom[1], geom[2])
        g -= lam * self.f
        if self.ground_y is not None:
            pen = self.penetration(q)
            g[self.ground_dofs] -= self.k_ground * pen
            if with_hessian:
                ab[self.u, self.ground_dofs] += self.k_ground * (pen > 0)
        return g, ab

    def newton_step(self, g: np.ndarray, ab: np.ndarray, mu: float):
        """Solve (H + mu I) dq = -g, raising mu until H + mu I is positive definite.

        Returns (dq, mu_used); mu_used = 0 for a pure Newton step. LAPACK's banded
        Cholesky (``dpbtrf``/``dpbtrs``, what ``scipy.linalg.cholesky_banded`` and
        ``cho_solve_banded`` call) without the wrappers' checks.
        """
        if not np.all(np.isfinite(ab)):
            raise LinAlgError("non-finite Hessian")
        shift = 0.0
        diag = ab[self.u].copy()
        for _ in range(40):
            ab[self.u] = diag + shift
            cb, info = _pbtrf(ab, lower=0, overwrite_ab=0)
            if info == 0:
                dq, info = _pbtrs(cb, -g, lower=0)
                if info == 0 and np.all(np.isfinite(dq)):
                    ab[self.u] = diag
                    return dq, shift
            elif info < 0:  # pragma: no cover - a bad argument, not an indefinite matrix
                raise LinAlgError(f"dpbtrf: illegal argument {-info}")
            shift = max(10.0 * shift, mu, 1e-10 * self.k_scale)
        ab[self.u] = diag
        raise LinAlgError("Hessian could not be regularised")


def _newton(system: _System, q: np.ndarray, lam: float, tol: float, max_iter: int,
            history: list, state: dict, force_scale: float | None = None):
    """Newton iterations at fixed lam. Returns (q, converged, iterations).

    Converged when ||grad Pi|| <= tol * scale, scale = ``force_scale`` (N) if given, else
    lam ||f||; or at the round-off floor of the step (see the module docstring).
    """
    f_norm = np.linalg.norm(system.f)
    scale = force_scale if force_scale else (lam * f_norm if f_norm > 0 else 1.0)
    step_tol = 1e-11 * system.rod.length
    max_step = 0.25 * system.rod.length
    X = system.nodes(q)
    geom = (X, *system.kernel.edges(X))
    e0, noise = system.energy(q, lam, geom)
    for it in range(1, max_iter + 1):
        g, ab = system.gradient(q, lam, geom=geom)
        res = float(np.sqrt(g @ g)) / scale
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
        path = system.direction(q, dq, geom)
        alpha = 1.0
        for _ in range(40):
            q_new = system.trial(path, alpha)
            X_new = system.nodes(q_new)
            geom_new = (X_new, *system.kernel.edges(X_new))
            e1, noise1 = system.energy(q_new, lam, geom_new)
            if e1 <= e0 + 1e-4 * alpha * slope + noise:
                break
            alpha *= 0.5
        else:
            return q, False, it
        q, geom, e0, noise = q_new, geom_new, e1, noise1
        if mu == 0.0 and alpha == 1.0 and big * alpha <= step_tol:
            return q, True, it
    return q, False, max_iter


#: n_load_steps=None: iterations allowed to the full load from the straight rod before the
#: solver falls back to continuation in increments of 1/AUTO_LOAD_STEPS.
FIRST_TRY_ITER = 40
AUTO_LOAD_STEPS = 8


def solve(rod: Rod, gravity=(0.0, -9.81, 0.0), tip_force=(0.0, 0.0, 0.0), *,
          ground: float | None = None, ground_stiffness: float = 1e4, contact_radius: float = 0.0,
          sleeve_line_density: float = 0.0, v_profile=None, stiffness_law=None,
          tol: float = 1e-8, max_iter: int = 50, n_load_steps: int | None = None,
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
    n_load_steps : initial number of load increments (adapted as the solve goes); None
        (default): the full load at once, then 1/8 increments if that fails.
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
    auto = n_load_steps is None
    if not auto and not (int(n_load_steps) == n_load_steps and n_load_steps >= 1):
        raise ValueError(f"n_load_steps must be None or an integer >= 1, got {n_load_steps!r}")
    if not (tol > 0 and max_iter >= 1 and 0 < min_load_step < 1):
        raise ValueError("need tol > 0, max_iter >= 1 and 0 < min_load_step < 1")
    f_ext = rod.node_masses(sleeve_line_density)[:, None] * g[None, :]
    f_ext[-1] += p
    # A 3-D rod loaded in the x-y plane stays in it: at z = 0 the z-gradient vanishes and
    # the Hessian does not couple z to x, y, so every Newton step has dz = 0. Solve it on x, y.
    planar = rod.dim == 3 and g[2] == 0 and p[2] == 0
    system = _System(rod, f_ext, ground, ground_stiffness, contact_radius, dim=2 if planar else None)

    q = system.x_ref.reshape(-1)[system.free].copy()
    lam, dlam = 0.0, (1.0 if auto else 1.0 / n_load_steps)
    first_try = auto  # the whole load at once, on a short budget; then continuation
    history: list = []
    energies = [system.energy(q, 0.0)[0]]
    loads = [0.0]
    iterations = 0
    state = {"mu": 0.0}
    while lam < 1.0:
        dlam = min(dlam, 1.0 - lam)
        target = 1.0 if 1.0 - (lam + dlam) < 1e-12 else lam + dlam
        budget = min(max_iter, FIRST_TRY_ITER) if first_try else max_iter
        q_new, ok, its = _newton(system, q.copy(), target, tol, budget, history, state)
        iterations += its
        was_first, first_try = first_try, False
        if ok:
            q, lam = q_new, target
            energies.append(system.energy(q, lam)[0])
            loads.append(lam)
            if its <= 6:
                dlam *= 2.0
        elif was_first:  # start over from the straight rod, in small increments
            dlam = 1.0 / AUTO_LOAD_STEPS
            state["mu"] = 0.0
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
