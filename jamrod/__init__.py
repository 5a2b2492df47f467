"""jamrod, the pipeline: case files -> decks -> LIGGGHTS runs -> sweeps, and the `jamrod` command.

- ``jamrod.case``: case files as tables of feature modules, read, checked and resolved (``cases``,
  ``features/``), where the atoms start (``atoms``), the critical time step (``stability``);
- ``jamrod.deck``: resolved cases rendered into LIGGGHTS decks (``scene`` hands the case's data to
  ``render``, which fills ``templates/``);
- ``jamrod.run``: the launcher (``engine``), one run into ``runs/<case>/`` (``runner``, ``--var`` checks in
  ``variables``, the end-of-run lines in ``report``), sweeps;
- ``jamrod.cli``: the command line, one module per subcommand.

Results are read and interpreted by the sibling package ``postproc``, which imports nothing from here;
both stand on ``jamcommon`` (names, errors, JSON, the run folder ``RunFolder``).
"""
