"""Effective stiffness of the jammed segment as a function of the local vacuum level v.

The Newton solver models the segment (core + granular sleeve) as one rod whose
stiffness rises with the vacuum level:

    EI(v) = EI_core * (1 + gain * v**exponent)
    EA(v) = EA_core * (1 + axial_gain * v**exponent)

Defaults: ``gain = 20, exponent = 1, axial_gain = 0``. They mirror the contact law
of the DEM, k(v) = k_base (1 + gamma v) with gamma = 20 (docs/model.md, "Vacuum level"):
the bending stiffness the sleeve adds is taken to scale like its contact stiffness,
and the unjammed sleeve (no membrane, no cohesion) is taken to add nothing. These
are a-priori values; ``fit_law`` calibrates ``gain`` and ``exponent`` against a DEM
vacuum sweep (``jamrod calibrate runs/<sweep>/sweep.csv``).

Calibration. A sweep table has one row per vacuum level with columns ``v`` and
``k_eff`` (N/m, effective tip stiffness) or ``tip_y_mean_last`` (m). In the linear
cantilever regime the tip stiffness is proportional to EI (k = 3 EI / L^3), so

    k_eff(v) = k0 * (1 + gain * v**exponent),    delta(v) = delta0 / (1 + gain * v**exponent)

with delta = y_base - tip_y the tip deflection. ``fit_law`` fits (k0 or delta0,
gain, exponent) by least squares on the *relative* residual and reports the RMS
relative error. Large deflections and ground contact break the proportionality
(the seed's 3-D tip lies on the floor for every v): fit ``k_eff`` from the small
tendon-load increments when you can.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class StiffnessLaw:
    """EI(v) = EI_core (1 + gain v^exponent), EA(v) = EA_core (1 + axial_gain v^exponent)."""

    gain: float = 20.0
    exponent: float = 1.0
    axial_gain: float = 0.0

    def __post_init__(self):
        if not (self.gain >= 0 and self.axial_gain >= 0 and self.exponent > 0):
            raise ValueError(f"stiffness law needs gain >= 0, axial_gain >= 0, exponent > 0: {self}")

    def bending_factor(self, v) -> np.ndarray:
        """EI(v) / EI_core, same shape as ``v``."""
        return 1.0 + self.gain * _check_v(v) ** self.exponent

    def axial_factor(self, v) -> np.ndarray:
        """EA(v) / EA_core, same shape as ``v``."""
        return 1.0 + self.axial_gain * _check_v(v) ** self.exponent

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "StiffnessLaw":
        d = d.get("law", d)
        return cls(**{k: float(d[k]) for k in ("gain", "exponent", "axial_gain") if k in d})

    @classmethod
    def load(cls, path) -> "StiffnessLaw":
        """Read a law from JSON (as written by ``jamrod calibrate -o law.json``)."""
        return cls.from_dict(json.loads(Path(path).read_text()))


def _check_v(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    if np.any(~np.isfinite(v)) or np.any(v < 0) or np.any(v > 1):
        raise ValueError("vacuum levels must lie in [0, 1]")
    return v


def half_jammed(v_proximal: float, v_distal: float, length: float):
    """Vacuum profile v(s): ``v_proximal`` for s < length/2, ``v_distal`` beyond (the half-jammed profile)."""
    def profile(s):
        s = np.asarray(s, dtype=float)
        return np.where(s < 0.5 * length, float(v_proximal), float(v_distal))
    return profile


def vacuum_at_nodes(v_profile, s_nodes: np.ndarray) -> np.ndarray:
    """Vacuum level at each node, shape ``(N,)``, from a number, a callable v(s) or an ``(N,)`` array."""
    s_nodes = np.asarray(s_nodes, dtype=float)
    if callable(v_profile):
        v = np.broadcast_to(np.asarray(v_profile(s_nodes), dtype=float), s_nodes.shape)
    else:
        v = np.asarray(v_profile, dtype=float)
        if v.ndim == 0:
            v = np.full(s_nodes.shape, float(v))
        elif v.shape != s_nodes.shape:
            raise ValueError(f"v_profile array must have one level per node {s_nodes.shape}, got {v.shape}")
    return np.array(_check_v(v), dtype=float)


@dataclass
class LawFit:
    """Result of ``fit_law``: the law, the scale (k0 in N/m or delta0 in m) and the fit error."""

    law: StiffnessLaw
    scale: float
    quantity: str
    rms_relative_error: float
    max_relative_error: float
    n_points: int
    n_dropped: int = 0

    def to_dict(self) -> dict:
        return {"law": self.law.to_dict(), "scale": self.scale, "quantity": self.quantity,
                "rms_relative_error": self.rms_relative_error,
                "max_relative_error": self.max_relative_error, "n_points": self.n_points,
                "n_dropped": self.n_dropped}


def fit_law(table, quantity: str = "k_eff", base_y: float = 0.0, fit_exponent: bool | None = None) -> LawFit:
    """Fit the stiffness law to vacuum-sweep results.

    Parameters
    ----------
    table : path of a sweep CSV (columns ``v`` and ``k_eff`` and/or ``tip_y_mean_last``)
        or a pandas DataFrame with those columns.
    quantity : ``"k_eff"`` (fit k_eff = k0 (1 + gain v^p)) or ``"tip_y"`` (fit the tip
        deflection base_y - tip_y_mean_last = delta0 / (1 + gain v^p)).
    base_y : y of the clamp, m (for ``"tip_y"``).
    fit_exponent : fit p too (default: when there are at least 4 distinct levels); else p = 1.

    Rows with a ``status`` other than ``ok`` and rows whose value is nan or inf (a tip
    that did not move) are left out and counted in ``n_dropped``.
    Returns a ``LawFit``; its ``rms_relative_error`` is sqrt(mean((model/data - 1)^2)).
    Raises ``ValueError`` on a table the law cannot be fitted to.
    """
    import pandas as pd
    from scipy.optimize import least_squares

    df = table if isinstance(table, pd.DataFrame) else pd.read_csv(Path(table))
    column = {"k_eff": "k_eff", "tip_y": "tip_y_mean_last"}.get(quantity)
    if column is None:
        raise ValueError(f"quantity must be 'k_eff' or 'tip_y', got {quantity!r}")
    for c in ("v", column):
        if c not in df.columns:
            raise ValueError(f"sweep table has no column {c!r} (columns: {', '.join(map(str, df.columns))})")
    v = pd.to_numeric(df["v"], errors="coerce").to_numpy(dtype=float)
    y = pd.to_numeric(df[column], errors="coerce").to_numpy(dtype=float)
    if quantity == "tip_y":
        y = base_y - y
    # rows of failed runs (status != "ok") and undefined values (nan; inf = the tip did not
    # move, e.g. resting on the ground) carry no stiffness information
    ok = np.isfinite(v) & np.isfinite(y)
    if "status" in df.columns:
        ok &= (df["status"].astype(str).str.strip() == "ok").to_numpy()
    n_dropped = int(np.sum(~ok))
    v, y = v[ok], y[ok]
    _check_v(v)
    if np.any(y <= 0):
        raise ValueError(f"{column} must give a positive {'stiffness' if quantity == 'k_eff' else 'deflection'} in every row")
    n_levels = len(np.unique(v))
    if n_levels < 2 or v.max() <= 0:
        raise ValueError("the fit needs at least two distinct vacuum levels, one of them above 0")
    if fit_exponent is None:
        fit_exponent = n_levels >= 4
    sign = 1.0 if quantity == "k_eff" else -1.0

    def model(params):
        scale, gain = np.exp(params[0]), params[1]
        p = params[2] if fit_exponent else 1.0
        return scale * (1.0 + gain * v**p) ** sign

    def residual(params):
        return model(params) / y - 1.0

    y0 = y[np.argmin(v)]
    ratio = (y[np.argmax(v)] / y0) ** sign
    x0 = [np.log(y0), max(ratio - 1.0, 1e-3)] + ([1.0] if fit_exponent else [])
    lower = [-np.inf, 0.0] + ([0.05] if fit_exponent else [])
    upper = [np.inf, np.inf] + ([20.0] if fit_exponent else [])
    res = least_squares(residual, x0, bounds=(lower, upper), x_scale="jac")
    r = residual(res.x)
    law = StiffnessLaw(gain=float(res.x[1]), exponent=float(res.x[2]) if fit_exponent else 1.0)
    return LawFit(law=law, scale=float(np.exp(res.x[0])), quantity=quantity,
                  rms_relative_error=float(np.sqrt(np.mean(r**2))),
                  max_relative_error=float(np.max(np.abs(r))), n_points=int(len(v)),
                  n_dropped=n_dropped)
