"""A loading protocol as the quasi-static rod sees it: the loads of a path of static equilibria.

The protocol is the DEM's (docs/loading.md, ``fix load/cycle``): from ``start`` the tip is
loaded along the unit ``direction`` in phases of equal length T = load_max / rate, the
first a loading to ``load_max``, then unloading to 0 and reloading, ``cycles`` times
(``end = "peak"``: the first loading only), then a ``hold`` at zero load. Within a phase
the load goes from its start value a to its end value b as a + (b - a) w(s), s the phase
fraction and w = (1 - cos(pi s)) / 2 (``shape = "cosine"``) or s (``"triangle"``).
``mode = "force"``: a dead tip force; ``"displacement"``: a pusher at that travel pushing
the tip through a spring K (``pusher_stiffness``, N/m), F = K max(u - delta, 0).

A static solution has no time: the rate only orders and stamps the samples, each phase
solved in ``steps_per_phase`` equilibria at s = k / steps_per_phase. Time stamps are the
DEM's, except that a phase's last sample is stamped (1 - 1e-9) T into the phase it closes
(``postproc.loading`` puts time t in phase floor((t - start) / T), which would give the
reversal to the next phase); its load is w at that time, load_max to round-off.

``turning_points`` (Python only) replaces the cycles by any sequence of phase-end loads,
e.g. (P, -P, P, -P): a fully reversed cycle.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..loading import Protocol

#: the DEM summary's report deflections (m): 0.1, 0.5, 1, 2, 5 mm
REPORT_AT_DEFAULT = (1e-4, 5e-4, 1e-3, 2e-3, 5e-3)
#: a phase's last sample sits this fraction of T before the phase's end (see the module docstring)
END_NUDGE = 1e-9


@dataclass(frozen=True)
class LoadProtocol:
    """The loading protocol of one device point (SI units; see the module docstring).

    mode : "force" (N) or "displacement" (m of pusher travel).
    load_max : peak of every cycle; 0: no protocol, only gravity and ``tip_force``.
    cycles, rate, shape, direction, start, hold, end : as the case keys load_cycles,
        load_rate, load_shape, load_direction, tip_force_start, load_hold, load_end.
    initial_range : d0 of the initial stiffness, m (0: 2 % of the rod's free length).
    secant_at : deflection of the secant stiffness, m (0: half the peak).
    pusher_stiffness : K, N/m (displacement; None: 100 x 3 EI0 / L^3 of the rod at the clamp).
    tip_force : a constant dead tip load (N, 3-vector) applied with gravity before the protocol.
    steps_per_phase : equilibria per phase.
    report_at : deflections (m) of ``force_at_deflection_N``.
    turning_points : phase-end loads replacing the cycles (None: load_max, 0, load_max, 0, ...).
    """

    mode: str = "force"
    load_max: float = 0.0
    cycles: int = 1
    rate: float = 1.0
    shape: str = "cosine"
    direction: tuple = (0.0, -1.0, 0.0)
    start: float = 0.0
    hold: float = 0.0
    end: str = "release"
    initial_range: float = 0.0
    secant_at: float = 0.0
    pusher_stiffness: float | None = None
    tip_force: tuple = (0.0, 0.0, 0.0)
    steps_per_phase: int = 80
    report_at: tuple = field(default=REPORT_AT_DEFAULT)
    turning_points: tuple | None = None

    def __post_init__(self):
        problems = []
        if self.mode not in ("force", "displacement"):
            problems.append(f"mode (load_mode) = {self.mode!r}: use 'force' or 'displacement'")
        if self.shape not in ("cosine", "triangle"):
            problems.append(f"shape (load_shape) = {self.shape!r}: use 'cosine' or 'triangle'")
        if self.end not in ("release", "peak"):
            problems.append(f"end (load_end) = {self.end!r}: use 'release' or 'peak'")
        if not (math.isfinite(self.load_max) and self.load_max >= 0):
            problems.append(f"load_max = {self.load_max!r} must be finite and >= 0")
        if not (math.isfinite(self.rate) and self.rate > 0):
            problems.append(f"rate (load_rate) = {self.rate!r} must be positive")
        if int(self.cycles) != self.cycles or self.cycles < 1:
            problems.append(f"cycles (load_cycles) = {self.cycles!r} must be an integer >= 1")
        if int(self.steps_per_phase) != self.steps_per_phase or self.steps_per_phase < 1:
            problems.append(f"steps_per_phase = {self.steps_per_phase!r} must be an integer >= 1")
        if len(self.direction) != 3 or not np.linalg.norm(np.asarray(self.direction, dtype=float)) > 0:
            problems.append(f"direction (load_direction) = {self.direction!r} must be a non-zero 3-vector")
        if self.pusher_stiffness is not None and not self.pusher_stiffness > 0:
            problems.append(f"pusher_stiffness = {self.pusher_stiffness!r} must be positive")
        if self.mode == "displacement" and self.load_max == 0:
            problems.append("load_max = 0 with mode 'displacement': give the pusher's travel (m)")
        if self.turning_points is not None and not len(self.turning_points):
            problems.append("turning_points is empty")
        if problems:
            raise ValueError("loading protocol: " + "; ".join(problems))

    @property
    def unit_direction(self) -> np.ndarray:
        d = np.asarray(self.direction, dtype=float)
        return d / np.linalg.norm(d)

    @property
    def active(self) -> bool:
        """There are load cycles (load_max > 0)."""
        return self.load_max > 0

    @property
    def phase_ends(self) -> list:
        """The load at the end of each phase (N or m)."""
        if self.turning_points is not None:
            return [float(x) for x in self.turning_points]
        if self.end == "peak":
            return [self.load_max]
        return [self.load_max, 0.0] * int(self.cycles)

    @property
    def phase_time(self) -> float:
        """T = load_max / rate, s (every phase; with turning points, load_max their largest magnitude)."""
        peak = max(abs(x) for x in self.phase_ends) if self.turning_points is not None else self.load_max
        return peak / self.rate

    def timing(self) -> Protocol:
        """The ``postproc.loading.Protocol`` of this protocol (phases, for the DEM's figures)."""
        n = len(self.phase_ends)
        return Protocol(start=self.start, phase_time=self.phase_time, cycles=(n + 1) // 2, to_peak=n == 1)

    def wave(self, s: np.ndarray) -> np.ndarray:
        """Fraction of a phase's change done at phase fraction s."""
        s = np.asarray(s, dtype=float)
        return 0.5 * (1.0 - np.cos(np.pi * s)) if self.shape == "cosine" else s

    def schedule(self):
        """The samples of the path: (times ``(n,)``, loads ``(n,)``, phase number ``(n,)``), the start first.

        The first sample is the start (load 0, phase 0); each phase adds ``steps_per_phase``
        samples; a hold adds one at the end, at zero load (phase of the last unloading), when the
        last phase ends at zero load.
        """
        T, k = self.phase_time, int(self.steps_per_phase)
        s = np.arange(1, k + 1) / k
        stamp = s.copy()
        stamp[-1] = 1.0 - END_NUDGE
        times, loads, phases = [self.start], [0.0], [0]
        before = 0.0
        for p, after in enumerate(self.phase_ends):
            times.extend(self.start + (p + stamp) * T)
            loads.extend(before + (after - before) * self.wave(stamp))
            phases.extend([p] * k)
            before = after
        if self.hold > 0 and len(self.phase_ends) > 1 and before == 0.0:
            times.append(self.start + len(self.phase_ends) * T + self.hold)
            loads.append(0.0)
            phases.append(len(self.phase_ends) - 1)
        return np.array(times), np.array(loads), np.array(phases)

    @classmethod
    def from_case(cls, p, steps_per_phase: int | None = None) -> "LoadProtocol":
        """The protocol of a resolved case (keys load_*, tip_force, tip_force_start; ``load_report_at`` if present)."""
        kwargs = dict(mode=p["load_mode"], load_max=float(p["load_max"]), cycles=int(p["load_cycles"]),
                      rate=float(p["load_rate"]), shape=p["load_shape"],
                      direction=tuple(float(c) for c in p["load_direction"]),
                      start=float(p["tip_force_start"]), hold=float(p["load_hold"]), end=p["load_end"],
                      initial_range=float(p.get("load_initial_range_m") or p["load_initial_range"] or 0.0),
                      secant_at=float(p["load_secant_at"]),
                      pusher_stiffness=p.get("load_pusher_k"),
                      tip_force=tuple(float(c) for c in p["tip_force"]))
        report = p.get("load_report_at")
        if report is not None:
            kwargs["report_at"] = tuple(float(x) for x in report)
        if steps_per_phase is not None:
            kwargs["steps_per_phase"] = int(steps_per_phase)
        return cls(**kwargs)
