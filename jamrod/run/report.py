"""The lines `jamrod run` prints when a run ends: its status, the scene's headline figures, its notes, its files.

The figures are summary.json's own (the analysis'), so what the line says is what the file holds: a
loading protocol's initial stiffness k0, peak force, yield force and residual deflection, a bag's cap
force and solid fraction, else the tip's mean y over the run's last part and its final y; then the
analysis' notes (``not quasi-static: ...``) and the files the run folder does hold.
"""
from __future__ import annotations

from jamcommon.run_folder import RunFolder

# (summary key, label, unit, scale): the headline figures, in the order printed; scale turns SI into the unit.
PROTOCOL = (("initial_stiffness_N_per_m", "k0", "N/m", 1.0), ("peak_force_N", "peak force", "N", 1.0),
            ("yield_force_N", "yield force", "N", 1.0), ("residual_deflection_m", "residual", "mm", 1e3))
BAG = (("axial_force_cap_N", "cap force", "N", 1.0), ("solid_fraction", "solid fraction", "", 1.0))
TIP = (("tip_y_mean_last", "tip y (mean of the last part)", "m", 1.0),)


def _value(summary: dict, key: str):
    v = summary.get(key)
    if isinstance(v, list):  # per-cycle values: the first cycle's
        v = v[0] if v else None
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def headline(summary: dict) -> list[str]:
    """'label = value unit' of the scene's headline figures in ``summary`` (module docstring)."""
    rows = []
    if summary.get("initial_stiffness_N_per_m") is not None or summary.get("peak_force_N") is not None:
        rows += PROTOCOL
    if summary.get("axial_force_cap_N") is not None:
        rows += BAG
    if not rows:
        rows = list(TIP)
    out = []
    for key, name, unit, scale in rows:
        v = _value(summary, key)
        if v is not None:
            out.append(f"{name} = {v * scale:.5g}" + (f" {unit}" if unit else ""))
    tip = summary.get("tip_final")
    if rows == list(TIP) and isinstance(tip, list) and len(tip) > 1 and tip[1] is not None:
        out.append(f"final tip y = {tip[1]:.5g} m")
    return out


def end_lines(info: dict, summary: dict, run_dir, figures_note: str = "") -> list[str]:
    """The lines printed after a run: status and headline, notes, files (those that exist), figures."""
    line = f"{info['case']}: {info['status']}"
    if info["status"] == "ok":
        line += f" in {info['wall_s']:.1f} s"
        figures = headline(summary)
        if figures:
            line += "; " + ", ".join(figures)
    else:
        line += f": {info['message']}"
    lines = [line]
    lines += [f"  note: {note}" for note in summary.get("notes") or []]
    if info.get("analysis"):
        lines.append(f"  analysis {info['analysis']}")
    folder = RunFolder(run_dir)
    present = folder.existing([n for n in RunFolder.KNOWN if n not in RunFolder.FIGURES])
    lines.append(f"  files: {folder.dir}/ ({', '.join(present)})")
    if figures_note:
        lines.append(f"  {figures_note}")
    return lines
