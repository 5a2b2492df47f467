/* fix load/cycle: load -> unload -> reload cycles on one atom (the segment's tip), force or displacement control.

   fix ID TIPGROUP load/cycle mode force|displacement max M rate R cycles N start T0 dir DX DY DZ
       [pusher K] [shape cosine|triangle]

   From the simulation time T0 on, N cycles of a load phase (the first) or reload phase and
   an unload phase, each lasting T = M / R, then zero load. w(t) in [0, 1] rises over a
   (re)load phase and falls over an unload phase: shape triangle at the constant rate R,
   shape cosine (default) as (1 - cos(pi s)) / 2 of the phase fraction s, mean rate R and
   zero rate at every start and reversal, so that no phase starts with a jump in velocity
   (the jump excites the segment's first mode, of amplitude ~ R / (M omega_1) of the
   deflection; the cosine's jump in acceleration excites ~ (pi / (omega_1 T))^2 / 2 of it).
   d is the unit of (DX, DY, DZ).
   - mode force: a dead load F = M w(t) along d (M in N, R in N/s).
   - mode displacement: a pusher at position M w(t) along d (M in m, R in m/s) acts on the
     atom through a spring K (N/m) that only pushes: F = K max(M w - delta, 0).
   delta = (x - x0).d is the atom's deflection along d from x0, its position when the load
   starts (recorded at the first step past T0, kept in restart files).
   The group holds exactly one atom. Global scalar: F (N); vector: [1] delta (m), [2] F (N),
   [3] work of the load since T0, trapezoidal in delta at every step (J), [4] w M (the set
   load or pusher position). Intensive (not normalised by the atom count).
*/
#ifdef FIX_CLASS

FixStyle(load/cycle,FixLoadCycle)

#else

#ifndef LMP_FIX_LOAD_CYCLE_H
#define LMP_FIX_LOAD_CYCLE_H

#include "fix.h"

namespace LAMMPS_NS {

class FixLoadCycle : public Fix {
 public:
  FixLoadCycle(class LAMMPS *, int, char **);
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

 protected:
  bool parse(int narg, char **arg);
  bool displacement;      // mode displacement (else force)
  bool cosine;            // shape cosine (else triangle)
  double load_max, rate, start, dir[3], pusher_k;
  int cycles;
  // state (global, identical on every rank; in restart files)
  int started;            // x0 recorded
  double x0[3];
  double work, prev_delta, prev_force;
  double delta, load_force, setpoint;

  double wave(double t) const;
  bool locate_tip(double *x, int &owner_local) const;
};

}  // namespace LAMMPS_NS

#endif
#endif
