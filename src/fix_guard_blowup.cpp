/* fix guard/blowup: a run that blows up stops at once, with a message naming
   the step, the atom and the quantity, instead of writing NaN or an exploded
   state silently.

   Checks, over the group's owned atoms, every `every` steps at end_of_step
   (after the final integration, before thermo output of that step):
     finite   x and v components are finite                      (always)
     ke       sum m |v|^2 / 2 <= ke_max                           (ke_max > 0)
     overlap  max over pairs (i or j in the group) of
              delta / min(r_i, r_j) <= overlap_max,
              delta = r_i + r_j - |x_i - x_j|                     (overlap_max > 0)
   The values are reduced over all ranks and every rank calls error->all with
   the same message, so it reaches the log (error->one would not); the message
   starts with the run-status prefix "jamrod-status: unstable" (run_status.h). */

#include "fix_guard_blowup.h"

#include <mpi.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "force.h"
#include "group.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "run_status.h"
#include "update.h"
#include "vec3.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *STYLE = "Fix guard/blowup";
struct DoubleInt {
  double value;
  int rank;
};

// One check's local figures, reduced over ranks by a single MPI_Allreduce (one
// synchronisation per check instead of three): [0] kinetic energy, summed;
// [1] smallest atom ID with a non-finite component (INT_MAX if none), min;
// [2] largest overlap ratio and [3] its rank, max with the lower rank on ties (MPI_MAXLOC's rule).
const int NSUMS = 4;
void reduce_sums(void *in, void *inout, int *len, MPI_Datatype *) {
  const double *a = static_cast<const double *>(in);
  double *b = static_cast<double *>(inout);
  for (int r = 0; r < *len; ++r, a += NSUMS, b += NSUMS) {
    b[0] += a[0];
    b[1] = std::min(a[1], b[1]);
    if (a[2] > b[2] || (a[2] == b[2] && a[3] < b[3])) {
      b[2] = a[2];
      b[3] = a[3];
    }
  }
}
}  // namespace

FixGuardBlowup::FixGuardBlowup(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), every(1), ke_max(0.0), overlap_max(0.0), list(NULL), use_list(false) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  while (args.more()) {
    if (args.is("every")) every = args.integer_at_least(1, "steps between checks");
    else if (args.is("ke_max")) ke_max = args.non_negative("J, 0 = no bound");
    else if (args.is("overlap_max")) overlap_max = args.non_negative("of the smaller radius, 0 = no bound");
    else args.unknown("every, ke_max, overlap_max");
  }
  if (!atom->rmass_flag || !atom->radius_flag) error->all(FLERR, "Fix guard/blowup: needs atom_style sphere");
  vector_flag = 1;
  size_vector = 3;
  global_freq = every;
  extvector = 0;
  last[0] = last[1] = last[2] = 0.0;
  MPI_Type_contiguous(NSUMS, MPI_DOUBLE, &sums_type);
  MPI_Type_commit(&sums_type);
  MPI_Op_create(reduce_sums, 1, &sums_op);
}

FixGuardBlowup::~FixGuardBlowup() {
  MPI_Op_free(&sums_op);
  MPI_Type_free(&sums_type);
}

int FixGuardBlowup::setmask() { return END_OF_STEP; }

void FixGuardBlowup::init() {
  use_list = overlap_max > 0.0 && force->pair != NULL;
  if (overlap_max > 0.0 && !force->pair && comm->me == 0)
    error->warning(FLERR, "Fix guard/blowup: no pair style, so no contacts: overlap_max is not checked");
  if (use_list) jamrod::request_granular_list(neighbor, this);
}

void FixGuardBlowup::init_list(int, NeighList *ptr) { list = ptr; }

void FixGuardBlowup::setup(int) { check(); }

void FixGuardBlowup::end_of_step() {
  if (update->ntimestep % every) return;
  check();
}

void FixGuardBlowup::stop(const char *msg) {
  // error->all: every rank calls it with the same text; rank 0 writes it to the log.
  char line[700];
  snprintf(line, sizeof(line), JAMROD_STATUS_UNSTABLE "%s", msg);
  error->all(FLERR, line);
}

// The smallest atom ID of the group with a non-finite position or velocity component (INT_MAX
// if none) and which component (1..3: x, y, z; 4..6: vx, vy, vz).
int FixGuardBlowup::first_nonfinite(int &what) const {
  const int *mask = atom->mask, *tag = atom->tag;
  double **x = atom->x, **v = atom->v;
  int bad = INT_MAX;
  what = 0;
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    for (int m = 0; m < 3; ++m) {
      const int w = !std::isfinite(x[i][m]) ? 1 + m : !std::isfinite(v[i][m]) ? 4 + m : 0;
      if (w && tag[i] < bad) {
        bad = tag[i];
        what = w;
      }
    }
  }
  return bad;
}

// The group's kinetic energy on this rank, and its largest share (top.value, atom ID top_tag).
double FixGuardBlowup::kinetic_energy(double &top_value, int &top_tag) const {
  const int *mask = atom->mask, *tag = atom->tag;
  double **v = atom->v;
  const double *rmass = atom->rmass;
  double ke = 0.0;
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    const double e = 0.5 * rmass[i] * jamrod::dot3(v[i], v[i]);
    ke += e;
    if (e > top_value) {
      top_value = e;
      top_tag = tag[i];
    }
  }
  return ke;
}

// The largest overlap over the smaller radius of the pairs involving the group (this rank's
// neighbour list), and the pair's atom IDs.
double FixGuardBlowup::worst_overlap(int *pair_tags) const {
  const int *mask = atom->mask, *tag = atom->tag;
  double **x = atom->x;
  const double *radius = atom->radius;
  double worst = 0.0;
  if (!use_list || !list) return worst;
  for (int ii = 0; ii < list->inum; ++ii) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; ++jj) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[i] & groupbit) && !(mask[j] & groupbit)) continue;
      double d[3];
      jamrod::sub3(x[i], x[j], d);
      const double radsum = radius[i] + radius[j];
      const double rsq = jamrod::dot3(d, d);
      if (rsq >= radsum * radsum) continue;
      const double ratio = (radsum - std::sqrt(rsq)) / std::min(radius[i], radius[j]);
      if (ratio > worst) {
        worst = ratio;
        pair_tags[0] = std::min(tag[i], tag[j]);
        pair_tags[1] = std::max(tag[i], tag[j]);
      }
    }
  }
  return worst;
}

// Non-finite state, kinetic energy, overlap: one reduction of the four figures, then every rank
// stops alike on the first bound broken (the message names step, atom and bound).
void FixGuardBlowup::check() {
  char msg[640];
  const bigint step = update->ntimestep;
  int bad_what = 0, top_tag = 0, pair_tags[2] = {0, 0};
  const int bad_local = first_nonfinite(bad_what);
  DoubleInt top_local = {-1.0, comm->me}, top = {0.0, 0};
  const double ke_local = kinetic_energy(top_local.value, top_tag);
  const double worst_local = worst_overlap(pair_tags);

  double mine[NSUMS] = {ke_local, (double)bad_local, worst_local, (double)comm->me}, all[NSUMS];
  MPI_Allreduce(mine, all, 1, sums_type, sums_op, world);
  const int bad = (int)all[1];
  if (bad != INT_MAX) {
    int what = bad_local == bad ? bad_what : 0, what_all = 0;
    MPI_Allreduce(&what, &what_all, 1, MPI_INT, MPI_MAX, world);
    const char *names[7] = {"", "x", "y", "z", "vx", "vy", "vz"};
    snprintf(msg, sizeof(msg),
             "%s: run blew up at step " BIGINT_FORMAT ": atom ID %d has a non-finite %s (%s); "
             "lower the time step (dumps written so far are kept)",
             STYLE, step, bad, what_all <= 3 ? "position" : "velocity", names[what_all]);
    stop(msg);
  }

  const double ke = all[0];
  last[0] = ke;
  if (ke_max > 0.0 && !(ke <= ke_max)) {
    MPI_Allreduce(&top_local, &top, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
    MPI_Bcast(&top_tag, 1, MPI_INT, top.rank, world);
    snprintf(msg, sizeof(msg),
             "%s: run blew up at step " BIGINT_FORMAT ": kinetic energy of group '%s' %g J exceeds ke_max %g J "
             "(fastest: atom ID %d with %g J); lower the time step (dumps written so far are kept)",
             STYLE, step, group->names[igroup], ke, ke_max, top_tag, top.value);
    stop(msg);
  }

  if (use_list && list) {
    const double worst = all[2];
    last[1] = worst;
    if (!(worst <= overlap_max)) {
      MPI_Bcast(pair_tags, 2, MPI_INT, (int)all[3], world);
      snprintf(msg, sizeof(msg),
               "%s: run blew up at step " BIGINT_FORMAT ": overlap of atom IDs %d and %d is %g of the smaller "
               "radius, above overlap_max %g; lower the time step (dumps written so far are kept)",
               STYLE, step, pair_tags[0], pair_tags[1], worst, overlap_max);
      stop(msg);
    }
  }
  last[2] += 1.0;
}

double FixGuardBlowup::compute_vector(int n) { return last[n]; }
