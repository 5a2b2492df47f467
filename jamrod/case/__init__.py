"""Cases: TOML tables per concern, checked and resolved into the values a scene is built from.

- ``features/``: one module per concern (core, sleeve, contact, materials, ground, tip, load, vacuum and
  its confinement models vacuum_contact, membrane and bag, run, guard, settle): its tables' keys with
  units, its checks, its derived values and the hooks the pipeline gathers (modes, work bounds, outputs);
- ``keys`` (a key and the check of a value), ``schema`` (every key by flat and table name), ``files``
  (case files, the base chain), ``load`` (``load_case``), ``case`` (the resolved ``Case``), ``fidelity``;
- ``atoms`` (where the atoms start: the one place that acts on the bead layout), ``packing``,
  ``bag_packing``, ``bag_mesh``, ``bag`` and ``data_file`` (the geometry and the data files);
- ``stability`` (the critical time step); ``cases`` gathers the entry points.
"""
