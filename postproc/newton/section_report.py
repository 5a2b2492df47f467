"""Files of a section-law solve of a case: force_deflection.csv, newton.json, newton.png.

``solve_and_report(problem, law, out_dir, case)`` runs ``solve_protocol`` on a
``case.section_problem_from_case`` problem and writes, in the DEM frame (positions
shifted by the problem's offset):

* ``force_deflection.csv``: time_s, deflection_m, force_N, phase (postproc.loading's columns),
  when the case has a protocol (load_max > 0);
* ``newton.json``: status, the DEM summary's figures under their names
  (``section_figures.FIGURE_NAMES`` and the rest of ``postproc.loading.Response``),
  the tip at the end and under gravity alone, iterations, step cuts, the model and the law;
* ``newton.png``: the rod under gravity, at the peak and at the end; the force-deflection curve.

A protocol that does not converge writes what it reached (status "not converged", the
message naming the load step) and returns status 1.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..jsonio import write_json
from .section_solver import ProtocolConvergenceError, solve_protocol

FORCE_DEFLECTION = "force_deflection.csv"


def solve_and_report(problem, law, out_dir, case: str):
    """Solve, write the files, return (newton.json's dict, exit status 0 or 1)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    result = {"case": case, "model": problem.info, "solver": "section law (Iwan elements, Masing rule)"}
    status = 0
    try:
        res = solve_protocol(problem.rod, law, problem.protocol, **problem.kwargs)
        result["status"] = "converged"
    except ProtocolConvergenceError as exc:
        res, status = exc.partial, 1
        result.update(status="not converged", message=str(exc), failed_step=exc.step, failed_phase=exc.phase,
                      failed_load=exc.load, failed_time_s=exc.time)
    result["wall_time_s"] = time.perf_counter() - t0
    files = ["newton.json"]
    if res is not None:
        result.update(_figures(res, problem.offset))
        if problem.protocol.active:
            res.write_csv(out / FORCE_DEFLECTION)
            files.append(FORCE_DEFLECTION)
        _plot(out / "newton.png", res, problem.offset, f"{case}: section law" + (" (NOT converged)" if status else ""))
        files.append("newton.png")
    result["frame"] = "DEM frame: node k of the undeformed core at x = k * dx_dem; clamp at x = dx_dem / 2"
    result["files"] = files
    write_json(out / "newton.json", result)
    return result, status


def _figures(res, offset) -> dict:
    x_end = res.positions[-1] + offset
    out = dict(res.figures())
    out.update(tip=x_end[-1].tolist(), tip_y=float(x_end[-1, 1]), tip_static=(res.static[-1] + offset).tolist(),
               iterations=res.iterations, load_step_cuts=res.cuts, n_samples=len(res.time_s),
               curvature_max_1_per_m=float(np.max(np.abs(res.curvature))) if res.curvature.size else None,
               moment_max_N_m=float(np.max(np.abs(res.moment))) if res.moment.size else None)
    return out


def _plot(path: Path, res, offset, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.5))
    shapes = [("under gravity", res.static)]
    if len(res.time_s) > 1:
        peak = int(np.argmax(res.deflection_m))
        shapes += [("at the largest deflection", res.positions[peak]), ("at the end", res.positions[-1])]
    for label, x in shapes:
        x = x + offset
        ax.plot(x[:, 0], x[:, 1], "o-", ms=2, label=label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=8)
    if len(res.time_s) > 1:
        bx.plot(1e3 * res.deflection_m, res.force_N, "-")
        bx.set_xlabel("tip deflection along the load [mm]")
        bx.set_ylabel("force [N]")
    else:
        bx.text(0.5, 0.5, "no loading protocol (load_max = 0)", ha="center", va="center", transform=bx.transAxes)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
