"""From a resolved case to the files of its deck: the one place that hands the case's data to the renderer.

    from jamrod.deck import scene
    text = scene.render_case(case)             # in.deck's text
    scene.write_case(case, "decks/3d_jammed")  # in.deck, params.json and the data files the deck reads

The case gives its atoms (jamrod.case.atoms.place), params.json (``Case.params_json``) and, from the
feature modules that are on, the deck's blocks and outputs (``outputs``); jamrod.deck.render formats
them. ``render_all()`` re-renders every checked-in deck (``jamrod render --all``, ``make decks``); a test
fails when one drifts from its template and case file.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..case import atoms, cases, schema
from ..paths import DECKS_DIR
from . import render


def outputs(case) -> dict:
    """The deck's feature-given parts: the features that are on, the confinement blocks, the thermo keywords
    after the chain's (every feature's ``thermo``, then every ``thermo_late``) and the extra dump columns."""
    mods = case.active_modules()

    def gather(hook):
        return [k for m in mods if hasattr(m, hook) for k in getattr(m, hook)(case)]

    return {"features": list(case["features"]), "blocks": [m.BLOCK for m in mods if hasattr(m, "BLOCK")],
            "thermo": gather("thermo") + gather("thermo_late"), "dump": gather("dump_columns"), "units": UNITS}


# The unit of every key and derived value, as the feature modules declare them: the deck's comments use these.
UNITS = {**{k: key.unit for k, key in schema.KEYS.items()}, **{k: key.unit for k, key in schema.DERIVED.items()}}


def render_case(case, resume: dict | None = None) -> str:
    """The deck text of a resolved case (its data files are not packed: the text does not depend on them)."""
    return render.render_deck(case, atoms.place(case, files=False), outputs(case), resume=resume)


def params_json_text(case) -> str:
    return render.params_text(case.params_json())


def write_case(case, out_dir: Path | str) -> Path:
    """Write in.deck, params.json and the data files the deck reads (a bag's bag.data and bag.mesh, a random
    sleeve's sleeve.data) into out_dir; returns the deck's path."""
    return write(build(case), out_dir)


def checked_in_dir(name: str) -> Path:
    return DECKS_DIR / name


def render_all(decks_dir: Path | None = None) -> list[Path]:
    """Re-render every case file into decks/<case>/; returns the deck paths."""
    return [write_case(cases.load_case(name), (decks_dir or DECKS_DIR) / name) for name in cases.list_cases()]


@dataclass
class Deck:
    """A rendered deck and what is written beside it: its text, params.json's dict, the data files {name: text}."""

    text: str
    params: dict
    files: dict = field(default_factory=dict)


def build(case) -> Deck:
    """The case's deck, params.json and data files, nothing written yet."""
    placement = atoms.place(case)
    return Deck(render.render_deck(case, placement, outputs(case)), case.params_json(), placement.files)


def write(deck: Deck, out_dir: Path | str) -> Path:
    """Write a built deck into out_dir; returns the deck's path."""
    return render.write_folder(out_dir, deck.text, deck.params, deck.files)
