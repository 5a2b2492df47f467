"""Names shared by the decks (templates/), the plugin's outputs and the Python that reads them.

The templates render these constants into every deck and the analysis reads the same
constants back, so a fix ID or an atom type is written down once. Atom types are
LIGGGHTS types (1-based); fix IDs are what the deck's ``fix ID ...`` lines use, and
therefore the names of their outputs: ``f_core`` (chain energies), ``f_vac`` (scaled
contacts), ``f_mem`` (membrane).
"""

CORE_TYPE = 1     # core nodes (fix chain/kelvinvoigt's chain)
BEAD_TYPE = 2     # sleeve beads
GROUND_TYPE = 3   # material of the ground plane (fix wall/gran), no atoms of its own
MEMBRANE_TYPE = 4  # nodes of the sealed bag's skin (fix membrane/bag); bag scenes only
CAP_TYPE = 5       # nodes of the bag's two rigid end caps (3-D-printed plastic, their own material); bag scenes only

CORE_GROUP = "core"
BEAD_GROUP = "beads"
MEMBRANE_GROUP = "membrane"  # every bag node (skin and caps: types MEMBRANE_TYPE and CAP_TYPE)
SKIN_GROUP = "skin"          # the bag nodes the deck integrates (the caps' nodes follow the clamp and the tip)

CHAIN_FIX = "core"        # fix chain/kelvinvoigt: scalar elastic energy, [1] stretch, [2] bend
CONTACT_FIX = "vac"       # fix vacuum/contact: scalar contact energy, [1..3] diagnostics, per-atom level
MEMBRANE_FIX = "mem"      # fix vacuum/membrane
BAG_FIX = "bag"           # fix membrane/bag: scalar skin elastic energy, [1] beads and core on the tip cap, [2] pressure
                          #   on the cap, [3] pressure work, [4] skin triangles, [5] hoop / [6] axial stress, [7] max strain
CORE_CONTACT_FIX = "cc"   # fix core/contact: scalar elastic energy, [1] beads on the core, [2] max delta/r,
                          #   [3] dissipated energy, [4] sum of normal forces
GUARD_FIX = "guard"       # fix guard/blowup
LOCAL_DAMPING_FIX = "local_damping"  # fix damping/local
LOAD_FIX = "load"         # fix load/cycle: [1] tip deflection along the load, [2] load force, [3] the load's work
RESTART_FIX = "resume"    # fix restart/verlet: carries forces, torques and spins through a restart file
SETTLE_FIX = "settle"     # fix settle/stop: [1] settled 0/1, [2] time of settling, [3] kinetic energy, [4] force
                          #   ratio, [5] tip speed

# The files a bag deck reads (written beside it by `jamrod render`, jamrod/case/bag.py)
BAG_DATA_FILE = "bag.data"   # LIGGGHTS data file: core nodes, beads, bag nodes
BAG_MESH_FILE = "bag.mesh"   # the bag's triangles and node roles (fix membrane/bag's mesh file)
SLEEVE_DATA_FILE = "sleeve.data"  # core nodes and a random multi-layer packing of a scene without a bag
CONTACT_COMPUTE = "contacts"      # compute pair/gran/local of a bag deck, and its dump local
CONTACT_DUMP_FILE = "dump.contacts"  # its columns, in the order LIGGGHTS writes the keywords pos id force_normal delta
CONTACT_COLUMNS = ("x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic",  # contactPoint (force: on atom id1)
                   "fx", "fy", "fz", "delta", "cx", "cy", "cz")

# First word of the message a fix prints when it stops a run for a reason the runner reports
# as a status (``jamrod-status: unstable ...``, ``jamrod-status: refused ...``).
STATUS_PREFIX = "jamrod-status:"


def fix_output(fix_id: str, index: int | None = None) -> str:
    """The thermo/variable keyword of a fix's output: ``f_core``, ``f_core[2]``."""
    return f"f_{fix_id}" if index is None else f"f_{fix_id}[{index}]"


def as_dict() -> dict:
    """Every name above, for the templates (``n.CORE_TYPE``)."""
    return {k: v for k, v in globals().items() if k.isupper()}
