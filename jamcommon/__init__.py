"""The floor both packages stand on: names, errors, JSON and the run folder.

``jamrod`` (the pipeline) and ``postproc`` (the analysis) both import from here and from nothing
of each other's (postproc imports nothing from jamrod):

- ``jamcommon.errors``: ``UserError``, bad input the user can fix, reported as one line;
- ``jamcommon.names``: atom types, groups, fix IDs and the files a deck reads, as the templates
  render them and the analysis reads them back;
- ``jamcommon.jsonio``: the one strict JSON writer of run folders;
- ``jamcommon.run_folder``: ``RunFolder``, a run folder and the names of its files.
"""
