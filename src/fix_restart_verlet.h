/* fix restart/verlet: a restart file that continues velocity Verlet exactly.

   fix ID all restart/verlet

   Why. Velocity Verlet's state at the end of step S is (x, v, omega) and the force and
   torque of that step, f(S) = F(x(S), v(S - 1/2)): the dashpots saw the half-step velocity.
   A restart file stores x, v and omega. The setup of the resumed run recomputes the force
   from the full-step velocity v(S), so its first half kick differs by c (v(S) - v(S - 1/2))
   dt / (2 m) = c a dt^2 / (4 m) for a dashpot c: an O(dt^2) step in the trajectory, not
   round-off. Likewise `chain/kelvinvoigt sections yes` sets the core nodes' spin from the
   velocities at every force evaluation, so the setup would overwrite the spin of step S.
   And the simulated time (`time` in variables: load and vacuum ramps) is not in LIGGGHTS
   3.8's restart file: a resumed run would count it from zero at the restart's step.

   What it does. Every restart file holds, per atom, the force, torque and spin at the
   moment it is written (end of step S, after final_integrate: f(S), torque(S), omega(S)).
   In a deck that starts with read_restart, the fix defined with the same ID reads them
   back, and at the setup of the first run, after every other fix's setup (define it after
   every fix that adds forces or torques or sets spins, before fix enforce2d), puts them
   back on the atoms. The resumed run then takes exactly the steps the uninterrupted run
   takes (to the order of floating-point sums: the neighbour list is rebuilt at the
   setup). It also stores the simulated time and sets it back at the first run's init (after
   the integrator's, which keeps the elapsed time but moves its origin to the current step).
   In a run that did not start from a restart file it does nothing.
*/
#ifdef FIX_CLASS

FixStyle(restart/verlet,FixRestartVerlet)

#else

#ifndef LMP_FIX_RESTART_VERLET_H
#define LMP_FIX_RESTART_VERLET_H

#include "fix.h"

namespace LAMMPS_NS {

class FixRestartVerlet : public Fix {
 public:
  FixRestartVerlet(class LAMMPS *, int, char **);
  ~FixRestartVerlet();
  int setmask();
  void init();
  void setup(int);
  void write_restart(FILE *);
  void restart(char *);

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int);
  int maxsize_restart();
  double memory_usage();

 private:
  // per atom: [0] 1 if read from a restart file, [1..3] force, [4..6] torque, [7..9] spin
  double **saved;
  int nmax_saved;  // rows of saved allocated
  bool pending;  // values read from a restart file wait for the first setup
  double saved_time;  // simulated time of the restart's step (s)
  bool time_pending;
};

}  // namespace LAMMPS_NS

#endif
#endif
