/* fix restart/verlet: a restart file that continues velocity Verlet exactly.

   fix ID all restart/verlet [every N]

   Why. Velocity Verlet's step S computes the force from x(S) and the half-step velocities
   v(S - 1/2), omega(S - 1/2): the dashpots (bonds, bending, contacts, drag) see those, and a
   tangential contact spring (`tangential history`) grows by that step's sliding. A restart
   file written at the end of step S holds x(S), v(S), omega(S), and LIGGGHTS 3.8 takes its
   contact history from the re-neighbouring at the start of step S, before that step's
   growth. The set-up of a resumed run then computes the force once more, from v(S) and
   without growing the history (LIGGGHTS skips history updates at set-up): its first half kick
   differs by c a dt^2 / (4 m) per dashpot, and every sticking contact misses one step of
   sliding for the rest of the run. Likewise `chain/kelvinvoigt sections yes` sets the core
   nodes' spin from the velocities at every force evaluation, the set-up's included. And the
   simulated time (`time` in variables: load and vacuum ramps) is not in LIGGGHTS 3.8's
   restart file: a resumed run would count it from zero at the restart's step.

   What it does. On the steps that are multiples of N (the deck's restart interval), before
   the force, it keeps each atom's v(S - 1/2) and omega(S - 1/2). The restart file holds them,
   with the force, torque and spin at the end of the step and the simulated time. In a deck
   that starts with read_restart, the fix defined with the same ID reads them back; before
   the set-up's force it puts the half-step velocities and spins on the atoms and lets the
   pair style grow the contact history as in a step, so the set-up repeats step S's force
   evaluation; after every other fix's set-up it puts back v(S), omega(S), the force and the
   torque (define it after every fix that adds forces or torques or sets spins, before fix
   enforce2d), and at the first run's init the time. The resumed run then takes the
   uninterrupted run's steps (to the order of floating-point sums: the neighbour list is
   rebuilt at the set-up). A restart file written at another step (the write_restart command)
   carries no half-step values: only the force, torque, spin and time are restored then. In a
   run that did not start from a restart file the fix does nothing but keep the values.
   The per-atom values live in a fix property/atom "ID_saved" (in restart files; the capture
   step in "ID_captured", not): LIGGGHTS carries them with the atoms.
*/
#ifdef FIX_CLASS

FixStyle(restart/verlet,FixRestartVerlet)

#else

#ifndef LMP_FIX_RESTART_VERLET_H
#define LMP_FIX_RESTART_VERLET_H

#include <vector>

#include "fix.h"
#include "per_atom_state.h"

namespace LAMMPS_NS {

class FixRestartVerlet : public Fix {
 public:
  FixRestartVerlet(class LAMMPS *, int, char **);
  int setmask();
  void post_create();
  void pre_delete(bool);
  void init();
  void setup_pre_force(int);
  void setup(int);
  void pre_force(int);
  void write_restart(FILE *);
  void restart(char *);

 private:
  int every;  // steps between the half-step captures (the restart interval); 0: none
  // per atom: [0] 1 if read from a restart file, [1] 1 if it has half-step values,
  // [2..4] force, [5..7] torque, [8..10] spin at the end of the step,
  // [11..13] v(S - 1/2), [14..16] omega(S - 1/2): what a restart file holds
  jamrod::PerAtomState saved;
  jamrod::PerAtomState captured;   // per atom: the step of its half-step values (-1: none)
  bool pending;                    // values read from a restart file wait for the first setup
  std::vector<double> v_full;      // v(S) of the owned atoms while the setup's force uses v(S - 1/2)
  bool setupflag_lowered;
  double saved_time;               // simulated time of the restart's step (s)
  bool time_pending;
};

}  // namespace LAMMPS_NS

#endif
#endif
