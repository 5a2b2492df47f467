// fix restart/verlet: see fix_restart_verlet.h for what it restores and why.
#include "fix_restart_verlet.h"

#include <cstring>
#include <string>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "group.h"
#include "memory.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const int NVALUES = 10;  // flag, force (3), torque (3), spin (3)
}

FixRestartVerlet::FixRestartVerlet(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), saved(NULL), nmax_saved(0), pending(false), saved_time(0.0), time_pending(false) {
  if (narg != 3)
    error->all(FLERR, ("Fix restart/verlet: takes no arguments, got '" + std::string(arg[3]) + "'").c_str());
  if (igroup != 0)
    error->all(FLERR, ("Fix restart/verlet: group must be all (every atom carries its state), got '" +
                       std::string(arg[1]) + "'").c_str());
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

int FixRestartVerlet::setmask() { return 0; }  // acts only at the setup of a run

// After Integrate::init (which sets the time's origin to the current step, keeping atime).
void FixRestartVerlet::init() {
  if (!time_pending) return;
  time_pending = false;
  update->atime = saved_time;
  update->atimestep = update->ntimestep;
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
}

void FixRestartVerlet::setup(int) {
  if (!pending) return;
  pending = false;
  double **f = atom->f, **torque = atom->torque, **omega = atom->omega;
  const int nlocal = atom->nlocal;
  for (int i = 0; i < nlocal; i++) {
    if (saved[i][0] == 0.0) continue;
    for (int k = 0; k < 3; k++) {
      f[i][k] = saved[i][1 + k];
      torque[i][k] = saved[i][4 + k];
      omega[i][k] = saved[i][7 + k];
    }
    saved[i][0] = 0.0;
  }
}

void FixRestartVerlet::grow_arrays(int nmax) {
  memory->grow(saved, nmax, NVALUES, "restart/verlet:saved");
  for (int i = nmax_saved; i < nmax; i++) saved[i][0] = 0.0;  // atoms added later carry nothing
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

// Written at the end of a step (after final_integrate): that step's force, torque and spin.
int FixRestartVerlet::pack_restart(int i, double *buf) {
  buf[0] = NVALUES + 1;  // the count LIGGGHTS uses to skip to the next fix's values
  buf[1] = 1.0;
  for (int k = 0; k < 3; k++) {
    buf[2 + k] = atom->f[i][k];
    buf[5 + k] = atom->torque[i][k];
    buf[8 + k] = atom->omega[i][k];
  }
  return NVALUES + 1;
}

void FixRestartVerlet::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);  // skip the fixes before this one
  m++;
  for (int k = 0; k < NVALUES; k++) saved[nlocal][k] = extra[nlocal][m++];
  pending = true;
}

int FixRestartVerlet::size_restart(int) { return NVALUES + 1; }

int FixRestartVerlet::maxsize_restart() { return NVALUES + 1; }

double FixRestartVerlet::memory_usage() { return (double)atom->nmax * NVALUES * sizeof(double); }
