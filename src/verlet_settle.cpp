// run_style verlet/settle: see verlet_settle.h.
#include "verlet_settle.h"

#include <cstring>

#include "comm.h"
#include "error.h"
#include "fix.h"
#include "fix_settle_stop.h"
#include "modify.h"
#include "output.h"
#include "signal_handling.h"
#include "timer.h"
#include "update.h"

using namespace LAMMPS_NS;

VerletSettle::VerletSettle(LAMMPS *lmp, int narg, char **arg) : Verlet(lmp, narg, arg) {
  if (narg > 0) {
    char msg[256];
    snprintf(msg, sizeof(msg), "run_style verlet/settle takes no arguments, got '%s'", arg[0]);
    error->all(FLERR, msg);
  }
}

void VerletSettle::init() {
  Verlet::init();
  settle_fixes.clear();
  for (int i = 0; i < modify->nfix; i++)
    if (strcmp(modify->fix[i]->style, "settle/stop") == 0)
      settle_fixes.push_back(static_cast<FixSettleStop *>(modify->fix[i]));
  if (settle_fixes.empty() && comm->me == 0)
    error->warning(FLERR, "run_style verlet/settle without a fix settle/stop: every run takes all its steps");
}

bool VerletSettle::stop_requested() const {
  for (size_t i = 0; i < settle_fixes.size(); i++)
    if (settle_fixes[i]->stop_requested()) return true;
  return false;
}

bool VerletSettle::check_step(bigint step) const {
  for (size_t i = 0; i < settle_fixes.size(); i++)
    if (settle_fixes[i]->stops_at(step)) return true;
  return false;
}

void VerletSettle::run(int n) {
  for (int i = 0; i < n; i++) {
    const bigint next = update->ntimestep + 1;
    if (i + 1 < n && check_step(next)) modify->addstep_compute_all(next);
    Verlet::run(1);
    if (SignalHandler::request_quit && !SignalHandler::request_write_restart) break;
    if (i + 1 < n && stop_requested()) {
      end_early(i + 1);
      break;
    }
  }
}

// The settling step is the run's last: Output::write's end-of-run thermo line and a dump frame.
void VerletSettle::end_early(int steps_done) {
  const bigint step = update->ntimestep;
  update->nsteps = steps_done;
  update->laststep = step;
  if (update->restrict_output == 0 && output->ndump > 0) {
    for (int d = 0; d < output->ndump; d++) output->next_dump[d] = step;
    output->next_dump_any = step;
  }
  output->next_thermo = step;
  output->next = step;
  timer->stamp();
  output->write(step);
  timer->stamp(TIME_OUTPUT);
}
