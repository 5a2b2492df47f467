"""The force-deflection response of a loading protocol: curve, phases and the figures a designer reads.

A protocol (docs/loading.md) loads the tip from t0 for ``cycles`` cycles, each a load (the
first) or reload phase and an unload phase of equal length T, then holds at zero load. The
deck's fix load/cycle prints the tip's deflection along the load direction and the load's force
on it (thermo ``f_load[1]``, ``f_load[2]``), both positive along the direction.

Definitions (the ones experiments on jamming beams report; docs/loading.md):

- initial stiffness k0: least-squares slope of F against deflection over the first loading,
  for deflections from ``INITIAL_START`` x d0 to d0, d0 the stated initial range (case key
  ``load_initial_range``; a jammed sleeve starts to slip within millimetres, so k0 is quoted
  at a stated deflection scale, not at a fraction of whatever peak the test reached);
- secant stiffness at d: F(d) / d on the first loading;
- tangent stiffness: least-squares slope over a window of ``TANGENT_WINDOW`` x the peak
  deflection, centred on each point of the first loading;
- yield: the first point of the first loading (past d0) where the tangent
  stiffness falls below ``YIELD_FRACTION`` x k0; the yield force is F there (None: it did
  not yield);
- residual deflection: the deflection at the end of the run (after the hold at zero load);
  None for a run that ends at the first loading's peak (case key ``load_end = "peak"``), which
  has no unloading, so no residual and no loop either;
- hysteresis of a cycle: the net work of the load over it, the integral of F d(deflection)
  from the start of its loading to the end of its unloading (the loop's area when it
  closes); ``hysteresis_J`` is that of the last cycle;
- quasi-static: the largest kinetic energy from the start of the first loading to the end of
  the last unloading stays below ``ke_bound`` x the load's work over the first loading (the
  test's energy scale). For a steady rate v on a mode of frequency omega the ratio is about
  (v / (omega d_peak))^2 = (T1 / (2 pi T))^2: 3e-3 at T = 3 T1, the rate the runner allows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

INITIAL_START = 0.1            # the initial range starts at this fraction of d0 (the first samples carry the start)
TANGENT_WINDOW = 0.1           # fraction of the first loading's peak deflection
YIELD_FRACTION = 0.5           # tangent below half the initial stiffness: yielded

PHASES = ("load", "unload", "reload")


@dataclass(frozen=True)
class Protocol:
    """Timing of a loading protocol (s): start t0, phase length T, number of cycles; ``to_peak``: the run
    ends at the first loading's peak (load_end = "peak")."""

    start: float
    phase_time: float
    cycles: int
    to_peak: bool = False

    @classmethod
    def from_params(cls, params: dict) -> "Protocol | None":
        """The protocol of a run's params.json (load_protocol, tip_force_start, load_phase_time, load_cycles,
        load_end), None when the run has none."""
        from .params import flat

        p = flat(params)
        if not p.get("load_protocol"):
            return None
        return cls(float(p["tip_force_start"]), float(p["load_phase_time"]), int(p["load_cycles"]),
                   p.get("load_end") == "peak")

    @property
    def end(self) -> float:
        """End of the last unloading (s); of the first loading when the run ends at its peak."""
        return self.start + (1 if self.to_peak else 2 * self.cycles) * self.phase_time

    def phase_index(self, time: np.ndarray) -> np.ndarray:
        """Phase number of every time: -1 before the start, 0, 1, ... during, the last phase's number after."""
        k = np.floor((np.asarray(time, dtype=float) - self.start) / self.phase_time).astype(int)
        return np.clip(k, -1, 2 * self.cycles - 1)

    def phase_names(self, time: np.ndarray) -> np.ndarray:
        """``load``, ``unload``, ``reload`` per time ('' before the start; the hold counts as the last unload)."""
        k = self.phase_index(time)
        names = np.where(k % 2 == 1, "unload", np.where(k == 0, "load", "reload"))
        return np.where(k < 0, "", names)


def _slope(x: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope of y against x (nan with fewer than 3 points or no spread in x)."""
    if len(x) < 3 or np.ptp(x) == 0:
        return float("nan")
    xm, ym = x.mean(), y.mean()
    return float(((x - xm) * (y - ym)).sum() / ((x - xm) ** 2).sum())


def initial_stiffness(deflection: np.ndarray, force: np.ndarray, initial_range: float) -> float:
    """k0 (N/m) of a loading branch: the slope over deflections INITIAL_START d0 .. d0 (d0 = initial_range, m)."""
    m = (deflection >= INITIAL_START * initial_range) & (deflection <= initial_range)
    return _slope(deflection[m], force[m])


def tangent_stiffness(deflection: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Local least-squares slope dF/d(deflection) (N/m) at every point of a loading branch."""
    half = 0.5 * TANGENT_WINDOW * np.nanmax(deflection)
    out = np.full(len(deflection), np.nan)
    for i, d in enumerate(deflection):
        m = np.abs(deflection - d) <= half
        out[i] = _slope(deflection[m], force[m])
    return out


def secant_stiffness(deflection: np.ndarray, force: np.ndarray, at: float) -> float:
    """F(at) / at (N/m) on a loading branch, F interpolated; nan when the branch does not reach ``at``."""
    if at <= 0 or np.nanmax(deflection) < at:
        return float("nan")
    order = np.argsort(deflection, kind="stable")
    return float(np.interp(at, deflection[order], force[order]) / at)


def yield_point(deflection: np.ndarray, force: np.ndarray, k0: float,
                initial_range: float) -> tuple[float | None, float | None]:
    """(deflection, force) where the tangent first drops below YIELD_FRACTION k0 past the initial range; (None, None)."""
    if not np.isfinite(k0) or k0 <= 0:
        return None, None
    tangent = tangent_stiffness(deflection, force)
    past = deflection > initial_range
    below = np.nonzero(past & (tangent < YIELD_FRACTION * k0))[0]
    if not len(below):
        return None, None
    i = below[0]
    return float(deflection[i]), float(force[i])


def work(deflection: np.ndarray, force: np.ndarray) -> float:
    """The load's work along a path, trapezoidal integral of F d(deflection) (J)."""
    if len(deflection) < 2:
        return 0.0
    return float(np.sum(0.5 * (force[1:] + force[:-1]) * np.diff(deflection)))


@dataclass
class Response:
    """The figures of one protocol run (SI units; None where not defined)."""

    initial_stiffness_N_per_m: float | None
    initial_range_m: float | None
    secant_stiffness_N_per_m: float | None
    secant_at_m: float | None
    yield_force_N: float | None
    yield_deflection_m: float | None
    peak_deflection_m: float | None
    peak_force_N: float | None
    residual_deflection_m: float | None
    hysteresis_J: float | None
    hysteresis_per_cycle_J: list
    quasi_static: bool
    ke_over_work_max: float | None

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def analyse(time, deflection, force, kinetic, protocol: Protocol, initial_range: float, secant_at: float = 0.0,
            ke_bound: float = 0.01) -> Response:
    """The Response of a protocol run from its samples (arrays of equal length, in time order).

    ``initial_range`` d0 (m) of the initial stiffness (the runs' params.json always give it; 0 takes a
    quarter of the first loading's peak, for curves from elsewhere).
    """
    time, deflection, force = (np.asarray(a, dtype=float) for a in (time, deflection, force))
    k = protocol.phase_index(time)
    first = k == 0
    d1, f1 = deflection[first], force[first]
    if len(d1) < 3:
        return Response(None, None, None, None, None, None, None, None, None, None, [], False, None)
    peak = float(np.nanmax(d1))
    d0 = initial_range if initial_range > 0 else 0.25 * peak
    k0 = initial_stiffness(d1, f1, d0)
    at = secant_at if secant_at > 0 else 0.5 * peak
    secant = secant_stiffness(d1, f1, at)
    y_defl, y_force = yield_point(d1, f1, k0, d0)
    loops = []
    for c in range(0 if protocol.to_peak else protocol.cycles):  # each cycle closed at both ends: its loading's start to its unloading's end
        t0 = protocol.start + 2 * c * protocol.phase_time
        m = (time >= t0) & (time <= t0 + 2 * protocol.phase_time)
        loops.append(work(deflection[m], force[m]) if m.sum() >= 2 else None)
    # quasi-static: the largest kinetic energy of the protocol against the first loading's work
    in_protocol = (k >= 0) & (time <= protocol.end)
    loading_work = work(d1, f1)
    ratio = None
    if kinetic is not None and in_protocol.any() and loading_work > 0:
        ratio = float(np.nanmax(np.asarray(kinetic, dtype=float)[in_protocol]) / loading_work)

    def fin(x):
        return float(x) if x is not None and np.isfinite(x) else None

    return Response(
        initial_stiffness_N_per_m=fin(k0), initial_range_m=fin(d0), secant_stiffness_N_per_m=fin(secant), secant_at_m=fin(at),
        yield_force_N=fin(y_force), yield_deflection_m=fin(y_defl), peak_deflection_m=fin(peak),
        peak_force_N=fin(np.nanmax(f1)), residual_deflection_m=None if protocol.to_peak else fin(deflection[-1]),
        hysteresis_J=fin(loops[-1]) if loops else None, hysteresis_per_cycle_J=[fin(x) for x in loops],
        quasi_static=bool(ratio is not None and ratio < ke_bound), ke_over_work_max=fin(ratio))
