// fix load/cycle: see fix_load_cycle.h for the syntax and the protocol; docs/loading.md for its use.
#include "fix_load_cycle.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "force.h"
#include "group.h"
#include "restart_blob.h"
#include "run_status.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *const STYLE = "Fix load/cycle";
const int RESTART_VALUES = 7;  // started, x0[3], work, prev_delta, prev_force
const int RESTART_VERSION = 2;
}  // namespace

FixLoadCycle::FixLoadCycle(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), displacement(false), cosine(true), load_max(0.0), rate(0.0), start(0.0), pusher_k(-1.0),
      cycles(0), started(0), work(0.0), prev_delta(0.0), prev_force(0.0), delta(0.0), load_force(0.0),
      setpoint(0.0) {
  dir[0] = dir[1] = dir[2] = 0.0;
  x0[0] = x0[1] = x0[2] = 0.0;
  const bool have_pusher = parse(narg, arg);
  char msg[256];
  double norm = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  if (!(norm > 0.0)) error->all(FLERR, "Fix load/cycle: dir is the zero vector");
  for (int k = 0; k < 3; k++) dir[k] /= norm;
  if (displacement && !(have_pusher && pusher_k > 0.0)) {
    snprintf(msg, sizeof(msg), "%s: mode displacement needs 'pusher K' with K > 0 (got %g)", STYLE, pusher_k);
    error->all(FLERR, msg);
  }
  if (!displacement && have_pusher) error->all(FLERR, "Fix load/cycle: 'pusher' is for mode displacement only");

  const int intensive[4] = {0, 0, 0, 0};
  jamrod::set_global_outputs(this, 0, 4, intensive);
  restart_global = 1;
}

// The keywords; returns whether `pusher` was given.
bool FixLoadCycle::parse(int narg, char **arg) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  bool have_mode = false, have_max = false, have_rate = false, have_cycles = false, have_start = false,
       have_dir = false, have_pusher = false;
  while (args.more()) {
    if (args.is("mode")) {
      displacement = args.choice("force", "displacement") == 1;
      have_mode = true;
    } else if (args.is("max")) {
      load_max = args.positive("N or m");
      have_max = true;
    } else if (args.is("rate")) {
      rate = args.positive("N/s or m/s");
      have_rate = true;
    } else if (args.is("cycles")) {
      cycles = args.integer_at_least(1, "load-unload cycles");
      have_cycles = true;
    } else if (args.is("start")) {
      start = args.non_negative("s");
      have_start = true;
    } else if (args.is("dir")) {
      args.numbers(3, dir);
      have_dir = true;
    } else if (args.is("shape")) {
      cosine = args.choice("cosine", "triangle") == 0;
    } else if (args.is("pusher")) {
      pusher_k = args.number();
      have_pusher = true;
    } else {
      args.unknown("mode, max, rate, cycles, start, dir, pusher, shape");
    }
  }
  args.require(have_mode, "mode", "force or displacement");
  args.require(have_max, "max", "peak load N or pusher travel m");
  args.require(have_rate, "rate", "N/s or m/s");
  args.require(have_cycles, "cycles", "load-unload cycles");
  args.require(have_start, "start", "s");
  args.require(have_dir, "dir", "the load's direction");
  return have_pusher;
}

int FixLoadCycle::setmask() {
  int mask = 0;
  mask |= POST_FORCE;
  return mask;
}

void FixLoadCycle::init() {
  bigint n = group->count(igroup);
  if (n != 1) {
    char msg[160];
    snprintf(msg, sizeof(msg), "%s: group '%s' holds " BIGINT_FORMAT " atoms; it must hold exactly one (the tip)",
             STYLE, group->names[igroup], n);
    error->all(FLERR, msg);
  }
}

void FixLoadCycle::setup(int vflag) { post_force(vflag); }

// w(t): 0 before the start and after the last cycle; within, a wave of period 2T rising over
// even phases u in [2k, 2k + 1) and falling over odd ones (u = (t - start) / T), linear in the
// phase fraction (triangle) or as (1 - cos(pi s)) / 2 (cosine).
double FixLoadCycle::wave(double t) const {
  double u = (t - start) * rate / load_max;
  if (u <= 0.0 || u >= 2.0 * cycles) return 0.0;
  double w = u - 2.0 * std::floor(0.5 * u);
  double s = w <= 1.0 ? w : 2.0 - w;
  return cosine ? 0.5 * (1.0 - std::cos(M_PI * s)) : s;
}

// The tip's unwrapped position if this rank owns it (owner_local its index), else false.
bool FixLoadCycle::locate_tip(double *x, int &owner_local) const {
  int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++) {
    if (mask[i] & groupbit) {
      domain->unmap(atom->x[i], atom->image[i], x);
      owner_local = i;
      return true;
    }
  }
  owner_local = -1;
  return false;
}

void FixLoadCycle::post_force(int) {
  double x[3] = {0.0, 0.0, 0.0};
  int i = -1;
  bool mine = locate_tip(x, i);
  // every rank needs the deflection (outputs, the work integral): one reduction of four numbers
  double local[4] = {x[0], x[1], x[2], mine ? 1.0 : 0.0}, all[4];
  MPI_Allreduce(local, all, 4, MPI_DOUBLE, MPI_SUM, world);
  if (all[3] != 1.0) error->all(FLERR, JAMROD_STATUS_FAILED "Fix load/cycle: the tip atom is lost");
  double t = update->get_cur_time();
  if (!started) {
    if (t < start - 0.5 * update->dt) {
      delta = load_force = setpoint = 0.0;
      return;
    }
    for (int k = 0; k < 3; k++) x0[k] = all[k];
    started = 1;
    work = prev_delta = prev_force = 0.0;
  }
  delta = 0.0;
  for (int k = 0; k < 3; k++) delta += (all[k] - x0[k]) * dir[k];
  setpoint = load_max * wave(t);
  if (displacement) {
    double gap = setpoint - delta;
    load_force = gap > 0.0 ? pusher_k * gap : 0.0;  // a pusher, not a tether: it cannot pull the tip back
  } else {
    load_force = setpoint;
  }
  work += 0.5 * (load_force + prev_force) * (delta - prev_delta);
  prev_delta = delta;
  prev_force = load_force;
  if (mine) {
    double **f = atom->f;
    for (int k = 0; k < 3; k++) f[i][k] += load_force * dir[k];
  }
}

double FixLoadCycle::compute_scalar() { return load_force; }

double FixLoadCycle::compute_vector(int n) {
  switch (n) {
    case 0: return delta;
    case 1: return load_force;
    case 2: return work;
    default: return setpoint;
  }
}

void FixLoadCycle::write_restart(FILE *fp) {
  jamrod::RestartWriter blob(RESTART_VERSION);
  blob.add(static_cast<double>(started));
  blob.add(x0, 3);
  blob.add(work);
  blob.add(prev_delta);
  blob.add(prev_force);
  blob.write(fp, comm->me);
}

void FixLoadCycle::restart(char *buf) {
  jamrod::RestartReader blob(error, STYLE, buf, RESTART_VERSION, RESTART_VALUES);
  started = blob.next_int();
  for (int k = 0; k < 3; k++) x0[k] = blob.next();
  work = blob.next();
  prev_delta = blob.next();
  prev_force = blob.next();
}
