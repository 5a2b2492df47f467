/* fix core/contact: beads touch the core's smooth surface, not its node spheres.

   fix ID BEADS core/contact core CORE_GROUP radius R_C [law hooke/stiffness|hertz]
       [tangential history|no_history]

   The core's surface is the union of capsules of radius R_C (m) around the
   current core polyline: the chain of CORE_GROUP's atoms in ascending atom-ID
   order (as fix chain/kelvinvoigt joins them). A bead of radius r at distance
   d from its nearest point q of the polyline overlaps the surface by
   delta = R_C + r - d. Normal force, damping and friction follow the granular
   law named by `law` (default hooke/stiffness) with the materials of the pair
   (bead type, core node type) read from the same `fix property/global`
   entries the pair style reads; `tangential history` (default) is a
   tangential spring capped by Coulomb friction on the full normal force, its
   displacement kept per bead (one contact per bead with the core), carried
   with the atom between ranks and turned with the contact normal;
   `no_history` is a viscous tangential force capped the same way. Torque on
   the bead -(r - delta/2) n x F_t; on the core the reaction -F split on the
   segment's nodes by the lever rule plus the couple -(R_C - delta/2) n x F_t
   as node torques (with `sections yes` of fix chain/kelvinvoigt they bend the
   rod). Force and torque of bead + core balance exactly. Geometry, laws and
   the parallel design: docs/core_contact.md.

   The pair style must not see bead-core pairs (the node spheres take no part):
   `neigh_modify exclude type CORE_TYPE BEAD_TYPE` or `neigh_modify exclude
   group CORE_GROUP BEADS` (checked at setup). Define this fix before fix
   chain/kelvinvoigt (its sections read the node torques this fix adds).

   Global scalar: elastic energy of the contacts (normal + tangential spring,
   J). Vector: [1] beads in contact with the core, [2] largest delta / r,
   [3] energy dissipated so far (J, damping and sliding), [4] sum of the
   normal forces (N). Restart files carry the springs (a fix property/atom "ID_springs") and
   the dissipated energy. Needs 3-D, newton off, atom IDs, a non-periodic box, a core of at
   least 2 atoms in a group of its own.
*/
#ifdef FIX_CLASS

FixStyle(core/contact,FixCoreContact)

#else

#ifndef LMP_FIX_CORE_CONTACT_H
#define LMP_FIX_CORE_CONTACT_H

#include <string>
#include <vector>

#include "chain_gather.h"
#include "contact_materials.h"
#include "fix.h"
#include "per_atom_state.h"
#include "segment_grid.h"

namespace jamrod {
class NearestSegmentSource;
}

namespace LAMMPS_NS {

class FixCoreContact : public Fix {
 public:
  FixCoreContact(class LAMMPS *, int, char **);
  int setmask();
  void post_create();
  void pre_delete(bool);
  void init();
  void setup(int);
  void post_force(int);
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

  // The step's core state and a bead's contact with the capsule surface (fix_core_contact.cpp).
  struct StepData;
  struct Capsule;

 protected:
  std::string core_name;
  int core_group, core_bit;
  double radius_c;
  jamrod::ContactLawKind law;
  bool history;

  // per bead: spring displacement (3), normal it lies in (3), in contact (1)
  jamrod::PerAtomState springs;
  bool setting_up;  // inside setup(): forces only, springs not advanced

  jamrod::CoreChain core;                          // core atom IDs, ascending; x, v, spin of the step
  std::vector<int> core_type;                      // per node: atom type (set at init)
  std::vector<double> core_inv_mass;               // per node: 1 / mass (kg^-1, set at init)
  std::vector<double> react, react_total;          // per node: force (3) and torque (3) reactions
  jamrod::SegmentGrid grid;
  bool grid_built;                                 // grid binned (with a margin) since the last setup
  bool grid_current;                               // grid refreshed to this step's core positions
  jamrod::NearestSegmentSource *membrane;          // an earlier fix on the same core publishing its nearest segments
  double bead_rmax, bead_mmin;                     // largest bead radius (m), lightest bead (kg)
  std::vector<int> bead_type_present, core_type_present;  // per type: a bead / a core node has it
  jamrod::PairMaterials materials;                 // per (bead type, core type)

  double dissipated;                  // accumulated on this rank (J)
  double accum_local[4], accum_total[4];  // energy, contacts, max delta / r, normal force sum
  double diss_total;
  int accum_summed;

  void parse(int narg, char **arg);
  void read_static();
  void check_groups_apart(int both, int missing);
  void check_fix_order();
  void check_time_step();
  void check_pair_exclusion();
  void find_membrane();
  void update_grid();
  bool find_contact(int i, const StepData &sd, Capsule &c);
  template <bool HOOKE, bool HISTORY, bool GROW>
#if defined(__GNUC__) && !defined(__clang__)
  __attribute__((optimize("no-tree-slp-vectorize")))  // why: at its definition
#endif
  void touch_beads();
};

}  // namespace LAMMPS_NS

#endif
#endif
