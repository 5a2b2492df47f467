"""The figures of a rod's protocol curve, by the DEM runs' definitions (``postproc.loading``).

One definition per figure: the initial stiffness, the yield, the peak, the residual and
the hysteresis are ``postproc.loading.analyse``'s, called once here on the rod's curve
as the run analysis calls it on a DEM run's; the force at a report deflection is
``postproc.loading.secant_stiffness`` times that deflection (its interpolation on the
first loading). The rod is static, so its kinetic energy is zero (``quasi_static`` true).
"""
from __future__ import annotations

import numpy as np

from .. import loading

#: the DEM summary's names, in its order
FIGURE_NAMES = ("initial_stiffness_N_per_m", "peak_force_N", "yield_force_N", "residual_deflection_m",
                "hysteresis_J", "force_at_deflection_N", "tip_deflection_max_m")


def report_key(deflection: float) -> str:
    """The mapping key of a report deflection (m), as JSON writes a float: 0.0001, 0.0005, 0.001, ..."""
    return repr(float(deflection))


def force_at_deflection(deflection: np.ndarray, force: np.ndarray, report_at) -> dict:
    """{report deflection: force (N)} on a loading branch, for the deflections it reaches."""
    out = {}
    for d in report_at:
        if d > 0 and len(deflection) and np.nanmax(deflection) >= d:
            out[report_key(d)] = loading.secant_stiffness(deflection, force, d) * d
    return out


def protocol_figures(result) -> dict:
    """The DEM summary's figures of a ``ProtocolResult`` (None where undefined), and the rest of
    ``postproc.loading.Response`` (initial range, secant, yield deflection, peak deflection, per cycle loops)."""
    protocol = result.protocol
    out = {name: None for name in FIGURE_NAMES}
    out["force_at_deflection_N"] = {}
    if not protocol.active or len(result.time_s) < 2:
        return out
    timing = protocol.timing()
    initial_range = protocol.initial_range or 0.02 * result.rod.length
    response = loading.analyse(result.time_s, result.deflection_m, result.force_N, np.zeros(len(result.time_s)),
                               timing, initial_range=initial_range, secant_at=protocol.secant_at)
    out.update(response.as_dict())
    first = timing.phase_index(result.time_s) == 0
    out["force_at_deflection_N"] = force_at_deflection(result.deflection_m[first], result.force_N[first],
                                                       protocol.report_at)
    out["tip_deflection_max_m"] = float(np.max(result.deflection_m))
    return out
