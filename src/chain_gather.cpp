// The core chain's nodes on every rank: see chain_gather.h.
#include "chain_gather.h"

#include <cstdio>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "group.h"
#include "neighbor.h"
#include "run_status.h"
#include "vec3.h"

namespace jamrod {

CoreChain::CoreChain(LAMMPS_NS::LAMMPS *lmp, const char *style_, const char *axis_)
    : Pointers(lmp), style(style_), axis(axis_), group_bit(0), located_builds(-1), located_step(-1),
      located_nlocal(0) {}

void CoreChain::build(int bit, const char *name, int min_nodes) {
  char msg[512];
  group_bit = bit;
  ids = gather_chain_ids(world, atom->mask, atom->tag, atom->nlocal, bit);
  const int n = (int)ids.size();
  if (n < min_nodes) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' has %d atoms, %s needs at least %d", style.c_str(), name, n,
             axis.c_str(), min_nodes);
    error->all(FLERR, msg);
  }
  for (int k = 1; k < n; ++k)
    if (ids[k] == ids[k - 1]) {
      snprintf(msg, sizeof(msg), "%s: atom ID %d appears twice in core group '%s': IDs must be unique",
               style.c_str(), ids[k], name);
      error->all(FLERR, msg);
    }
  x.assign(3 * n, 0.0);
  v.assign(3 * n, 0.0);
  w.assign(3 * n, 0.0);
  located_builds = -1;
}

int CoreChain::find_group(const char *name) {
  const int g = group->find(name);
  if (g < 0) {
    char msg[512];
    snprintf(msg, sizeof(msg), "%s: core group '%s' no longer exists", style.c_str(), name);
    error->all(FLERR, msg);
  }
  group_bit = group->bitmask[g];
  return g;
}

void CoreChain::locate() {
  if (located_builds == neighbor->ncalls && located_step == neighbor->lastcall && located_nlocal == atom->nlocal)
    return;
  located_builds = neighbor->ncalls;
  located_step = neighbor->lastcall;
  located_nlocal = atom->nlocal;
  const int n = size(), *mask = atom->mask;
  local.assign(n, -1);
  if (atom->map_style) {  // the map holds the owned copy of an ID when ghosts share it
    for (int k = 0; k < n; ++k) {
      const int i = atom->map(ids[k]);
      if (i >= 0 && i < atom->nlocal && (mask[i] & group_bit)) local[k] = i;
    }
    return;
  }
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(mask[i] & group_bit)) continue;
    const int k = index_of(atom->tag[i]);
    if (k >= 0) local[k] = i;
  }
}

void CoreChain::lost(int k, double owners) const {
  char msg[512];
  if (owners == 0.0)
    snprintf(msg, sizeof(msg), JAMROD_STATUS_FAILED "%s: core atom ID %d is lost (%s is broken)", style.c_str(), ids[k],
             axis.c_str());
  else
    snprintf(msg, sizeof(msg), JAMROD_STATUS_FAILED "%s: core atom ID %d is owned by %g ranks", style.c_str(),
             ids[k], owners);
  error->all(FLERR, msg);
}

void CoreChain::gather(bool spins) {
  locate();
  const int n = size();
  double **ax = atom->x, **av = atom->v, **aw = atom->omega;
  if (comm->nprocs == 1) {  // every node is this rank's own: copied
    double *xk = x.data(), *vk = v.data(), *wk = w.data();
    for (int k = 0; k < n; ++k, xk += 3, vk += 3, wk += 3) {
      const int i = local[k];
      if (i < 0) {
        lost(k, 0.0);
        continue;
      }
      JAMROD_EACH_COMPONENT(m) {
        xk[m] = ax[i][m];
        vk[m] = av[i][m];
      }
      if (spins) JAMROD_EACH_COMPONENT(m) wk[m] = aw[i][m];
    }
    return;
  }
  const int blocks = spins ? 3 : 2, count = 3 * blocks * n;  // x, v (, w), then one owner count per node
  mine.assign(count + n, 0.0);
  all.resize(count + n);
  for (int k = 0; k < n; ++k) {
    const int i = local[k];
    if (i < 0) continue;
    for (int m = 0; m < 3; ++m) {
      mine[3 * k + m] = ax[i][m];
      mine[3 * n + 3 * k + m] = av[i][m];
      if (spins) mine[6 * n + 3 * k + m] = aw[i][m];
    }
    mine[count + k] = 1.0;
  }
  MPI_Allreduce(&mine[0], &all[0], count + n, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < n; ++k)
    if (all[count + k] != 1.0) lost(k, all[count + k]);
  std::copy(all.begin(), all.begin() + 3 * n, x.begin());
  std::copy(all.begin() + 3 * n, all.begin() + 6 * n, v.begin());
  if (spins) std::copy(all.begin() + 6 * n, all.begin() + 9 * n, w.begin());
}

}  // namespace jamrod
