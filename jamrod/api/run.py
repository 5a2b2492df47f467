"""The Python API: a run folder as an object, and the calls that make one.

    run = jamrod.run_case("3d_jammed", overrides={"vacuum_level": 0.5}, variables={"steps": 2000})
    run.status, run.summary["tip_y_mean_last"], run.tip.plot(x="time", y="y")
    sweep = jamrod.sweep("3d_vacuum_sweep", jobs=2)
    sweep.table                                      # sweep.csv as a DataFrame
    run = jamrod.open_run("runs/3d_jammed")          # a folder written earlier, by the CLI or by Python

A Run reads its folder's files only when asked (each once), through jamrod.api.files; a table that
the analysis writes (tip.csv...) is made first by the analysis when the folder lacks it. Problems a
user can fix are ``UserError`` (jamrod.UserError) with a message naming the file or the key.
"""
from __future__ import annotations

from functools import cached_property
from pathlib import Path

from . import files


class Run:
    """One run folder: its status, resolved parameters, summary, tables and figures."""

    def __init__(self, folder, info: dict | None = None):
        self.folder = files.folder(folder)
        self._info = info

    def __repr__(self) -> str:
        return f"Run({str(self.folder)!r}, case={self.case!r}, status={self.status!r})"

    @property
    def info(self) -> dict:
        """run.json: case, status, message, np, overrides, variables, wall_s... ({} when absent)."""
        if self._info is None:
            self._info = files.read_json(self.folder, files.RUN, optional=True) or {}
        return self._info

    @property
    def case(self) -> str | None:
        return self.info.get("case") or self.params.get("case")

    @property
    def status(self) -> str:
        """ok, interrupted, refused, unstable or failed (docs/runs.md); 'unknown' without run.json."""
        return self.info.get("status") or self.summary.get("status") or "unknown"

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def message(self) -> str:
        return self.info.get("message") or ""

    @cached_property
    def params(self) -> dict:
        """The resolved case (params.json's parameters over its deck values): every case key, SI units."""
        return files.case_params(self.folder)

    @cached_property
    def summary(self) -> dict:
        """summary.json (docs/postproc.md): the run's figures and notes; analysed first if missing."""
        data = files.read_json(self.folder, files.SUMMARY, optional=True)
        if data is None:
            from postproc.analysis import analyze_run

            data = analyze_run(self.folder)
        return data

    def _table(self, name: str, optional: bool = False):
        """A table the analysis writes; the analysis is run first when it has not been (no summary.json
        listing its files) and the folder has a dump to analyse."""
        from postproc.analysis import analyze_run, find_dump

        if files.optional_file(self.folder, name) is None and find_dump(self.folder) is not None:
            done = files.read_json(self.folder, files.SUMMARY, optional=True) or {}
            if "files" not in done:
                self.__dict__["summary"] = analyze_run(self.folder)
        return files.read_csv(self.folder, name, optional=optional)

    @cached_property
    def tip(self):
        """tip.csv as a DataFrame: time (s), x, y, z (m), step; one row per dump frame."""
        return self._table(files.TIP)

    @cached_property
    def force_deflection(self):
        """force_deflection.csv as a DataFrame (time_s, deflection_m, force_N, phase), or None for a
        run without a loading protocol (case key load_protocol)."""
        return self._table(files.FORCE_DEFLECTION, optional=True)

    @property
    def figures(self) -> list[Path]:
        """The figures in the folder (*.png); ``plot()`` draws them."""
        return files.figures(self.folder)

    def plot(self) -> list[Path]:
        """Draw the run's figures (postproc.plots, as `jamrod plot`); returns their paths."""
        from postproc import plots

        plots.plot_run(self.folder)
        return self.figures

    def analyze(self) -> dict:
        """Redo the analysis (summary.json and the tables, as `jamrod analyze`); returns the summary."""
        from postproc.analysis import analyze_run

        for name in ("summary", "tip", "force_deflection"):
            self.__dict__.pop(name, None)
        self.__dict__["summary"] = analyze_run(self.folder)
        return self.summary

    def export(self, every: int = 1, out_dir=None) -> dict:
        """ParaView files of the run (as `jamrod export`); returns {"out_dir", "steps", "pvd", "files", "notes"}."""
        from ..export import export_run

        return export_run(self.folder, every=every, out_dir=out_dir)


class Sweep:
    """One sweep folder: its table (sweep.csv), its record (sweep.json) and its points' runs."""

    def __init__(self, folder):
        self.folder = Path(folder)
        if files.optional_file(self.folder, files.SWEEP_RECORD) is None:
            from jamcommon.errors import UserError

            raise UserError(f"{self.folder}: not a sweep folder (no sweep.json; `jamrod sweep` writes it)")

    def __repr__(self) -> str:
        return f"Sweep({str(self.folder)!r}, {len(self.record.get('points', []))} runs)"

    @cached_property
    def record(self) -> dict:
        """sweep.json: the sweep (key, base, values, keff), its --set and --var values, its points."""
        return files.read_json(self.folder, files.SWEEP_RECORD)

    @property
    def table(self):
        """sweep.csv as a DataFrame: v, tip_y_mean_last, k_eff, bond_energy_total, status (docs/runs.md)."""
        return files.read_csv(self.folder, files.SWEEP_TABLE)

    @property
    def runs(self) -> dict[str, Run]:
        """{point name: Run} of the points that have a run folder."""
        out = {}
        for point in self.record.get("points", []):
            path = self.folder / point["name"]
            if files.is_run_folder(path):
                out[point["name"]] = Run(path)
        return out


def run_case(case, overrides: dict | None = None, np: int = 1, *, variables: dict | None = None,
             run_dir=None, force: bool = False, resume: bool = False, analyze: bool = True, plot: bool = False,
             quiet: bool = True, timeout: float | None = None) -> Run:
    """Render, check, run and analyse a case (as `jamrod run`); returns its Run, whatever its status.

    case: a name in cases/ or a path to a case file. overrides: case keys (as --set); variables:
    LIGGGHTS -var values (as --var, e.g. {"steps": 2000}); run_dir: default runs/<case>[__overrides].
    UserError for a case that cannot be loaded (the message names the key); a run that fails says so
    in its status and message.
    """
    from ..run import runner

    if not isinstance(np, int) or np < 1:
        from jamcommon.errors import UserError

        raise UserError(f"np = {np!r}: need a whole number of MPI ranks >= 1")
    info = runner.run_case(case, dict(overrides or {}), np=np, force=force, run_dir=run_dir, analyze=analyze,
                           plot=plot, quiet=quiet, variables=variables, timeout=timeout, resume=resume)
    return Run(info["run_dir"], info)


def sweep(name, jobs: int = 1, overrides: dict | None = None, *, variables: dict | None = None, out_dir=None,
          force: bool = False, resume: bool = False, analyze: bool = True, plot: bool = True,
          quiet: bool = True) -> Sweep:
    """Run a sweep file (or a case's vacuum sweep) on `jobs` processes, as `jamrod sweep`; returns its Sweep."""
    from ..run import sweeps

    csv_path = sweeps.run_sweep(name, jobs=jobs, overrides=overrides, force=force, out_root=out_dir,
                                variables=variables, analyze=analyze, plot=plot, quiet=quiet, resume=resume)
    return Sweep(Path(csv_path).parent)


def open_run(folder) -> Run:
    """A run folder written earlier (by `jamrod run`, a sweep or run_case)."""
    return Run(folder)


def open_sweep(folder) -> Sweep:
    """A sweep folder written earlier (by `jamrod sweep` or sweep())."""
    return Sweep(folder)
