// fix settle/stop: see fix_settle_stop.h for the syntax, the quantities and the settling rule.
#include "fix_settle_stop.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_args.h"
#include "force.h"
#include "group.h"
#include "modify.h"
#include "restart_blob.h"
#include "run_status.h"
#include "update.h"
#include "vec3.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *STYLE = "Fix settle/stop";
const char *RUN_STYLE = "verlet/settle";
const double INERTIA = 0.4;  // solid sphere, I = 2/5 m r^2 (LIGGGHTS' compute erotate/sphere)
const int RESTART_VERSION = 1;  // [0] passing checks in a row
}  // namespace

FixSettleStop::FixSettleStop(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), every(0), window(0), ke_max(0.0), ratio_max(0.0), vmax(0.0), after(0.0),
      tip_igroup(-1), tip_groupbit(0), rotation_group(arg[1]), rotation_groupbit(0), stop_action(true), count(0), settled(false), stop_flag(false),
      settle_time(-1.0), run_first(-1), pair_force_step(-1), restored_count(-1), measure_pending(false) {
  parse(narg, arg);
  if (!atom->rmass_flag || !atom->radius_flag || !atom->omega_flag)
    error->all(FLERR, "Fix settle/stop: needs atom_style sphere (mass, radius, omega per atom)");
  nevery = every;  // Modify calls end_of_step on multiples of nevery only
  vector_flag = 1;
  size_vector = 5;
  global_freq = every;
  extvector = 0;
  restart_global = 1;
  reset();
}

void FixSettleStop::parse(int narg, char **arg) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  bool have_vmax = false;
  while (args.more()) {
    if (args.is("every")) every = args.integer_at_least(1, "steps between checks");
    else if (args.is("window")) window = args.integer_at_least(1, "consecutive passing checks");
    else if (args.is("ke_max")) ke_max = args.non_negative("J");
    else if (args.is("ratio_max")) ratio_max = args.non_negative("-");
    else if (args.is("after")) after = args.non_negative("s");
    else if (args.is("vmax")) {
      vmax = args.positive("m/s");
      have_vmax = true;
    } else if (args.is("tip")) {
      tip_igroup = args.group_index("tip");
      tip_groupbit = group->bitmask[tip_igroup];
    } else if (args.is("rotation")) rotation_group = args.text();  // a group ID or none, found at init
    else if (args.is("action")) stop_action = args.choice("stop", "note") == 0;
    else args.unknown("every, window, ke_max, ratio_max, vmax, tip, rotation, after, action");
  }
  args.require(every > 0, "every", "steps between checks");
  args.require(window > 0, "window", "consecutive passing checks");
  if (have_vmax != (tip_igroup >= 0))
    error->all(FLERR, have_vmax ? "Fix settle/stop: vmax needs 'tip TIPGROUP' (the atoms whose speed it bounds)"
                                : "Fix settle/stop: 'tip' is given without 'vmax' (the tip speed's bound, m/s)");
  if (ke_max <= 0.0 && ratio_max <= 0.0 && !have_vmax)
    error->all(FLERR, "Fix settle/stop: no criterion given: set ke_max (J), ratio_max (-) and/or vmax (m/s) with tip");
}

int FixSettleStop::setmask() {
  int mask = END_OF_STEP;
  if (ratio_max > 0.0) mask |= POST_FORCE;
  return mask;
}

void FixSettleStop::init() {
  char msg[512];
  if (stop_action && update->whichflag == 1 && strcmp(update->integrate_style, RUN_STYLE) != 0) {
    snprintf(msg, sizeof(msg),
             "%s %s: action stop needs 'run_style %s' before the run (the run style is '%s'); "
             "or use action note to only record the settling",
             STYLE, id, RUN_STYLE, update->integrate_style);
    error->all(FLERR, msg);
  }
  rotation_groupbit = 0;
  if (rotation_group != "none") {
    const int irot = group->find(rotation_group.c_str());
    if (irot < 0) {
      snprintf(msg, sizeof(msg), "%s %s: rotation group '%s' does not exist (a group ID or none)", STYLE, id,
               rotation_group.c_str());
      error->all(FLERR, msg);
    }
    rotation_groupbit = group->bitmask[irot];
  }
  if (tip_igroup >= 0 && group->count(tip_igroup) == 0) {
    snprintf(msg, sizeof(msg), "%s %s: tip group '%s' has no atoms", STYLE, id, group->names[tip_igroup]);
    error->all(FLERR, msg);
  }
  if (ratio_max > 0.0 && comm->me == 0) {
    // post_force runs in the order the fixes were defined: a force added before the capture
    // counts as the pair's in P_i
    int me = modify->find_fix(id);
    for (int i = 0; i < me; i++) {
      if (!(modify->fmask[i] & POST_FORCE)) continue;
      snprintf(msg, sizeof(msg),
               "%s %s: fix %s (%s) adds its force before this fix captures the pair force: ratio_max counts it "
               "with the contacts (define fix settle/stop before every force-adding fix)",
               STYLE, id, modify->fix[i]->id, modify->fix[i]->style);
      error->warning(FLERR, msg);
      break;
    }
  }
}

void FixSettleStop::reset() {
  count = 0;
  settled = stop_flag = false;
  settle_time = -1.0;
  run_first = update->firststep;
  last[0] = 0.0;
  last[1] = -1.0;
  last[2] = 0.0;
  last[3] = -1.0;
  last[4] = -1.0;
}

// A run's set-up: unsettled again. The quantities at the run's first step (not counted) are
// measured when first asked for, by the set-up's thermo output (every rank evaluates thermo
// keywords, so the reduction is collective): after every fix's set-up, fix restart/verlet's
// restoring of the velocities included.
void FixSettleStop::setup(int) {
  reset();
  if (restored_count >= 0) count = restored_count;
  restored_count = -1;
  measure_pending = true;
}

// The checks passed in a row so far (0 once settled: a resumed run counts afresh).
void FixSettleStop::write_restart(FILE *fp) {
  jamrod::RestartWriter blob(RESTART_VERSION);
  blob.add(settled ? 0.0 : (double)count);
  blob.write(fp, comm->me);
}

void FixSettleStop::restart(char *buf) {
  jamrod::RestartReader blob(error, STYLE, buf, RESTART_VERSION, 1);
  restored_count = blob.next_int();
}

// At check steps: the force so far, that of the pair style and bonds (see the header).
void FixSettleStop::post_force(int) {
  if (update->ntimestep % every) return;
  const int nlocal = atom->nlocal;
  pair_force.resize(3 * (size_t)nlocal);
  double **f = atom->f;
  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) pair_force[3 * i + k] = f[i][k];
  pair_force_step = update->ntimestep;
}

void FixSettleStop::end_of_step() {
  if (update->ntimestep % every) return;
  if (update->firststep != run_first) reset();  // a run whose set-up was skipped (run ... pre no)
  measure_pending = false;
  measure(ratio_max > 0.0);
  check();
}

void FixSettleStop::measure(bool with_ratio) {
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  double **v = atom->v, **omega = atom->omega, **f = atom->f;
  const double *rmass = atom->rmass, *radius = atom->radius;
  const bool have_pair = with_ratio && pair_force_step == update->ntimestep && pair_force.size() == 3 * (size_t)nlocal;
  // [0] ke, [1] sum |F_i|, [2] sum |P_i| + |F_i - P_i|
  double local[3] = {0.0, 0.0, 0.0}, global[3];
  double vtip_local = 0.0, vtip = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (tip_groupbit && (mask[i] & tip_groupbit)) vtip_local = std::max(vtip_local, std::sqrt(jamrod::dot3(v[i], v[i])));
    if (!(mask[i] & groupbit)) continue;
    double vv = jamrod::dot3(v[i], v[i]);
    if (mask[i] & rotation_groupbit) vv += INERTIA * radius[i] * radius[i] * jamrod::dot3(omega[i], omega[i]);
    local[0] += 0.5 * rmass[i] * vv;
    if (have_pair) {
      const double *p = &pair_force[3 * i];
      double rest[3];
      jamrod::sub3(f[i], p, rest);
      local[1] += std::sqrt(jamrod::dot3(f[i], f[i]));
      local[2] += std::sqrt(jamrod::dot3(p, p)) + std::sqrt(jamrod::dot3(rest, rest));
    }
  }
  MPI_Allreduce(local, global, 3, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&vtip_local, &vtip, 1, MPI_DOUBLE, MPI_MAX, world);
  last[2] = global[0];
  if (have_pair) last[3] = global[2] > 0.0 ? global[1] / global[2] : 0.0;
  if (tip_igroup >= 0) last[4] = vtip;
}

void FixSettleStop::check() {
  if (settled) return;  // the first settling of the run is the one recorded
  const double t = update->get_cur_time();
  bool pass = t >= after - 0.5 * update->dt;
  if (ke_max > 0.0) pass = pass && last[2] <= ke_max;
  if (ratio_max > 0.0) pass = pass && last[3] >= 0.0 && last[3] <= ratio_max;
  if (tip_igroup >= 0) pass = pass && last[4] <= vmax;
  count = pass ? count + 1 : 0;
  if (count < window) return;

  settled = true;
  settle_time = t;
  stop_flag = stop_action;
  last[0] = 1.0;
  last[1] = t;
  if (comm->me != 0) return;
  std::string crit;
  char part[160];
  if (ke_max > 0.0) {
    snprintf(part, sizeof(part), "ke %.6g <= %g J", last[2], ke_max);
    crit += part;
  }
  if (ratio_max > 0.0) {
    snprintf(part, sizeof(part), "%sratio %.6g <= %g", crit.empty() ? "" : ", ", last[3], ratio_max);
    crit += part;
  }
  if (tip_igroup >= 0) {
    snprintf(part, sizeof(part), "%stip speed %.6g <= %g m/s", crit.empty() ? "" : ", ", last[4], vmax);
    crit += part;
  }
  char after_text[64] = "";
  if (after > 0.0) snprintf(after_text, sizeof(after_text), ", from time %g s", after);
  char line[800];
  snprintf(line, sizeof(line),
           JAMROD_STATUS_SETTLED "at step " BIGINT_FORMAT " time %.9g (criteria %s; %d passing checks every %d "
                                 "steps%s; fix %s, action %s)\n",
           update->ntimestep, t, crit.c_str(), window, every, after_text, id, stop_action ? "stop" : "note");
  if (screen) fputs(line, screen);
  if (logfile) fputs(line, logfile);
}

double FixSettleStop::compute_vector(int n) {
  if (measure_pending) {
    measure_pending = false;
    measure(false);
  }
  return last[n];
}
