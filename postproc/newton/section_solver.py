"""A loading protocol on a rod with a section law: a path of static equilibria with history.

``solve_protocol(rod, law, protocol)`` (docs/section_law.md):

1. Each interior node takes the law's backbone at its vacuum level (interpolated in v on
   the law's curvature grid) and becomes a set of Iwan elements (``iwan.IwanSection``):
   the node's hysteresis by Masing's rule, its history the elements' plastic curvatures.
2. Gravity and the constant ``tip_force`` are applied from the straight, virgin rod.
3. The protocol's samples (``LoadProtocol.schedule``) are solved one after the other,
   each warm-started from the last equilibrium with the history committed after it.
   Within a load step the history is frozen and the equilibrium minimises the step's
   incremental potential (stretch + sum of l_i W_i(kappa_i) + ground + pusher - loads),
   so the Newton loop of ``solver`` (curved update, Armijo line search,
   Levenberg-Marquardt) solves it unchanged. A step whose Newton loop fails is cut in
   halves (each committed), down to 1 / 2**MAX_CUTS of it; then a
   ``ProtocolConvergenceError`` names the load step.

Within a step each node's curvature is assumed to move one way; the elements' return
mapping is then exact whatever the step size, so the step count sets the curve's
sampling, not its accuracy, except across a reversal inside a step (none in a protocol's
phase).

The rod bends in the x-y plane: gravity, ``tip_force`` and the load direction need z = 0
(the section's history is a signed curvature; a 3-D rod so loaded stays in the plane).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .. import geometry
from .iwan import IwanSection
from .protocol import LoadProtocol
from .rod import Rod
from .section_kernel import SectionRodKernel
from .solver import ConvergenceError, _newton, _System
from .stiffness_law import vacuum_at_nodes

#: a load step is cut in halves at most this many times before the solve gives up
MAX_CUTS = 8
#: default pusher spring (displacement control, Python API) in units of the rod's 3 EI0 / L^3
PUSHER_FACTOR = 100.0


class ProtocolConvergenceError(ConvergenceError):
    """A load step of the protocol has no equilibrium the solver could reach.

    Besides ``ConvergenceError``'s fields: ``step`` (sample number, 0 = gravity),
    ``n_steps``, ``phase`` (name), ``load`` (the step's target load), ``time`` (its stamp)
    and ``partial`` (the ``ProtocolResult`` of the samples before it).
    """

    def __init__(self, message, residual_history, load_factor, positions, *, step, n_steps, phase, load,
                 time, partial=None):
        super().__init__(message, residual_history, load_factor, positions)
        self.step, self.n_steps, self.phase, self.load, self.time = step, n_steps, phase, load, time
        self.partial = partial


class _SectionSystem(_System):
    """The step problem on the free x, y DOFs: stretch, section bending, ground, a pusher on the tip."""

    def __init__(self, rod: Rod, section: IwanSection, f_ext, ground_y, ground_stiffness, contact_radius):
        super().__init__(rod, f_ext, ground_y, ground_stiffness, contact_radius, dim=2)
        self.kernel = SectionRodKernel(rod.kbond, rod.rest_lengths, section, geometry.voronoi_lengths(rod.rest_lengths))
        self.section = section
        self.pusher = None   # (K, travel u, tip x0 (2,), direction (2,))

    def set_loads(self, f_ext: np.ndarray) -> None:
        self.f = f_ext.reshape(-1)[self.free]

    def pusher_gap(self, q: np.ndarray) -> float:
        k, u, x0, d = self.pusher
        return u - float((q[-2:] - x0) @ d)

    def energy(self, q, lam, geom=None):
        total, noise = super().energy(q, lam, geom)
        if self.pusher is not None and np.isfinite(total):
            gap = max(self.pusher_gap(q), 0.0)
            e = 0.5 * self.pusher[0] * gap * gap
            total, noise = total + e, noise + 1e-12 * e
        return total, noise

    def gradient(self, q, lam, with_hessian=True, geom=None):
        g, ab = super().gradient(q, lam, with_hessian, geom)
        if self.pusher is not None:
            k, _, _, d = self.pusher
            gap = self.pusher_gap(q)
            if gap > 0:
                g[-2:] -= k * gap * d
                if with_hessian:
                    ab[self.u, -2] += k * d[0] * d[0]
                    ab[self.u, -1] += k * d[1] * d[1]
                    ab[self.u - 1, -1] += k * d[0] * d[1]
        return g, ab

    def curvature(self, q: np.ndarray) -> np.ndarray:
        return self.kernel.curvature(self.nodes(q))


@dataclass
class ProtocolResult:
    """The path of equilibria of a protocol (arrays over the samples, the start first; SI units).

    time_s, deflection_m (tip displacement from the protocol's start along the load
    direction), force_N (the load on the tip), phase (``load``/``unload``/``reload``),
    load (set force or pusher travel), tip ``(n, 3)``, positions ``(n, N, 3)``,
    curvature and moment ``(n, N-2)`` at the interior nodes. ``static``: positions under
    gravity and ``tip_force`` before the protocol. ``iterations``: all Newton iterations.
    """

    protocol: LoadProtocol
    rod: Rod = field(repr=False)
    time_s: np.ndarray
    deflection_m: np.ndarray
    force_N: np.ndarray
    phase: np.ndarray
    load: np.ndarray
    tip: np.ndarray
    positions: np.ndarray = field(repr=False)
    curvature: np.ndarray = field(repr=False)
    moment: np.ndarray = field(repr=False)
    static: np.ndarray = field(repr=False)
    iterations: int = 0
    cuts: int = 0
    section: IwanSection | None = field(default=None, repr=False)

    def to_frame(self):
        """The force-deflection table (columns time_s, deflection_m, force_N, phase), as postproc.loading's."""
        import pandas as pd

        return pd.DataFrame({"time_s": self.time_s, "deflection_m": self.deflection_m,
                             "force_N": self.force_N, "phase": self.phase})

    def write_csv(self, path) -> None:
        self.to_frame().to_csv(path, index=False)

    def figures(self) -> dict:
        """The DEM summary's figures of this curve (``section_figures.protocol_figures``)."""
        from .section_figures import protocol_figures

        return protocol_figures(self)


def section_of(rod: Rod, law, v_profile) -> IwanSection:
    """The Iwan elements of every interior node, from the law's backbone at the node's vacuum level."""
    v = vacuum_at_nodes(0.0 if v_profile is None else v_profile, rod.s_nodes)[1:-1]
    return IwanSection(law.grid, law.backbones_at(v))


def _check_planar(gravity, protocol: LoadProtocol):
    for name, vec in (("gravity", gravity), ("tip_force", protocol.tip_force),
                      ("load direction (load_direction)", protocol.unit_direction)):
        vec = [float(c) for c in vec]
        if vec[2] != 0.0:
            raise ValueError(f"the section-law rod bends in the x-y plane: {name} = {vec} has a z component")


def solve_protocol(rod: Rod, law, protocol: LoadProtocol, *, gravity=(0.0, -9.81, 0.0), v_profile=None,
                   ground: float | None = None, ground_stiffness: float = 1e4, contact_radius: float = 0.0,
                   sleeve_line_density: float = 0.0, tol: float = 1e-8, max_iter: int = 50) -> ProtocolResult:
    """The protocol's path of static equilibria on ``rod`` whose bending follows the section ``law``.

    ``law``: a ``section_law.SectionLaw``; ``v_profile``: vacuum levels as in ``solve``
    (a number, v(s) or one per node; None: 0). The rod's EA, length, masses and nodes are
    used; its EI is replaced by the law's. Other keywords as ``solve``'s.
    Returns a ``ProtocolResult``; raises ``ProtocolConvergenceError`` naming the load step.
    """
    g = np.asarray(gravity, dtype=float)
    _check_planar(g, protocol)
    section = section_of(rod, law, v_profile)
    rod = replace(rod, EI=section.initial_slope.copy())
    if ground is not None and ground + contact_radius > 0:
        raise ValueError(f"the ground (y = {ground} m, contact radius {contact_radius} m) cuts the clamped base at y = 0")
    f_static = rod.node_masses(sleeve_line_density)[:, None] * g[None, :]
    f_static[-1] += np.asarray(protocol.tip_force, dtype=float)
    system = _SectionSystem(rod, section, f_static, ground, ground_stiffness, contact_radius)
    driver = _Driver(system, protocol, f_static, tol, max_iter)
    return driver.run()


class _Driver:
    """Walks the protocol's samples: applies a load, reaches its equilibrium (cutting steps), commits."""

    def __init__(self, system: _SectionSystem, protocol: LoadProtocol, f_static, tol, max_iter):
        self.system, self.protocol, self.f_static = system, protocol, f_static
        self.tol, self.max_iter = tol, max_iter
        rod = system.rod
        self.f_ref = float(np.max(system.section.initial_slope)) / rod.length**2   # bends the tip ~ L/3
        self.d3 = protocol.unit_direction
        self.d = self.d3[:2].copy()
        self.k_pusher = protocol.pusher_stiffness or PUSHER_FACTOR * 3.0 * float(system.section.initial_slope[0]) / rod.length**3
        self.iterations, self.cuts, self.pusher_force = 0, 0, 0.0
        self.history: list = []
        self.samples: list = []
        self.last = None     # the last converged step: (stage, load before, load after, q before)

    # -- loads ---------------------------------------------------------------------------------
    def _apply(self, stage: str, value: float) -> None:
        sys = self.system
        if stage == "static":
            sys.set_loads(value * self.f_static)
        elif self.protocol.mode == "force":
            f = self.f_static.copy()
            f[-1] += value * self.d3
            sys.set_loads(f)
        else:
            sys.pusher = (self.k_pusher, value, self.x0, self.d)

    def _force_scale(self) -> float:
        return max(float(np.linalg.norm(self.system.f)), self.pusher_force, self.f_ref)

    # -- one step, cut when it fails ------------------------------------------------------------
    def advance(self, q, stage, start, target, where):
        """Equilibrium at load ``target`` from the one at ``start`` (committed), or raise naming ``where``."""
        if target == start and stage != "static":
            return q
        done, step = start, target - start
        smallest = abs(target - start) / 2**MAX_CUTS
        state = {"mu": 0.0}
        while done != target:
            nxt = target if abs(target - done) <= abs(step) * (1 + 1e-12) else done + step
            self._apply(stage, nxt)
            q_new, ok, its = _newton(self.system, self._predict(q, stage, done, nxt), 1.0, self.tol, self.max_iter,
                                     self.history, state, self._force_scale())
            self.iterations += its
            if ok:
                self.last = (stage, done, nxt, q)
                q, done = q_new, nxt
                self.system.section.commit(self.system.curvature(q))
                self._update_pusher_force(q)
                continue
            step *= 0.5
            self.cuts += 1
            state["mu"] = 0.0
            if abs(step) < smallest:
                self._apply(stage, done)
                raise self._failure(q, where, done)
        return q

    def _predict(self, q, stage, done, nxt) -> np.ndarray:
        """Start of the Newton loop: the last step's change extrapolated linearly in the load when this step
        goes on the same way (within a phase), else the last equilibrium. Only the start: the equilibrium
        found does not depend on it."""
        if self.last is None:
            return q.copy()
        stage0, before, after, q_before = self.last
        previous = after - before
        if stage0 != stage or after != done or previous == 0 or (nxt - done) / previous <= 0:
            return q.copy()
        return q + (q - q_before) * ((nxt - done) / previous)

    def _update_pusher_force(self, q) -> None:
        if self.system.pusher is not None:
            self.pusher_force = self.k_pusher * max(self.system.pusher_gap(q), 0.0)

    def _failure(self, q, where, done):
        step, n, phase, load, time = where
        unit = "" if step == 0 else (" N" if self.protocol.mode == "force" else " m")
        what = ("gravity and the tip force" if step == 0 else
                f"load step {step} of {n} (phase {str(phase)!r}, t = {time:.6g} s, load {load:.6g}{unit})")
        msg = (f"section-law rod: {what}: no equilibrium reached after cutting the step {MAX_CUTS} times "
               f"(last equilibrium at load {done:.6g}{unit}; last residual "
               f"{self.history[-1] if self.history else float('nan'):.3g}). The step may pass a limit point "
               "(a softening section under force control): try load_mode = 'displacement', more steps per "
               "phase or a smaller load_max")
        partial = self._result() if self.samples else None
        return ProtocolConvergenceError(msg, self.history, done, self.system.positions(q), step=step, n_steps=n,
                                        phase=str(phase), load=load, time=time, partial=partial)

    # -- the path --------------------------------------------------------------------------------
    def _record(self, q, t, load, phase):
        x = self.system.positions(q)
        kappa = self.system.curvature(q)
        moment, _ = self.system.section.response(kappa, need_tangent=False)
        deflection = float((x[-1] - self.x_tip0) @ self.d3)
        force = load if self.protocol.mode == "force" else self.pusher_force
        self.samples.append((t, deflection, force, phase, load, x, kappa, moment))

    def run(self) -> ProtocolResult:
        sys = self.system
        q = sys.x_ref.reshape(-1)[sys.free].copy()
        if self.protocol.active:
            times, loads, _ = self.protocol.schedule()
            names = self.protocol.timing().phase_names(times)
        else:  # no cycles: the equilibrium under gravity and the tip force only
            times, loads, names = np.array([self.protocol.start]), np.zeros(1), np.array([""])
        n = len(times) - 1
        q = self.advance(q, "static", 0.0, 1.0, (0, n, "gravity", 1.0, self.protocol.start))
        self.static = sys.positions(q)
        self.x_tip0 = self.static[-1].copy()
        self.x0 = q[-2:].copy()
        self._record(q, times[0], 0.0, names[0])
        if self.protocol.active:
            if self.protocol.mode == "force":
                self._apply("force", 0.0)
            for i in range(1, n + 1):
                q = self.advance(q, "protocol", loads[i - 1], loads[i], (i, n, names[i], loads[i], times[i]))
                self._record(q, times[i], loads[i], names[i])
        return self._result()

    def _result(self) -> ProtocolResult:
        cols = list(zip(*self.samples))
        return ProtocolResult(
            protocol=self.protocol, rod=self.system.rod, time_s=np.array(cols[0]), deflection_m=np.array(cols[1]),
            force_N=np.array(cols[2]), phase=np.array(cols[3]), load=np.array(cols[4]),
            tip=np.array([x[-1] for x in cols[5]]), positions=np.array(cols[5]), curvature=np.array(cols[6]),
            moment=np.array(cols[7]), static=self.static, iterations=self.iterations, cuts=self.cuts,
            section=self.system.section)
