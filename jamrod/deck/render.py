"""Rendering case files into LIGGGHTS decks (templates/scene.j2 and its blocks).

``render_case(p)`` turns a resolved case dict (``jamrod.case.cases.load_case``) into
the deck text; ``write_case(p, out_dir)`` writes ``in.deck`` and ``params.json``
there. The checked-in decks live in ``decks/<case>/`` and are re-made by
``render_all()`` (``jamrod render --all``, ``make decks``); a test fails when one
drifts from its template and case file.

Jinja is used for structure only (which blocks a scene has, atom loops); every
number in a deck is a LIGGGHTS variable, and undefined template names are errors
(``jinja2.StrictUndefined``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from postproc import jsonio, names
from postproc.errors import UserError

from ..case import cases, packing
from ..paths import DECKS_DIR, TEMPLATES_DIR
SCENE_TEMPLATE = "scene.j2"


def fmt(x: float) -> str:
    """A number for the deck: 10 significant digits (positions to 1e-12 m), no float noise."""
    if isinstance(x, bool):
        raise TypeError("bool is not a number here")
    if isinstance(x, int):
        return str(x)
    s = "%.10g" % float(x)
    return "0" if s == "-0" else s


def _environment():
    import jinja2

    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES_DIR)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def box_extent(p: dict) -> dict:
    """Initial simulation box (m) enclosing the straight core, the sleeve and the ground.

    The boundaries are shrink-wrapped (``m``), so the box grows with the particles;
    this is only the starting box.
    """
    reach = (p["sleeve_outer_radius"] if p["sleeve"] else p["core_radius"]) + 0.01
    ylo = -reach
    if p["ground"]:
        ylo = min(ylo, p["ground_y"] - 0.01)
    zlo, zhi = (-reach, reach) if p["dim"] == 3 else (-0.5 * reach, 0.5 * reach)
    return {"xlo": -reach, "xhi": p["core_length"] + reach, "ylo": ylo, "yhi": reach,
            "zlo": zlo, "zhi": zhi}


def render_case(p: dict, resume: dict | None = None) -> str:
    """Deck text for a resolved case dict; UserError if the beads do not fit.

    ``resume`` ({"restart": file, "step": S, "log": log file}) renders the deck that continues a
    run from its restart file: ``read_restart`` instead of the box and the atoms, the same fixes,
    the log and the dump appended to, ``run steps upto``.
    """
    if p["vacuum_model"] == "bag" or p["sleeve_packing"] == "random":  # the atoms are in a data file (write_case)
        core, beads, min_gap = packing.core_positions(p["n_core"], p["core_length"]), np.zeros((0, 3)), 0.0
    else:
        try:
            core, beads = packing.pack_case(p)
            min_gap = packing.check_no_overlaps(core, p["core_radius"], beads, p["bead_radius"]) if len(beads) else 0.0
        except packing.PackingError as exc:
            raise UserError(f"{p['source']}: keys beads_per_node/bead_radius/sleeve_*: {exc}") from None
    env = _environment()
    template = env.get_template(SCENE_TEMPLATE)
    text = template.render(
        p=p, n=names.as_dict(), core=core.tolist(), beads=beads.tolist(), f=fmt, box=box_extent(p),
        skin=0.5 * p["bead_radius"] if p["sleeve"] else 0.5 * p["core_radius"], min_gap=min_gap,
        resume=resume,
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


COMMENT_COLUMN = 56


def _align_comment(line: str) -> str:
    """Pad `variable ... # unit` lines so their comments start in one column."""
    if not line.startswith("variable ") or "  #" not in line:
        return line
    code, comment = line.split("  #", 1)
    return f"{code.rstrip():<{COMMENT_COLUMN - 1}} #{comment.rstrip()}"


def params_json_text(p: dict) -> str:
    return jsonio.dumps(cases.resolved_params_json(p))


def write_case(p: dict, out_dir: Path | str) -> Path:
    """Write in.deck and params.json (and a bag scene's bag.data and bag.mesh, a random sleeve's sleeve.data) for
    case dict `p` into out_dir; returns the deck path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    deck = out / "in.deck"
    deck.write_text(render_case(p))
    (out / "params.json").write_text(params_json_text(p))
    if p["vacuum_model"] == "bag":
        from ..case import bag  # late: packing a bag needs scipy
        bag.write_files(p, out)
    elif p["sleeve_packing"] == "random":
        from ..case import bag
        bag.write_random_sleeve(p, out)
    return deck


def checked_in_dir(name: str) -> Path:
    return DECKS_DIR / name


def render_all(decks_dir: Path | None = None) -> list[Path]:
    """Re-render every case file in decks/ into decks/<case>/; returns the deck paths."""
    written = []
    for name in cases.list_cases():
        p = cases.load_case(name)
        written.append(write_case(p, (decks_dir or DECKS_DIR) / name))
    return written
