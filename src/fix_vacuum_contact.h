/* fix vacuum/contact: contact stiffness scaled by a vacuum level.

   fix ID group vacuum/contact kbase K gain G level V [region REG level V]...
       [mix max|mean|min] [tag static|dynamic] [safety S] [check yes|no]

   k(v) = kbase (1 + gain v) (N/m) for every contact involving an atom of the
   group, on top of `pair_style gran model hooke/stiffness tangential
   no_history absolute_damping on` (whose kn must equal kbase). V is a number
   in [0,1] or v_name (an equal-style variable, evaluated every step).
   Global scalar: elastic energy of the scaled contacts (J); vector: [1]
   number of scaled contacts, [2] mean level of the group, [3] largest overlap
   over the smaller radius. Per-atom vector: the atom's level. Restart files carry the static
   tags (each atom's zone: a fix property/atom "ID_zone").
*/
#ifdef FIX_CLASS

FixStyle(vacuum/contact,FixVacuumContact)

#else

#ifndef LMP_FIX_VACUUM_CONTACT_H
#define LMP_FIX_VACUUM_CONTACT_H

#include <string>
#include <vector>

#include "fix.h"
#include "per_atom_state.h"
#include "vacuum_zones.h"

namespace LAMMPS_NS {

class FixVacuumContact : public Fix {
 public:
  FixVacuumContact(class LAMMPS *, int, char **);
  ~FixVacuumContact();
  int setmask();
  void post_create();
  void pre_delete(bool);
  void init();
  void init_list(int, class NeighList *);
  void setup(int);
  void post_force(int);
  double compute_scalar();
  double compute_vector(int);

  // restart files carry the static tags: each atom's zone (its fix property/atom), and that they were assigned
  void write_restart(FILE *);
  void restart(char *);

 protected:
  enum Mix { MIX_MAX, MIX_MEAN, MIX_MIN };

  double kbase, gain, safety;
  bool refuse;  // check yes (default): refuse dt > safety x dt_crit; no: only log dt_crit
  Mix mix;
  jamrod::VacuumZones zones;  // levels: default, per region, constants or variables
  bool zones_assigned;
  bool levels_vary;  // a variable level or dynamic tagging: re-evaluate every step
  int levels_stale;
  struct PairRef {
    int i, j;
  };
  std::vector<PairRef> pairs;  // neighbour pairs touching the group (rebuilt on re-neighbouring)
  int pairs_stale;
  void refresh_pairs();

  jamrod::PerAtomState zone;   // per atom: zone index (in restart files)
  jamrod::PerAtomState level;  // per atom: level (0 for atoms outside the group), sent to the ghosts

  class NeighList *list;
  double **kn, **gamman, **gammat, **mu;  // pair properties, per type pair
  int ntypes_props;
  std::vector<int> type_present, group_type;  // per type: any atom / a group atom has it

  // This rank's share of the outputs: the group's levels (set with them) and the scaled
  // contacts of the step (a pair with a ghost partner counts half on each rank).
  struct LevelTally {
    double sum;  // sum of the owned group atoms' levels
    int count;   // owned group atoms
  };
  struct ContactTally {
    double energy;       // elastic energy of the scaled contacts (J)
    double contacts;     // scaled contacts
    double max_overlap;  // largest overlap over the smaller radius
  };
  // The global outputs, reduced over ranks once per step: scalar and vector [1]..[3].
  struct Outputs {
    double energy, contacts, mean_level, max_overlap;
  };
  LevelTally levels_local;
  ContactTally contacts_local;
  Outputs outputs;
  int outputs_summed;

  void parse(int narg, char **arg);
  void read_pair_properties();
  void assign_zones();
  void check_stability();
  void refresh_levels();
  void update_levels();
  ContactTally correct_contacts();
  double mixed(double li, double lj) const;
};

}  // namespace LAMMPS_NS

#endif
#endif
