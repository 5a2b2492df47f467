"""The section law of a jammed segment: its moment-curvature backbone at each vacuum level.

File format (JSON, stable; docs/section_law.md)::

    {"curves": [{"vacuum_level": v,
                 "curvature_1_per_m": [0, k1, k2, ...],
                 "moment_N_m":        [0, M1, M2, ...]}, ...]}

* Each curve is the monotonic loading backbone M(kappa) from zero: kappa >= 0 strictly
  increasing from 0, M >= 0 from 0, at least two points; piecewise linear between the
  points. Negative curvature takes the odd extension, M(-kappa) = -M(kappa).
* Beyond the last point the last slope continues (a backbone measured to kappa_n says
  nothing further; continuing its last tangent is the least assumption and keeps the
  element model of ``iwan`` exact).
* The first slope, M1 / k1, is the unloading stiffness (the Masing rule: every unloading
  starts with the initial slope).
* Between levels the moments at equal curvature are interpolated linearly in v. One curve
  applies to every level; with several, a level outside [lowest, highest] is refused
  (the law says nothing there).

Interpolation is exact on the union of the curves' curvature points: a linear combination
of two piecewise-linear functions is piecewise linear on the union of their breakpoints,
and beyond the last one both continue linearly, so the combination does too.

``section_law_from_backbones`` builds the file's content from (vacuum_level, curvature,
moment) loading backbones, as a bending-cell calibration produces them.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UserError

CURVES_KEY = "curves"
LEVEL_KEY = "vacuum_level"
CURVATURE_KEY = "curvature_1_per_m"
MOMENT_KEY = "moment_N_m"


class SectionLawError(UserError, ValueError):
    """A section law that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Backbone:
    """One loading backbone: points (curvature 1/m, moment N m) from (0, 0), then the last slope."""

    vacuum_level: float
    curvature: np.ndarray
    moment: np.ndarray

    @property
    def slopes(self) -> np.ndarray:
        """Slope of each segment, N m^2, shape ``(n - 1,)``; the last one continues past the end."""
        return np.diff(self.moment) / np.diff(self.curvature)

    @property
    def initial_stiffness(self) -> float:
        """EI0 = M1 / kappa1 (N m^2): the first slope, also the stiffness of every unloading."""
        return float(self.slopes[0])

    def moment_at(self, kappa) -> np.ndarray:
        """M(kappa), N m, odd in kappa, the last slope continued past the last point."""
        return moment_on_backbone(self.curvature, self.moment, kappa)


def moment_on_backbone(curvature: np.ndarray, moment: np.ndarray, kappa) -> np.ndarray:
    """The piecewise-linear backbone through (curvature, moment), odd-extended, last slope continued."""
    k = np.asarray(kappa, dtype=float)
    a = np.abs(k)
    inside = np.interp(a, curvature, moment)
    tail = moment[-1] + (moment[-1] - moment[-2]) / (curvature[-1] - curvature[-2]) * (a - curvature[-1])
    return np.sign(k) * np.where(a > curvature[-1], tail, inside)


class SectionLaw:
    """Moment-curvature backbones at one or more vacuum levels (see the module docstring).

    ``SectionLaw.load(path)`` reads a file; ``SectionLaw.from_dict(d, source)`` a parsed
    one (``source`` names it in errors); ``backbones_at(v)`` gives the moments of the
    interpolated backbone at each level of ``v`` on the law's common curvature grid.
    """

    def __init__(self, curves, source: str = "section law"):
        self.source = str(source)
        self.curves = tuple(sorted(curves, key=lambda c: c.vacuum_level))
        levels = [c.vacuum_level for c in self.curves]
        if not self.curves:
            raise SectionLawError(f"{self.source}: key '{CURVES_KEY}' is empty: give at least one curve")
        if len(set(levels)) != len(levels):
            raise SectionLawError(f"{self.source}: two curves have the same '{LEVEL_KEY}' "
                                  f"({', '.join(f'{v:g}' for v in levels)})")
        self.levels = np.array(levels)
        # the common grid: every curve's curvature points (each backbone is piecewise linear on it)
        self.grid = np.unique(np.concatenate([c.curvature for c in self.curves]))

    # ---- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data, source: str = "section law") -> "SectionLaw":
        if not isinstance(data, dict) or CURVES_KEY not in data:
            raise SectionLawError(f"{source}: missing key '{CURVES_KEY}' (a list of curves, each with "
                                  f"'{LEVEL_KEY}', '{CURVATURE_KEY}', '{MOMENT_KEY}')")
        curves = data[CURVES_KEY]
        if not isinstance(curves, list):
            raise SectionLawError(f"{source}: key '{CURVES_KEY}' must be a list of curves")
        return cls([_parse_curve(c, f"{CURVES_KEY}[{i}]", source) for i, c in enumerate(curves)], source)

    @classmethod
    def load(cls, path) -> "SectionLaw":
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise SectionLawError(f"section law {path}: cannot read it ({exc.strerror or exc})") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SectionLawError(f"section law {path}: not JSON (line {exc.lineno}: {exc.msg})") from None
        return cls.from_dict(data, str(path))

    @classmethod
    def bilinear(cls, EI: float, kappa_yield: float, hardening: float, kappa_end: float | None = None,
                 vacuum_level: float = 1.0) -> "SectionLaw":
        """One bilinear backbone: slope EI to kappa_yield, then hardening x EI (continued past kappa_end)."""
        k_end = kappa_end if kappa_end is not None else 2.0 * kappa_yield
        m_y = EI * kappa_yield
        return section_law_from_backbones(
            [(vacuum_level, [0.0, kappa_yield, k_end], [0.0, m_y, m_y + hardening * EI * (k_end - kappa_yield)])])

    @classmethod
    def linear(cls, EI_by_level: dict, kappa_ref: float = 1.0) -> "SectionLaw":
        """Elastic backbones M = EI(v) kappa, given as {vacuum_level: EI}."""
        return section_law_from_backbones([(v, [0.0, kappa_ref], [0.0, ei * kappa_ref])
                                           for v, ei in EI_by_level.items()])

    def to_dict(self) -> dict:
        return {CURVES_KEY: [{LEVEL_KEY: c.vacuum_level, CURVATURE_KEY: c.curvature.tolist(),
                              MOMENT_KEY: c.moment.tolist()} for c in self.curves]}

    def write(self, path) -> Path:
        from ..jsonio import write_json

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json(path, self.to_dict())
        return path

    # ---- evaluation -------------------------------------------------------------------------
    def check_levels(self, v, where: str = "vacuum level") -> np.ndarray:
        """``v`` as an array, refused when outside [0, 1] or outside the levels the law covers."""
        v = np.asarray(v, dtype=float)
        if np.any(~np.isfinite(v)) or np.any(v < 0) or np.any(v > 1):
            raise SectionLawError(f"{where} must lie in [0, 1], got {v.min():g} .. {v.max():g}")
        lo, hi = self.levels[0], self.levels[-1]
        if len(self.levels) > 1 and (np.any(v < lo - 1e-12) or np.any(v > hi + 1e-12)):
            bad = float(v[(v < lo - 1e-12) | (v > hi + 1e-12)].flat[0])
            raise SectionLawError(f"{self.source}: the curves cover vacuum levels {lo:g} .. {hi:g}; "
                                  f"{where} {bad:g} is outside them (add a curve at that level)")
        return v

    def backbones_at(self, v) -> np.ndarray:
        """Moments of the backbone at each level of ``v`` on ``self.grid``, shape ``v.shape + (n_grid,)``."""
        v = self.check_levels(v)
        on_grid = np.array([c.moment_at(self.grid) for c in self.curves])    # (n_curves, n_grid)
        if len(self.curves) == 1:
            return np.broadcast_to(on_grid[0], v.shape + self.grid.shape).copy()
        upper = np.clip(np.searchsorted(self.levels, v, side="right"), 1, len(self.levels) - 1)
        v0, v1 = self.levels[upper - 1], self.levels[upper]
        w = np.clip((v - v0) / (v1 - v0), 0.0, 1.0)[..., None]
        return (1.0 - w) * on_grid[upper - 1] + w * on_grid[upper]

    def moment(self, kappa, v) -> np.ndarray:
        """Backbone moment M(kappa; v), N m (``kappa`` and ``v`` broadcast)."""
        kappa, v = np.broadcast_arrays(np.asarray(kappa, dtype=float), np.asarray(v, dtype=float))
        m = self.backbones_at(v.reshape(-1))
        out = [moment_on_backbone(self.grid, m_i, k_i) for m_i, k_i in zip(m, kappa.reshape(-1))]
        return np.array(out, dtype=float).reshape(kappa.shape)

    def initial_stiffness(self, v) -> np.ndarray:
        """EI0(v) = the first slope at each level, N m^2."""
        m = self.backbones_at(v)
        return m[..., 1] / self.grid[1]

    def describe(self) -> dict:
        """A summary for reports: source, levels, points and EI0 per curve."""
        return {"source": self.source, "vacuum_levels": self.levels.tolist(),
                "points": [len(c.curvature) for c in self.curves],
                "EI0_N_m2": [c.initial_stiffness for c in self.curves]}


def _number(value, key: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SectionLawError(f"{source}: key '{key}' must be a number, got {value!r}")
    if not math.isfinite(value):
        raise SectionLawError(f"{source}: key '{key}' = {value!r} is not a finite number")
    return float(value)


def _numbers(values, key: str, source: str) -> np.ndarray:
    if not isinstance(values, (list, tuple, np.ndarray)):
        raise SectionLawError(f"{source}: key '{key}' must be a list of numbers, got {values!r}")
    return np.array([_number(x, f"{key}[{i}]", source) for i, x in enumerate(values)], dtype=float)


def _parse_curve(curve, where: str, source: str) -> Backbone:
    """One curve of the file, every rule checked; errors name ``source`` and the key."""
    if not isinstance(curve, dict):
        raise SectionLawError(f"{source}: key '{where}' must be an object with '{LEVEL_KEY}', "
                              f"'{CURVATURE_KEY}' and '{MOMENT_KEY}'")
    for key in (LEVEL_KEY, CURVATURE_KEY, MOMENT_KEY):
        if key not in curve:
            raise SectionLawError(f"{source}: missing key '{where}.{key}'")
    v = _number(curve[LEVEL_KEY], f"{where}.{LEVEL_KEY}", source)
    if not 0.0 <= v <= 1.0:
        raise SectionLawError(f"{source}: key '{where}.{LEVEL_KEY}' = {v:g} is outside [0, 1]")
    kappa = _numbers(curve[CURVATURE_KEY], f"{where}.{CURVATURE_KEY}", source)
    moment = _numbers(curve[MOMENT_KEY], f"{where}.{MOMENT_KEY}", source)
    if len(kappa) != len(moment):
        raise SectionLawError(f"{source}: keys '{where}.{CURVATURE_KEY}' and '{where}.{MOMENT_KEY}' have "
                              f"{len(kappa)} and {len(moment)} points: give one moment per curvature")
    if len(kappa) < 2:
        raise SectionLawError(f"{source}: key '{where}.{CURVATURE_KEY}' has {len(kappa)} point(s): a backbone "
                              "needs at least 2 (the origin and one more)")
    if kappa[0] != 0.0 or moment[0] != 0.0:
        raise SectionLawError(f"{source}: key '{where}': the first point is ({kappa[0]:g}, {moment[0]:g}); a "
                              "backbone starts at zero curvature and zero moment")
    steps = np.diff(kappa)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise SectionLawError(f"{source}: key '{where}.{CURVATURE_KEY}[{i}]' = {kappa[i]:g} after {kappa[i - 1]:g}: "
                              "the curvature must increase along a loading backbone")
    if np.any(moment < 0):
        i = int(np.argmax(moment < 0))
        raise SectionLawError(f"{source}: key '{where}.{MOMENT_KEY}[{i}]' = {moment[i]:g} is negative: a loading "
                              "backbone carries a non-negative moment (negative curvature is its odd extension)")
    if moment[1] <= 0:
        raise SectionLawError(f"{source}: key '{where}.{MOMENT_KEY}[1]' = {moment[1]:g}: the first slope (the "
                              "unloading stiffness) must be positive")
    return Backbone(vacuum_level=v, curvature=kappa, moment=moment)


def section_law_from_backbones(backbones, source: str = "section law") -> SectionLaw:
    """A ``SectionLaw`` from loading backbones [(vacuum_level, curvature array, moment array), ...].

    The arrays are checked as a file's are (``source`` names them in errors). Write the
    file with ``law.write(path)`` (or ``law.to_dict()`` for its content).
    """
    data = {CURVES_KEY: [{LEVEL_KEY: float(v), CURVATURE_KEY: [float(x) for x in np.asarray(k).ravel()],
                          MOMENT_KEY: [float(x) for x in np.asarray(m).ravel()]} for v, k, m in backbones]}
    return SectionLaw.from_dict(data, source)
