/* fix damping/local: Cundall's local non-viscous damping, the quasi-static DEM's damping.

   fix ID group damping/local alpha A [torque yes|no]

   Every step, after the forces (define it after every fix that adds forces), each component of
   each atom's total force is reduced against its velocity by a fraction A of its own size,
   F_k <- F_k - A |F_k| sgn(v_k), and with torque yes (default) each torque component likewise
   against the spin (Cundall 1987; the "local damping" of PFC and YADE's Newton integrator).
   A body in equilibrium carries no unbalanced force and so feels no damping, whatever its
   speed: a quasi-static load path is not biased the way viscous drag c v biases it, while
   oscillations lose a fraction of their energy every cycle. For a linear oscillator the
   damping makes the stiffness k (1 + A) while moving away from equilibrium and k (1 - A)
   while moving back, so the speed at each crossing of equilibrium falls by the factor
   sqrt((1 - A) / (1 + A)) per half cycle (energy 4 A per cycle for small A; docs/model.md).
   0 <= A < 1. Global scalar: the power the damping took in the last step (W, >= 0).
*/
#ifdef FIX_CLASS

FixStyle(damping/local,FixDampingLocal)

#else

#ifndef LMP_FIX_DAMPING_LOCAL_H
#define LMP_FIX_DAMPING_LOCAL_H

#include "fix.h"

namespace LAMMPS_NS {

class FixDampingLocal : public Fix {
 public:
  FixDampingLocal(class LAMMPS *, int, char **);
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  double compute_scalar();

 protected:
  void damp(double **f, double **v, double &p) const;
  double alpha;
  bool damp_torque;
  double power;  // the damping's power over the group in the last step (this rank's share)
};

}  // namespace LAMMPS_NS

#endif
#endif
