/* fix settle/stop: a quasi-static run stage ends when it has settled.

   fix ID group settle/stop every N window W [ke_max E] [ratio_max R] [vmax V tip TIPGROUP]
                            [rotation ROTGROUP|none] [after T] [action stop|note]

   Every N steps (at the end of the step, after the final integration) the fix measures, over
   the group's atoms (sums and maxima reduced over all ranks, so every rank decides alike):
     ke     kinetic energy  sum_i m_i |v_i|^2 / 2 + I_i |omega_i|^2 / 2,  I_i = 2/5 m_i r_i^2
            (solid sphere, as compute erotate/sphere), J; the spin term over the atoms of the group
            that are also in ROTGROUP only (default: the fix's group; none: translation only;
            the group is looked up at init). Why a choice: a spin that nothing damps (a bead
            spinning about its contact normal has no twisting friction in LIGGGHTS'
            Hertz-Mindlin; a core node's spin set by fix chain/kelvinvoigt sections) can hold
            the energy above a bound the motion has long passed;
     ratio  unbalanced force ratio  sum_i |F_i| / sum_i (|P_i| + |F_i - P_i|), where F_i is the
            net force on atom i at the end of the step and P_i the force of the pair style and
            bonds alone (captured in this fix's post_force, before any later-defined fix adds
            its force): the mean net force over the mean of the two force groups that must
            balance (contacts against loads, walls, chain, drag). 0 when balanced, at most 1
            (triangle inequality); 0 when no force acts at all. The fix must be defined before
            every force-adding fix (a warning at init names one that is not);
     vtip   largest speed |v_i| of TIPGROUP's atoms, m/s.
   A check passes when every given criterion holds (ke <= E, ratio <= R, vtip <= V) and the
   simulated time is >= T (after; s, default 0; to half a step); checks before T do not count.
   The run is settled at the W-th consecutive passing check (window W >= 1). Then the fix
   prints, on rank 0, "jamrod-status: settled at step S time T (...)" and, with action stop
   (the default), ends the run at that step: run_style verlet/settle (src/verlet_settle.h)
   reads the request after the step and breaks its loop; the run command finishes as usual
   (final thermo line and dump frames at S, timings for the steps done). action stop under
   any other run style is refused at init. action note only records.

   Each run starts unsettled (the count, the flag and the settling time are reset at the
   run's set-up, and at a run's first check when the set-up was skipped by `run ... pre no`;
   with `run N every M` each chunk is a run). A restart file carries the count of passing
   checks in a row, unless the run had settled when it was written: the first run after
   read_restart (the fix defined again with the same ID) goes on counting, so a run resumed
   from a periodic restart file settles at the uninterrupted run's step, and one resumed from
   a file written after it settled starts counting afresh.

   Global vector: [1] settled 0/1, [2] time of settling (s; -1 before), [3] last ke (J),
   [4] last ratio (-1 before its first measurement), [5] last tip speed (m/s; -1 without vmax).
*/
#ifdef FIX_CLASS

FixStyle(settle/stop,FixSettleStop)

#else

#ifndef LMP_FIX_SETTLE_STOP_H
#define LMP_FIX_SETTLE_STOP_H

#include <string>
#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

class FixSettleStop : public Fix {
 public:
  FixSettleStop(class LAMMPS *, int, char **);
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  void end_of_step();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

  // For run_style verlet/settle: true once the run has settled with action stop.
  bool stop_requested() const { return stop_flag; }
  // True if step is one of this fix's check steps and it may stop the run there.
  bool stops_at(bigint step) const { return stop_action && step % every == 0; }

 private:
  int every, window;
  double ke_max, ratio_max, vmax, after;  // 0: criterion off (after: from t = 0)
  int tip_igroup, tip_groupbit;           // -1: no tip group
  std::string rotation_group;             // atoms whose spin counts in ke ("none": no atom)
  int rotation_groupbit;
  bool stop_action;

  int count;            // consecutive passing checks
  bool settled, stop_flag;
  double settle_time;
  bigint run_first;     // update->firststep of the run the state belongs to
  double last[5];       // see compute_vector

  std::vector<double> pair_force;  // P_i of the owned atoms at a check step (3 per atom)
  bigint pair_force_step;
  int restored_count;   // count read from a restart file for the next set-up; -1: none
  bool measure_pending; // the set-up's quantities are measured at the first compute_vector

  void parse(int narg, char **arg);
  void reset();
  void measure(bool with_ratio);
  void check();
};

}  // namespace LAMMPS_NS

#endif
#endif
