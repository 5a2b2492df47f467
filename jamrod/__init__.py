"""jamrod, the pipeline: case files -> decks -> LIGGGHTS runs -> sweeps, and the `jamrod` command.

- ``jamrod.case``: case files as tables of feature modules, read, checked and resolved (``cases``,
  ``features/``), where the atoms start (``atoms``), the critical time step (``stability``);
- ``jamrod.deck``: resolved cases rendered into LIGGGHTS decks (``scene`` hands the case's data to
  ``render``, which fills ``templates/``);
- ``jamrod.run``: the launcher (``engine``), one run into ``runs/<case>/`` (``runner``, ``--var`` checks in
  ``variables``, the end-of-run lines in ``report``), sweeps;
- ``jamrod.cli``: the command line, one module per subcommand;
- ``jamrod.api``: the Python API, also here as ``jamrod.run_case``, ``jamrod.sweep``, ``jamrod.open_run``,
  ``jamrod.open_sweep``, ``jamrod.Run``, ``jamrod.Sweep`` and ``jamrod.UserError`` (docs/api.md);
- ``jamrod.export``: ParaView files of a run folder (``jamrod export``).

Results are read and interpreted by the sibling package ``postproc``, which imports nothing from here;
both stand on ``jamcommon`` (names, errors, JSON, the run folder ``RunFolder``).
"""

_API = ("Run", "Sweep", "open_run", "open_sweep", "run_case", "sweep")


def __getattr__(name: str):
    # The API is imported on first use, so `import jamrod` (and `jamrod --help`) stays fast.
    if name in _API:
        from . import api

        return getattr(api, name)
    if name == "UserError":
        from jamcommon.errors import UserError

        return UserError
    if name == "__version__":
        from .cli import version

        return version()
    raise AttributeError(f"module 'jamrod' has no attribute {name!r}")
