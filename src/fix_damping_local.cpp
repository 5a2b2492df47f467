// fix damping/local: see fix_damping_local.h; the formula and its oscillator check in docs/model.md.
#include "fix_damping_local.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "atom.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "force.h"
#include "modify.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *const STYLE = "Fix damping/local";

// The damping force on one component: a fraction alpha of the force's size, against the velocity.
inline double local_damping(double f, double v, double alpha) {
  if (v > 0.0) return -alpha * std::fabs(f);
  if (v < 0.0) return alpha * std::fabs(f);
  return 0.0;
}
}  // namespace

FixDampingLocal::FixDampingLocal(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), alpha(-1.0), damp_torque(true), power(0.0) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  bool have_alpha = false;
  while (args.more()) {
    if (args.is("alpha")) {
      alpha = args.within(0.0, 1.0, "fraction of the force", false);
      have_alpha = true;
    } else if (args.is("torque")) {
      damp_torque = args.choice("yes", "no") == 0;
    } else {
      args.unknown("alpha, torque");
    }
  }
  args.require(have_alpha, "alpha", "fraction of the force, in [0, 1)");
  jamrod::set_global_outputs(this, 0, 0, NULL);
}

int FixDampingLocal::setmask() {
  int mask = 0;
  mask |= POST_FORCE;
  return mask;
}

void FixDampingLocal::init() {
  if (damp_torque && (!atom->torque_flag || !atom->omega_flag))
    error->all(FLERR, "Fix damping/local: torque yes needs atoms with torque and spin (atom_style sphere), "
                      "or give torque no");
  // it must see the total force: every force-adding fix after it would escape the damping
  bool after = false;
  for (int i = 0; i < modify->nfix; i++) {
    if (modify->fix[i] == this) {
      after = true;
      continue;
    }
    if (after && (modify->fmask[i] & POST_FORCE) && strcmp(modify->fix[i]->style, "enforce2d") != 0) {
      char msg[256];
      snprintf(msg, sizeof(msg), "%s: fix '%s' (%s) adds forces after it: define fix damping/local after it",
               STYLE, modify->fix[i]->id, modify->fix[i]->style);
      error->all(FLERR, msg);
    }
  }
}

void FixDampingLocal::setup(int vflag) { post_force(vflag); }

// The group's forces f damped against their velocities v (or torques against spins), adding the
// damping's power to p.
void FixDampingLocal::damp(double **f, double **v, double &p) const {
  const int *mask = atom->mask;
  for (int i = 0; i < atom->nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    for (int k = 0; k < 3; k++) {
      double d = local_damping(f[i][k], v[i][k], alpha);
      f[i][k] += d;
      p -= d * v[i][k];
    }
  }
}

void FixDampingLocal::post_force(int) {
  double p = 0.0;
  damp(atom->f, atom->v, p);
  if (damp_torque) damp(atom->torque, atom->omega, p);
  power = p;
}

double FixDampingLocal::compute_scalar() {
  double all = 0.0;
  MPI_Allreduce(&power, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}
