/* fix guard/blowup: stop a run that has blown up, naming the step, the atom and the quantity.

   fix ID group guard/blowup [every N] [ke_max E] [overlap_max F]

   Every N steps (default 1), at the end of the step, over the group's atoms:
   - a non-finite position or velocity component (always checked);
   - translational kinetic energy sum_i m_i |v_i|^2 / 2 of the group above
     E (J; ke_max 0, the default, = no bound);
   - the largest contact overlap delta / min(r_i, r_j) of a pair involving the
     group above F (default 0 = no bound; needs a pair style: the fix reads a
     granular neighbour list of its own, like fix vacuum/contact).
   A violation stops the run with error->all (collectively: the message, with
   the step, atom ID(s), value and bound, reaches the log), prefixed
   "jamrod-status: unstable ". Dump frames written
   before the stop stay on disk (dumps flush each frame).
   Global vector (at the last check): [1] kinetic energy (J), [2] largest
   overlap ratio, [3] checks done.
*/
#ifdef FIX_CLASS

FixStyle(guard/blowup,FixGuardBlowup)

#else

#ifndef LMP_FIX_GUARD_BLOWUP_H
#define LMP_FIX_GUARD_BLOWUP_H

#include <mpi.h>

#include "fix.h"

namespace LAMMPS_NS {

class FixGuardBlowup : public Fix {
 public:
  FixGuardBlowup(class LAMMPS *, int, char **);
  ~FixGuardBlowup();
  int setmask();
  void init();
  void init_list(int, class NeighList *);
  void setup(int);
  void end_of_step();
  double compute_vector(int);

 protected:
  int every;
  double ke_max, overlap_max;
  class NeighList *list;
  bool use_list;
  double last[3];
  MPI_Datatype sums_type;  // the four figures of one check, reduced as one record
  MPI_Op sums_op;

  void check();
  int first_nonfinite(int &what) const;
  double kinetic_energy(double &top_value, int &top_tag) const;
  double worst_overlap(int *pair_tags) const;
  void stop(const char *msg);
};

}  // namespace LAMMPS_NS

#endif
#endif
