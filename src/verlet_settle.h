/* run_style verlet/settle: velocity Verlet (LIGGGHTS' verlet) whose run ends at the step a fix
   settle/stop finds the run settled (src/fix_settle_stop.h, action stop).

   run_style verlet/settle      (no arguments; every other command as with verlet)

   Each step is LIGGGHTS' own Verlet step (Verlet::run of one step), so a run that does not
   settle takes exactly verlet's steps. After a step at which a settle/stop fix raised its
   request, the loop ends; before returning, the run's last step becomes that step
   (update->laststep, update->nsteps: the run command's timings count the steps done) and, as
   LIGGGHTS' minimizer does when it converges early, the thermo line and a frame of every dump
   are written at that step (unless already written there). No restart file is forced: the
   periodic ones (`restart N`) stay as they are; `write_restart` after the run writes the
   settled state. Before each check step of a stopping fix every compute that keeps
   invocation times is told that step (modify->addstep_compute_all), so a thermo energy
   keyword is tallied there. A stop by signal (LIGGGHTS' SignalHandler) ends the loop as
   verlet's does.

   LIGGGHTS 3.8 builds run styles from a list compiled into the library (style_integrate.h);
   src/integrate_styles.h adds this one by name (register_styles.cpp).
*/
#ifndef JAMROD_VERLET_SETTLE_H
#define JAMROD_VERLET_SETTLE_H

#include <vector>

#include "verlet.h"

namespace LAMMPS_NS {

class FixSettleStop;

class VerletSettle : public Verlet {
 public:
  VerletSettle(class LAMMPS *, int, char **);
  void init();
  void run(int);

 private:
  std::vector<FixSettleStop *> settle_fixes;
  bool stop_requested() const;
  bool check_step(bigint step) const;
  void end_early(int steps_done);
};

}  // namespace LAMMPS_NS

#endif
