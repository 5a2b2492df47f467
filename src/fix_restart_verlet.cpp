// fix restart/verlet: see fix_restart_verlet.h for what it restores and why.
#include "fix_restart_verlet.h"

#include <cstdlib>
#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const int NVALUES = 18;  // see the header: flags, force, torque, spin, half-step velocity and spin, capture step
const int RESTORED = 0, HAS_HALF = 1, F = 2, TQ = 5, OM = 8, VH = 11, OH = 14, CAPTURED = 17;
}  // namespace

FixRestartVerlet::FixRestartVerlet(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), every(0), saved(NULL), nmax_saved(0), pending(false), setupflag_lowered(false),
      saved_time(0.0), time_pending(false) {
  if (igroup != 0)
    error->all(FLERR, ("Fix restart/verlet: group must be all (every atom carries its state), got '" +
                       std::string(arg[1]) + "'").c_str());
  int iarg = 3;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "every") == 0) {
      if (iarg + 1 >= narg) error->all(FLERR, "Fix restart/verlet: keyword 'every' needs a number of steps");
      every = force->inumeric(FLERR, arg[iarg + 1]);
      if (every < 0) {
        char msg[160];
        snprintf(msg, sizeof(msg), "Fix restart/verlet: 'every' must be >= 0 steps (the restart interval), got %d",
                 every);
        error->all(FLERR, msg);
      }
      iarg += 2;
    } else {
      error->all(FLERR, ("Fix restart/verlet: unknown keyword '" + std::string(arg[iarg]) + "' (expected every)")
                            .c_str());
    }
  }
  if (!atom->torque_flag || !atom->omega_flag)
    error->all(FLERR, "Fix restart/verlet: needs atom_style sphere (torque and omega)");
  restart_peratom = 1;
  restart_global = 1;
  grow_arrays(atom->nmax);
  atom->add_callback(0);  // grow, copy, exchange
  atom->add_callback(1);  // per-atom restart data
}

FixRestartVerlet::~FixRestartVerlet() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(saved);
}

int FixRestartVerlet::setmask() { return PRE_FORCE; }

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
  double **v = atom->v, **omega = atom->omega;
  const double step = (double)update->ntimestep;
  for (int i = 0; i < atom->nlocal; i++) {
    for (int k = 0; k < 3; k++) {
      saved[i][VH + k] = v[i][k];
      saved[i][OH + k] = omega[i][k];
    }
    saved[i][CAPTURED] = step;
  }
}

// Before the set-up's force of a resumed run: the half-step velocities and spins of step S,
// and the pair style's history updates on, so that this force evaluation is step S's.
void FixRestartVerlet::setup_pre_force(int) {
  if (!pending) return;
  double **v = atom->v, **omega = atom->omega;
  const int nlocal = atom->nlocal;
  v_full.assign(3 * nlocal, 0.0);
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < 3; k++) v_full[3 * i + k] = v[i][k];
    if (saved[i][RESTORED] == 0.0 || saved[i][HAS_HALF] == 0.0) continue;
    for (int k = 0; k < 3; k++) {
      v[i][k] = saved[i][VH + k];
      omega[i][k] = saved[i][OH + k];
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
  double **v = atom->v, **f = atom->f, **torque = atom->torque, **omega = atom->omega;
  const int nlocal = atom->nlocal;
  const bool have_full = (int)v_full.size() == 3 * nlocal;
  for (int i = 0; i < nlocal; i++) {
    if (have_full)
      for (int k = 0; k < 3; k++) v[i][k] = v_full[3 * i + k];
    if (saved[i][RESTORED] == 0.0) continue;
    for (int k = 0; k < 3; k++) {
      f[i][k] = saved[i][F + k];
      torque[i][k] = saved[i][TQ + k];
      omega[i][k] = saved[i][OM + k];
    }
    saved[i][RESTORED] = 0.0;
  }
  v_full.clear();
}

void FixRestartVerlet::write_restart(FILE *fp) {
  double t = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  if (comm->me == 0) {
    int size = sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(&t, sizeof(double), 1, fp);
  }
}

void FixRestartVerlet::restart(char *buf) {
  memcpy(&saved_time, buf, sizeof(double));
  time_pending = true;
  pending = true;  // on every rank (global data reach all): atoms may migrate in before the setup
}

void FixRestartVerlet::grow_arrays(int nmax) {
  memory->grow(saved, nmax, NVALUES, "restart/verlet:saved");
  for (int i = nmax_saved; i < nmax; i++) {  // atoms added later carry nothing
    saved[i][RESTORED] = saved[i][HAS_HALF] = 0.0;
    saved[i][CAPTURED] = -1.0;
  }
  nmax_saved = nmax;
}

void FixRestartVerlet::copy_arrays(int i, int j, int) {
  for (int k = 0; k < NVALUES; k++) saved[j][k] = saved[i][k];
}

int FixRestartVerlet::pack_exchange(int i, double *buf) {
  for (int k = 0; k < NVALUES; k++) buf[k] = saved[i][k];
  return NVALUES;
}

int FixRestartVerlet::unpack_exchange(int nlocal, double *buf) {
  for (int k = 0; k < NVALUES; k++) saved[nlocal][k] = buf[k];
  return NVALUES;
}

// Written at the end of a step (after final_integrate): that step's force, torque and spin,
// and the half-step values if they were kept at this step.
int FixRestartVerlet::pack_restart(int i, double *buf) {
  buf[0] = NVALUES;  // the count LIGGGHTS uses to skip to the next fix's values (this one included)
  buf[1 + RESTORED] = 1.0;
  buf[1 + HAS_HALF] = saved[i][CAPTURED] == (double)update->ntimestep ? 1.0 : 0.0;
  for (int k = 0; k < 3; k++) {
    buf[1 + F + k] = atom->f[i][k];
    buf[1 + TQ + k] = atom->torque[i][k];
    buf[1 + OM + k] = atom->omega[i][k];
    buf[1 + VH + k] = saved[i][VH + k];
    buf[1 + OH + k] = saved[i][OH + k];
  }
  return NVALUES;
}

void FixRestartVerlet::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);  // skip the fixes before this one
  m++;
  for (int k = 0; k < NVALUES - 1; k++) saved[nlocal][k] = extra[nlocal][m++];
  saved[nlocal][CAPTURED] = -1.0;
  pending = true;
}

int FixRestartVerlet::size_restart(int) { return NVALUES; }

int FixRestartVerlet::maxsize_restart() { return NVALUES; }

double FixRestartVerlet::memory_usage() { return (double)atom->nmax * NVALUES * sizeof(double); }
