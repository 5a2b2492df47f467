"""Rendering a LIGGGHTS deck from data: templates/scene.j2 and its blocks, filled with a resolved case.

``render_deck(case, placement, outputs, resume=None)`` is the deck text; ``write_folder(folder, text,
params, files)`` writes ``in.deck``, ``params.json`` and the data files a deck reads. Everything comes
in as data: the resolved case (a read-only mapping), the atoms' placement (jamrod.case.atoms), the
outputs and blocks the scene's features give (jamrod.deck.scene gathers them) and params.json's dict;
nothing here asks the case package anything.

Jinja is used for structure only (which blocks a scene has, atom loops); every number in a deck is a
LIGGGHTS variable, and undefined template names are errors (``jinja2.StrictUndefined``).
"""
from __future__ import annotations

import functools
from pathlib import Path

from jamcommon import jsonio, names
from jamcommon.run_folder import RunFolder

from ..paths import TEMPLATES_DIR

SCENE_TEMPLATE = "scene.j2"
COMMENT_COLUMN = 56


def fmt(x: float) -> str:
    """A number for the deck: 10 significant digits (positions to 1e-12 m), no float noise."""
    if isinstance(x, bool):
        raise TypeError("bool is not a number here")
    if isinstance(x, int):
        return str(x)
    s = "%.10g" % float(x)
    return "0" if s == "-0" else s


@functools.lru_cache(maxsize=1)
def _environment():
    """One Jinja environment: it compiles each template once (and again when its file changes)."""
    import jinja2

    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES_DIR)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def box_extent(p) -> dict:
    """Initial simulation box (m) enclosing the straight core, the sleeve and the ground.

    The boundaries are shrink-wrapped (``m``), so the box grows with the particles;
    this is only the starting box.
    """
    reach = (p["sleeve_outer_radius"] if p["sleeve"] else p["core_radius"]) + 0.01
    ylo = -reach
    if p["ground"]:
        ylo = min(ylo, p["ground_y"] - 0.01)
    zlo, zhi = (-reach, reach) if p["dim"] == 3 else (-0.5 * reach, 0.5 * reach)
    return {"xlo": -reach, "xhi": p["core_length"] + reach, "ylo": ylo, "yhi": reach, "zlo": zlo, "zhi": zhi}


def render_deck(p, placement, outputs: dict, resume: dict | None = None) -> str:
    """Deck text of a resolved case ``p`` with its atoms ``placement`` (core, beads, min_gap).

    ``outputs``: {"features": the feature modules that are on, "blocks": the confinement models' deck
    blocks, "thermo": thermo keywords after the chain's, "dump": extra per-atom dump columns, "units":
    {name: unit} of every key and derived value (the deck's comments take their units from it)}.
    ``resume`` ({"restart": file, "step": S, "log": log file}) renders the deck that continues a run from
    its restart file: ``read_restart`` instead of the box and the atoms, the same fixes, the log and the
    dump appended to, ``run steps upto``.
    """
    template = _environment().get_template(SCENE_TEMPLATE)
    text = template.render(
        p=p, n=names.as_dict(), core=placement.core.tolist(), beads=placement.beads.tolist(), f=fmt,
        box=box_extent(p), skin=0.5 * p["bead_radius"] if p["sleeve"] else 0.5 * p["core_radius"],
        min_gap=placement.min_gap, resume=resume, features=set(outputs["features"]), blocks=outputs["blocks"],
        thermo=outputs["thermo"], dump_columns=outputs["dump"], u=outputs["units"],
    )
    # Blank-line hygiene: at most one empty line in a row.
    out, blank = [], False
    for line in text.splitlines():
        if not line.strip():
            if blank:
                continue
            blank = True
        else:
            blank = False
        out.append(_align_comment(line.rstrip()))
    return "\n".join(out).strip("\n") + "\n"


def _align_comment(line: str) -> str:
    """Pad `variable ... # unit` lines so their comments start in one column."""
    if not line.startswith("variable ") or "  #" not in line:
        return line
    code, comment = line.split("  #", 1)
    return f"{code.rstrip():<{COMMENT_COLUMN - 1}} #{comment.rstrip()}"


def params_text(params: dict) -> str:
    """params.json's text."""
    return jsonio.dumps(params)


def write_folder(folder: Path | str, deck: str, params: dict, files: dict) -> Path:
    """Write in.deck, params.json and the data files ({name: text}) into ``folder``; returns the deck's path."""
    run = RunFolder(folder)
    run.dir.mkdir(parents=True, exist_ok=True)
    run.path(RunFolder.DECK).write_text(deck)
    run.path(RunFolder.PARAMS).write_text(params_text(params))
    for name, text in files.items():
        run.path(name).write_text(text)
    return run.path(RunFolder.DECK)
