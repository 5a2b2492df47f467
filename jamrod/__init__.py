"""jamrod, the pipeline: case files -> decks -> LIGGGHTS runs -> sweeps, and the `jamrod` command.

- ``jamrod.case``: case files read, checked and resolved (``cases``), bead packings (``packing``),
  the critical time step (``stability``);
- ``jamrod.deck``: resolved cases rendered into LIGGGHTS decks through ``templates/``;
- ``jamrod.run``: the launcher (``engine``), one run into ``runs/<case>/`` (``runner``), sweeps;
- ``jamrod.cli``: the command line, one module per subcommand.

Results are read and interpreted by the sibling package ``postproc``, which imports nothing from here.
"""
