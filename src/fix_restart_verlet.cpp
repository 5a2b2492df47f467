// fix restart/verlet: see fix_restart_verlet.h for what it restores and why.
#include "fix_restart_verlet.h"

#include <cstdlib>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_args.h"
#include "restart_blob.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *STYLE = "Fix restart/verlet";
const int NVALUES = 17;  // see the header: flags, force, torque, spin, half-step velocity and spin
const int RESTORED = 0, HAS_HALF = 1, F = 2, TQ = 5, OM = 8, VH = 11, OH = 14;
const double NOTHING[NVALUES] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
const double NOT_CAPTURED = -1.0;
const int RESTART_VERSION = 1;  // [0] simulated time of the restart's step (s)
}  // namespace

FixRestartVerlet::FixRestartVerlet(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), every(0), saved(lmp, "saved", NVALUES, NOTHING, true, false),
      captured(lmp, "captured", 1, &NOT_CAPTURED, false, false), pending(false), setupflag_lowered(false),
      saved_time(0.0), time_pending(false) {
  if (igroup != 0)
    error->all(FLERR, ("Fix restart/verlet: group must be all (every atom carries its state), got '" +
                       std::string(arg[1]) + "'").c_str());
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  while (args.more()) {
    if (args.is("every")) every = args.integer_at_least(0, "steps between half-step captures: the restart interval");
    else args.unknown("every");
  }
  if (!atom->torque_flag || !atom->omega_flag)
    error->all(FLERR, "Fix restart/verlet: needs atom_style sphere (torque and omega)");
  restart_global = 1;  // the time; the per-atom values: their fix property/atom
}

int FixRestartVerlet::setmask() { return PRE_FORCE; }

void FixRestartVerlet::post_create() { jamrod::PerAtomState::attach(this, &saved, &captured); }

void FixRestartVerlet::pre_delete(bool unfixflag) { jamrod::PerAtomState::detach(unfixflag, &saved, &captured); }

// After Integrate::init (which sets the time's origin to the current step, keeping atime).
void FixRestartVerlet::init() {
  if (!time_pending) return;
  time_pending = false;
  update->atime = saved_time;
  update->atimestep = update->ntimestep;
}

// Every `every` steps, after the integrator's first half and the re-neighbouring, before the
// force: v(S - 1/2) and omega(S - 1/2), for the restart file written at the end of the step.
void FixRestartVerlet::pre_force(int) {
  if (every <= 0 || update->ntimestep % every) return;
  double **v = atom->v, **omega = atom->omega, **saved_ = saved.array();
  double *captured_ = captured.vector();
  const double step = (double)update->ntimestep;
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < 3; k++) {
      saved_[i][VH + k] = v[i][k];
      saved_[i][OH + k] = omega[i][k];
    }
    captured_[i] = step;
  }
}

// Before the set-up's force of a resumed run: the half-step velocities and spins of step S,
// and the pair style's history updates on, so that this force evaluation is step S's.
void FixRestartVerlet::setup_pre_force(int) {
  if (!pending) return;
  double **v = atom->v, **omega = atom->omega, **saved_ = saved.array();
  const int nlocal = atom->nlocal;
  v_full.assign(3 * nlocal, 0.0);
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < 3; k++) v_full[3 * i + k] = v[i][k];
    if (saved_[i][RESTORED] == 0.0 || saved_[i][HAS_HALF] == 0.0) continue;
    for (int k = 0; k < 3; k++) {
      v[i][k] = saved_[i][VH + k];
      omega[i][k] = saved_[i][OH + k];
    }
  }
  update->setupflag = 0;  // PairGran (and fix wall/gran) grow contact history only outside a set-up
  setupflag_lowered = true;
}

// After every other fix's set-up: the state at the end of step S, as in the uninterrupted run.
void FixRestartVerlet::setup(int) {
  if (setupflag_lowered) {
    update->setupflag = 1;
    setupflag_lowered = false;
  }
  if (!pending) return;
  pending = false;
  double **v = atom->v, **f = atom->f, **torque = atom->torque, **omega = atom->omega, **saved_ = saved.array();
  const int nlocal = atom->nlocal;
  const bool have_full = (int)v_full.size() == 3 * nlocal;
  for (int i = 0; i < nlocal; i++) {
    if (have_full)
      for (int k = 0; k < 3; k++) v[i][k] = v_full[3 * i + k];
    if (saved_[i][RESTORED] == 0.0) continue;
    for (int k = 0; k < 3; k++) {
      f[i][k] = saved_[i][F + k];
      torque[i][k] = saved_[i][TQ + k];
      omega[i][k] = saved_[i][OM + k];
    }
    saved_[i][RESTORED] = 0.0;
  }
  v_full.clear();
}

// LIGGGHTS writes every fix's global state before it packs the atoms: the per-atom values the
// file holds are set here, for each owned atom the step's force, torque and spin (written at the
// end of a step, after final_integrate) and whether its half-step values are this step's.
void FixRestartVerlet::write_restart(FILE *fp) {
  double **f = atom->f, **torque = atom->torque, **omega = atom->omega, **saved_ = saved.array();
  const double *captured_ = captured.vector();
  const double step = (double)update->ntimestep;
  for (int i = 0; i < atom->nlocal; i++) {
    saved_[i][RESTORED] = 1.0;
    saved_[i][HAS_HALF] = captured_[i] == step ? 1.0 : 0.0;
    for (int k = 0; k < 3; k++) {
      saved_[i][F + k] = f[i][k];
      saved_[i][TQ + k] = torque[i][k];
      saved_[i][OM + k] = omega[i][k];
    }
  }
  jamrod::RestartWriter blob(RESTART_VERSION);
  blob.add(update->atime + (update->ntimestep - update->atimestep) * update->dt);
  blob.write(fp, comm->me);
}

void FixRestartVerlet::restart(char *buf) {
  jamrod::RestartReader blob(error, STYLE, buf, RESTART_VERSION, 1);
  saved_time = blob.next();
  time_pending = true;
  pending = true;  // on every rank (global data reach all): atoms may migrate in before the setup
}
