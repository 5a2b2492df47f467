"""A run folder (``runs/<case>/``) and the names of its files: the one place they are written down.

The pipeline writes a run folder, the analysis reads and completes it, the Python API and the
commands read it back::

    from jamcommon.run_folder import RunFolder
    run = RunFolder("runs/3d_half_jammed")
    run.params()            # params.json as a dict (UserError naming the file if unreadable)
    run.summary()           # summary.json ({} when absent)
    run.dump                # the dump's path: dump.atoms or dump.atoms.gz (None when neither exists)
    run.path(RunFolder.TIP) # runs/3d_half_jammed/tip.csv
    run.existing()          # the known files the folder holds, in the order below

Who writes what: ``jamrod render`` / ``jamrod run`` the deck, ``params.json`` and the data files a
deck reads; LIGGGHTS the log, its screen output, the dumps and ``restart.<step>``; the runner
``run.json``; ``postproc.analysis`` ``summary.json`` and the CSV tables; ``postproc.plots`` the
figures; ``jamrod newton`` ``newton.json`` and ``newton.png``.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

from .errors import UserError
from .names import BAG_DATA_FILE, BAG_MESH_FILE, CONTACT_DUMP_FILE, SLEEVE_DATA_FILE

RESTART_RE = re.compile(r"^restart\.(\d+)$")


class RunFolder:
    """A run folder: its path and its files by role (every name a class constant)."""

    DECK = "in.deck"                     # the rendered deck
    RESUME_DECK = "in.resume"            # the deck that continues a run from its restart file
    PARAMS = "params.json"               # the resolved case (jamrod.case), read by the analysis
    BAG_DATA = BAG_DATA_FILE             # data files a deck reads (bag scenes, random sleeves)
    BAG_MESH = BAG_MESH_FILE
    SLEEVE_DATA = SLEEVE_DATA_FILE
    LOG = "log.liggghts"                 # LIGGGHTS' log: the thermo table
    STDOUT = "liggghts.stdout"           # LIGGGHTS' screen output
    DUMP = "dump.atoms"                  # every dump_every steps (dump.atoms.gz read too)
    DUMP_GZ = "dump.atoms.gz"
    CONTACTS = CONTACT_DUMP_FILE         # a bag deck's pair contacts (dump local)
    RUN = "run.json"                     # the runner's record: status, message, steps, wall time
    SUMMARY = "summary.json"             # the analysis' figures (or run.json's status alone)
    TIP = "tip.csv"                      # the analysis' tables, one row per dump frame
    ENERGY = "energy.csv"
    CURVATURE = "curvature.csv"
    CENTRELINE = "centreline.csv"
    FORCE_DEFLECTION = "force_deflection.csv"   # a loading protocol's curve
    NEWTON = "newton.json"               # jamrod newton's solution
    NEWTON_FIGURE = "newton.png"
    SWEEP_TABLE = "sweep.csv"            # a sweep folder's table, record and figure
    SWEEP_RECORD = "sweep.json"
    SWEEP_FIGURE = "sweep.png"

    DUMPS = (DUMP, DUMP_GZ)
    TABLES = (TIP, ENERGY, CURVATURE, CENTRELINE)
    FIGURES = ("final_3d.png", "centreline.png", "tip_y.png", "curvature.png", "energy.png",
               "force_deflection.png")
    # The files of a run, in the order a listing gives them.
    KNOWN = (DECK, RESUME_DECK, PARAMS, BAG_DATA, BAG_MESH, SLEEVE_DATA, LOG, DUMP, DUMP_GZ, CONTACTS, RUN,
             SUMMARY, *TABLES, FORCE_DEFLECTION, *FIGURES, NEWTON, NEWTON_FIGURE)

    def __init__(self, path: Path | str):
        self.dir = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.dir)!r})"

    def __fspath__(self) -> str:
        return str(self.dir)

    def path(self, name: str) -> Path:
        """The path of file ``name`` in the folder (whether or not it exists)."""
        return self.dir / name

    @property
    def dump(self) -> Path | None:
        """dump.atoms, else dump.atoms.gz, else None."""
        return next((self.dir / n for n in self.DUMPS if (self.dir / n).is_file()), None)

    def has(self, name: str) -> bool:
        return (self.dir / name).is_file()

    def existing(self, names=None) -> list[str]:
        """The files of ``names`` (default: KNOWN, in its order) that exist in the folder."""
        return [n for n in (self.KNOWN if names is None else names) if (self.dir / n).is_file()]

    def is_run_folder(self) -> bool:
        """A folder jamrod wrote: it has params.json and a deck."""
        return self.has(self.PARAMS) and self.has(self.DECK)

    def check(self, what: str = "run folder") -> "RunFolder":
        """self; UserError when the folder is missing, not a folder, or holds none of params.json, run.json,
        summary.json (not a run folder) nor a sweep's table or record (not a sweep folder either)."""
        if not self.dir.exists():
            raise UserError(f"{self.dir}: no such {what}")
        if not self.dir.is_dir():
            raise UserError(f"{self.dir}: not a folder")
        if not any(self.has(n) for n in (self.PARAMS, self.RUN, self.SUMMARY, self.SWEEP_TABLE, self.SWEEP_RECORD)):
            raise UserError(f"{self.dir}: not a run folder: it has none of {self.PARAMS}, {self.RUN}, "
                            f"{self.SUMMARY} (`jamrod run` writes them)")
        return self

    def read_json(self, name: str, required: bool = False) -> dict:
        """File ``name`` as a JSON object: {} when absent (UserError if required), UserError when unreadable."""
        path = self.dir / name
        if not path.is_file():
            if required:
                raise UserError(f"{path}: no such file")
            return {}
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise UserError(f"{path}: not valid JSON ({exc})") from None
        if not isinstance(data, dict):
            raise UserError(f"{path}: expected a JSON object")
        return data

    def params(self) -> dict:
        """params.json (required)."""
        return self.read_json(self.PARAMS, required=True)

    def run_record(self) -> dict:
        """run.json, {} when absent."""
        return self.read_json(self.RUN)

    def summary(self) -> dict:
        """summary.json, {} when absent."""
        return self.read_json(self.SUMMARY)

    def restart_files(self) -> dict[int, Path]:
        """{step: path} of the folder's restart.<step> files, by step."""
        out = {}
        for path in self.dir.glob("restart.*"):
            m = RESTART_RE.match(path.name)
            if m and path.is_file():
                out[int(m.group(1))] = path
        return dict(sorted(out.items()))
