/* fix vacuum/membrane: a membrane pressed onto the bead sleeve by the vacuum.

   Physics (docs/membrane.md; design in the header): a tube of radius R_m around
   the current core polyline holds the beads (penalty wall) and presses the
   beads of its outer layer toward the axis with p = v p_max over their
   projected area; every force has its reaction on the nearest core segment
   (lever rule), so force and torque balance within bead + core.

   Potential (cwall = 0): for a bead with penetration s(x, a, b) = dist(x, ab) + r - R_m,
     U = kwall s^2 / 2 (s > 0) + p A g(s),  g' = w  (the pressure weight), so
     g = 0                        for s < -(H + W)
       = (s + H + W)^2 / (2 W)    for -(H + W) <= s < -H
       = W / 2 + s + H            for s >= -H.
   The forces -grad U are: on the bead -F n, on node a (1-t) F n, on node b t F n
   (the t-derivative drops out at the nearest point), F = kwall s + w p A.
   Pressure work: dW = -p A dg summed over beads; with p varying in time it is
   integrated per zone with the trapezoid rule in p, W += -(p_old + p_new)/2 dG,
   exact for constant levels and second order for ramps (beads keep their zone:
   exact with tag static).

   Parallel design: the few core nodes' positions and velocities are gathered on
   every rank each step (one MPI_Allreduce of 7 n doubles; each rank finds its own
   nodes through the atom map, O(n)); each rank computes the forces of its owned
   beads, accumulates the reactions per core node, one MPI_Allreduce sums them and
   each core node's owner adds its share. Forces go to owned atoms only (newton off),
   and no ghost data is used.

   Nearest segments: a grid of the core's segments (segment_grid.h) binned with a margin
   GRID_MARGIN R_m in its reach and binned again only once the polyline has drifted by
   more; in between it is refreshed (O(n)) and queried within R_m + margin - drift, which
   keeps every query exact (segment_grid.h, refresh()). The results are published for
   fix core/contact (nearest_of_step), which runs the same query on the same beads.

   Certificates (as a Verlet list's skin, for the nearest segment): after a grid query a bead
   keeps the set C of segments within d* + 2 delta of it (d*: its nearest distance, delta =
   CERT_SKIN R_m). While the bead stays within delta/2 of that position and every core node
   within delta/4 of a snapshot taken at the start of the epoch (so within delta/2 of where it
   was at the certification, any time in the epoch), every distance has changed by less than
   delta (a distance to a segment moves by at most the point's displacement plus its end
   nodes' largest one). So a segment outside C is still farther than d* + delta and the nearest
   one still within d* + delta: the minimum over C (ties to the lower index) is the exact
   nearest segment, with the same arithmetic as the grid's. A bead outside its skin, a migrated
   one, or one of a new epoch (the core moved delta/4 from the snapshot; every setup) queries
   the grid again and is certified anew. */

#include "fix_vacuum_membrane.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "atom.h"
#include "chain_gather.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "region.h"
#include "run_status.h"
#include "timestep_check.h"
#include "update.h"
#include "variable.h"
#include "vec3.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *STYLE = "Fix vacuum/membrane";
// Fraction of the wall's critical time step a run may use (as fix vacuum/contact).
const double SAFETY = 0.5;
// Default drape depth H as a fraction of the largest bead radius, and fade W as a fraction of H.
const double DEFAULT_BAND_OVER_R = 0.5;
const double DEFAULT_FADE_OVER_BAND = 0.25;
// "No septum on this side" (m).
const double BIG = 1e300;
// Drift of the core polyline (fraction of R_m) before its segments are binned again: wider cells
// (more candidates per query, each skipped by one midpoint distance) against fewer binnings.
const double GRID_MARGIN = 0.25;
// Reach kept back from the exact bound (fraction of R_m): round-off of the cell arithmetic.
const double GRID_GUARD = 1e-9;
// Certificate skin delta (fraction of R_m): a bead keeps the segments within d* + 2 delta (1 to 3
// along a rod of segments ~R_m/2 long at 0.28 mm) and is certified again after moving delta/2;
// the core starts a new epoch after its nodes moved delta/4. (In the scenes < 1 % of the
// bead-steps query the grid.)
const double CERT_SKIN = 0.02;

// x - q, q = a + t (b - a): a bead's offset from its nearest point on segment a-b (the
// components written out: a loop over them is not unrolled at -O2).
inline void offset_from_segment(const double *x, const double *a, const double *b, double t, double *dv) {
  dv[0] = x[0] - (a[0] + t * (b[0] - a[0]));
  dv[1] = x[1] - (a[1] + t * (b[1] - a[1]));
  dv[2] = x[2] - (a[2] + t * (b[2] - a[2]));
}

// Radial force F along unit n: -F n on the bead (fi), F n on the segment's nodes by the lever
// rule, (1 - t) on a (fab[0..2]) and t on b (fab[3..5]).
inline void push_apart(double F, const double *n, double t, double *fi, double *fab) {
  const double wa = 1.0 - t, f0 = F * n[0], f1 = F * n[1], f2 = F * n[2];
  fi[0] -= f0;
  fi[1] -= f1;
  fi[2] -= f2;
  fab[0] += wa * f0;
  fab[1] += wa * f1;
  fab[2] += wa * f2;
  fab[3] += t * f0;
  fab[4] += t * f1;
  fab[5] += t * f2;
}

// Pressure weight w(s) and its integral g(s) (see the file comment).
inline double pressure_weight(double s, double H, double W, double &g) {
  if (s >= -H) {
    g = 0.5 * W + s + H;
    return 1.0;
  }
  const double u = s + H + W;
  if (u <= 0.0) {
    g = 0.0;
    return 0.0;
  }
  g = 0.5 * u * u / W;
  return u / W;
}
}  // namespace

FixVacuumMembrane::FixVacuumMembrane(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), core_group(-1), core_bit(0), radius_m(-1.0), p_max(-1.0), kwall(-1.0), cwall(0.0),
      band(0.0), fade(0.0), band_given(false), fade_given(false), zones(lmp, STYLE), zones_assigned(false),
      zone(NULL), septum_lo(NULL), septum_hi(NULL), chambers_assigned(false), located_builds(-1), located_nlocal(0),
      grid_built(false), grid_current(false), grid_within(0.0),
      nearest_requested(false), nearest_published(false), cert(NULL), cert_nmax(0), cert_skin(0.0), epoch(0.0),
      have_prev(false), work(0.0), outputs_summed(0) {
  char msg[512];
  for (int iarg = 3; iarg < narg;) {
    if (const int used = zones.parse(narg, arg, iarg)) {  // level, region REG level V, tag
      iarg += used;
      continue;
    }
    const char *key = arg[iarg];
    if (iarg + 1 >= narg) {
      snprintf(msg, sizeof(msg), "%s: keyword '%s' needs a value", STYLE, key);
      error->all(FLERR, msg);
    }
    const char *value = arg[iarg + 1];
    if (strcmp(key, "septum") == 0) {  // septum S1 [S2 ...]: arc positions (m), increasing
      int used = 0;
      for (int j = iarg + 1; j < narg; ++j) {
        char *end = NULL;
        const double S = strtod(arg[j], &end);
        if (end == arg[j] || *end != '\0') break;  // the next keyword
        if (!(S > 0.0) || (!septa.empty() && S <= septa.back())) {
          snprintf(msg, sizeof(msg), "%s: septum positions must be positive and increasing (m), got %s", STYLE,
                   arg[j]);
          error->all(FLERR, msg);
        }
        septa.push_back(S);
        ++used;
      }
      if (!used) {
        snprintf(msg, sizeof(msg), "%s: keyword 'septum' needs at least one arc position (m)", STYLE);
        error->all(FLERR, msg);
      }
      iarg += 1 + used;
      continue;
    }
    if (strcmp(key, "core") == 0) {
      core_name = value;
      core_group = group->find(value);
      if (core_group < 0) {
        snprintf(msg, sizeof(msg), "%s: core group '%s' does not exist (define it before the fix)", STYLE, value);
        error->all(FLERR, msg);
      }
      core_bit = group->bitmask[core_group];
    } else if (strcmp(key, "radius") == 0 || strcmp(key, "pressure") == 0 || strcmp(key, "kwall") == 0 ||
               strcmp(key, "cwall") == 0 || strcmp(key, "band") == 0 || strcmp(key, "fade") == 0) {
      const double x = force->numeric(FLERR, value);
      const bool positive = strcmp(key, "radius") == 0 || strcmp(key, "kwall") == 0 || strcmp(key, "fade") == 0;
      if (x < 0.0 || (positive && x == 0.0)) {
        const char *unit = strcmp(key, "pressure") == 0 ? "Pa" : strcmp(key, "kwall") == 0 ? "N/m"
                           : strcmp(key, "cwall") == 0 ? "N s/m" : "m";
        snprintf(msg, sizeof(msg), "%s: %s must be %s (%s), got %g", STYLE, key,
                 positive ? "positive" : "non-negative", unit, x);
        error->all(FLERR, msg);
      }
      if (strcmp(key, "radius") == 0) radius_m = x;
      else if (strcmp(key, "pressure") == 0) p_max = x;
      else if (strcmp(key, "kwall") == 0) kwall = x;
      else if (strcmp(key, "cwall") == 0) cwall = x;
      else if (strcmp(key, "band") == 0) { band = x; band_given = true; }
      else { fade = x; fade_given = true; }
    } else {
      snprintf(msg, sizeof(msg),
               "%s: unknown keyword '%s' (expected core, radius, pressure, level, region, kwall, cwall, band, "
               "fade, tag, septum)",
               STYLE, key);
      error->all(FLERR, msg);
    }
    iarg += 2;
  }
  if (core_group < 0) error->all(FLERR, "Fix vacuum/membrane: missing keyword 'core' (group of the core chain)");
  if (radius_m < 0.0) error->all(FLERR, "Fix vacuum/membrane: missing keyword 'radius' (membrane radius R_m, m)");
  if (p_max < 0.0) error->all(FLERR, "Fix vacuum/membrane: missing keyword 'pressure' (vacuum pressure at level 1, Pa)");
  if (!zones.has_default()) error->all(FLERR, "Fix vacuum/membrane: missing keyword 'level' (default vacuum level, 0..1)");
  if (kwall < 0.0) error->all(FLERR, "Fix vacuum/membrane: missing keyword 'kwall' (membrane radial stiffness, N/m)");
  if (core_group == igroup)
    error->all(FLERR, "Fix vacuum/membrane: the bead group and the core group must differ");
  if (!atom->sphere_flag) error->all(FLERR, "Fix vacuum/membrane: needs atom_style sphere");
  if (domain->dimension != 3) error->all(FLERR, "Fix vacuum/membrane: the membrane is a 3-D tube (dimension 3)");

  zone_geom_prev.assign(zones.size(), 0.0);
  zone_p_prev.assign(zones.size(), 0.0);
  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 8;
  global_freq = 1;
  extscalar = 1;
  extvector = -1;
  extlist = new int[8];
  extlist[0] = extlist[1] = extlist[2] = extlist[3] = 1;
  extlist[4] = extlist[5] = extlist[6] = 0;
  extlist[7] = 1;

  grow_arrays(atom->nmax);
  atom->add_callback(0);
  for (int i = 0; i < atom->nmax; ++i) {
    zone[i] = 0.0;
    septum_lo[i] = -BIG;
    septum_hi[i] = BIG;
  }
  restart_global = restart_peratom = 1;
  atom->add_callback(1);
  const BeadTally none = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  beads_local = none;
  const Outputs zero = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  outputs = zero;
}

FixVacuumMembrane::~FixVacuumMembrane() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(zone);
  memory->destroy(septum_lo);
  memory->destroy(septum_hi);
  memory->destroy(cert);
}

int FixVacuumMembrane::setmask() { return POST_FORCE; }

void FixVacuumMembrane::init() {
  char msg[512];
  if (force->newton_pair)
    error->all(FLERR, "Fix vacuum/membrane: needs 'newton off' (it adds forces to owned atoms only)");
  if (!atom->tag_enable) error->all(FLERR, "Fix vacuum/membrane: atoms need IDs (atom_modify id yes)");
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic)
    error->all(FLERR, "Fix vacuum/membrane: needs a non-periodic box (the core polyline is not unwrapped)");
  // The group may have been redefined since the constructor.
  core_group = group->find(core_name.c_str());
  if (core_group < 0) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' no longer exists", STYLE, core_name.c_str());
    error->all(FLERR, msg);
  }
  core_bit = group->bitmask[core_group];
  zones.init();
  if (chain.empty()) build_chain();
  check_geometry();
}

// The core group's atom IDs, gathered and sorted: the chain order of fix chain/kelvinvoigt.
void FixVacuumMembrane::build_chain() {
  char msg[512];
  int both = 0;
  for (int i = 0; i < atom->nlocal; ++i)
    if ((atom->mask[i] & core_bit) && (atom->mask[i] & groupbit)) ++both;
  int both_all = 0;
  MPI_Allreduce(&both, &both_all, 1, MPI_INT, MPI_SUM, world);
  if (both_all) {
    snprintf(msg, sizeof(msg), "%s: %d atoms are in both the bead group '%s' and the core group '%s'", STYLE,
             both_all, group->names[igroup], core_name.c_str());
    error->all(FLERR, msg);
  }
  chain = jamrod::gather_chain_ids(world, atom->mask, atom->tag, atom->nlocal, core_bit);
  const int n = (int)chain.size();
  if (n < 2) {
    snprintf(msg, sizeof(msg), "%s: core group '%s' has %d atoms, the membrane's axis needs at least 2", STYLE,
             core_name.c_str(), n);
    error->all(FLERR, msg);
  }
  core_x.assign(3 * n, 0.0);
  core_v.assign(3 * n, 0.0);
  core_f.assign(3 * n + zones.size(), 0.0);
}

// R_m must leave room for a bead between core and membrane; the wall's time step.
void FixVacuumMembrane::check_geometry() {
  char msg[640];
  double loc[4] = {0.0, 0.0, 1e300, 1e300};  // max core r, max bead r, min bead m, min core m
  for (int i = 0; i < atom->nlocal; ++i) {
    const double m = atom->rmass_flag ? atom->rmass[i] : atom->mass[atom->type[i]];
    if (atom->mask[i] & core_bit) {
      loc[0] = std::max(loc[0], atom->radius[i]);
      loc[3] = std::min(loc[3], m);
    }
    if (atom->mask[i] & groupbit) {
      loc[1] = std::max(loc[1], atom->radius[i]);
      loc[2] = std::min(loc[2], m);
    }
  }
  double mx[2], mn[2];
  MPI_Allreduce(loc, mx, 2, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(loc + 2, mn, 2, MPI_DOUBLE, MPI_MIN, world);
  const double r_core = mx[0], r_bead = mx[1];
  if (radius_m <= r_core + 2.0 * r_bead) {
    snprintf(msg, sizeof(msg),
             "%s: membrane radius %g m is inside the core: it must exceed core radius + bead diameter = %g + %g = "
             "%g m",
             STYLE, radius_m, r_core, 2.0 * r_bead, r_core + 2.0 * r_bead);
    error->all(FLERR, msg);
  }
  if (!band_given) band = DEFAULT_BAND_OVER_R * r_bead;
  if (!fade_given) fade = band > 0.0 ? DEFAULT_FADE_OVER_BAND * band : DEFAULT_FADE_OVER_BAND * r_bead;
  if (mn[0] >= 1e300) return;  // empty bead group
  // Wall spring between a bead and a core node (the reaction acts on the core): m* of the lightest pair.
  const double mc = mn[1] < 1e300 ? mn[1] : mn[0];
  const double meff = mn[0] * mc / (mn[0] + mc);
  const jamrod::SpringMode mode = jamrod::spring_mode(kwall, cwall, meff);
  snprintf(msg, sizeof(msg), "the membrane wall (kwall = %g N/m, m* = %g kg, damping ratio %g)", kwall, meff,
           mode.zeta);
  jamrod::refuse_time_step(error, STYLE, update->dt, SAFETY, mode.dt_crit, msg, "a softer kwall");
}

void FixVacuumMembrane::setup(int vflag) {
  grid_built = false;   // atoms may have been moved between runs
  epoch_x.clear();      // and every certificate is void
  located_builds = -1;  // and the core's nodes found again
  if (!zones_assigned) {
    zones.assign(zone, groupbit);
    zones_assigned = true;
  }
  if (!septa.empty() && !chambers_assigned) {
    assign_chambers();
    chambers_assigned = true;
  }
  post_force(vflag);
}


// The owned local index of every core node on this rank (-1: owned elsewhere). Through the atom
// map (O(n); it holds the owned copy of an ID when ghosts share it), else a scan of the owned atoms.
// Atoms of the group that are not in the chain are not part of the axis.
void FixVacuumMembrane::locate_core() {
  // Local indices change only where atoms are exchanged or sorted: at a neighbour-list build.
  if (located_builds == neighbor->ncalls && located_nlocal == atom->nlocal) return;
  located_builds = neighbor->ncalls;
  located_nlocal = atom->nlocal;
  const int n = (int)chain.size();
  core_local.assign(n, -1);
  const int *mask = atom->mask;
  if (atom->map_style) {
    for (int k = 0; k < n; ++k) {
      const int i = atom->map(chain[k]);
      if (i >= 0 && i < atom->nlocal && (mask[i] & core_bit)) core_local[k] = i;
    }
    return;
  }
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(mask[i] & core_bit)) continue;
    const int k = jamrod::chain_index(chain, atom->tag[i]);
    if (k >= 0) core_local[k] = i;
  }
}

// Positions and velocities of every core node on every rank (owners contribute, one sum; on
// one rank every node is its own: copied), this step's segments for the certificates' distances
// (the grid's bounds wait for the step's first grid query: update_grid) and the epoch.
void FixVacuumMembrane::gather_core() {
  locate_core();
  if (comm->nprocs == 1) copy_core();
  else reduce_core();
  if (grid_built) core_grid.move_nodes(&core_x[0]);
  grid_current = false;
  update_epoch();
}

// One rank: every core node is owned here (else it is lost).
void FixVacuumMembrane::copy_core() {
  const int n = (int)chain.size();
  double **x = atom->x, **v = atom->v;
  for (int k = 0; k < n; ++k) {
    const int i = core_local[k];
    if (i < 0) {
      core_lost(k, 0.0);
      continue;
    }
    const double *xi = x[i], *vi = v[i];
    double *xk = &core_x[3 * k], *vk = &core_v[3 * k];
    xk[0] = xi[0];
    xk[1] = xi[1];
    xk[2] = xi[2];
    vk[0] = vi[0];
    vk[1] = vi[1];
    vk[2] = vi[2];
  }
}

void FixVacuumMembrane::core_lost(int k, double owners) {
  char msg[256];
  snprintf(msg, sizeof(msg), JAMROD_STATUS_FAILED "%s: core atom ID %d is %s", STYLE, chain[k],
           owners == 0.0 ? "lost (the membrane's axis is broken)" : "owned twice");
  error->all(FLERR, msg);
}

// Several ranks: each node's owner contributes its position, velocity and a count of 1; one sum.
void FixVacuumMembrane::reduce_core() {
  const int n = (int)chain.size();
  std::vector<double> &mine = gather_mine, &all = gather_all;  // reused every step
  mine.assign(7 * n, 0.0);
  all.resize(7 * n);
  for (int k = 0; k < n; ++k) {
    const int i = core_local[k];
    if (i < 0) continue;
    for (int m = 0; m < 3; ++m) {
      mine[3 * k + m] = atom->x[i][m];
      mine[3 * n + 3 * k + m] = atom->v[i][m];
    }
    mine[6 * n + k] = 1.0;
  }
  MPI_Allreduce(&mine[0], &all[0], 7 * n, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < n; ++k)
    if (all[6 * n + k] != 1.0) core_lost(k, all[6 * n + k]);
  std::copy(all.begin(), all.begin() + 3 * n, core_x.begin());
  std::copy(all.begin() + 3 * n, all.begin() + 6 * n, core_v.begin());
}

// The grid at this step's core_x, before the step's first grid query: refreshed, and binned
// again once the polyline has drifted by more than the margin; grid_within is the reach exact
// for this drift (segment_grid.h, refresh()).
void FixVacuumMembrane::update_grid() {
  const double margin = GRID_MARGIN * radius_m, guard = GRID_GUARD * radius_m;
  double drift = grid_built ? core_grid.refresh(&core_x[0]) : 0.0;
  if (!grid_built || drift > margin - guard) {
    core_grid.build(&core_x[0], (int)chain.size(), radius_m + margin);
    grid_built = true;
    drift = 0.0;
  }
  grid_within = radius_m + margin - drift - guard;  // >= radius_m; exact: within + drift < reach
  grid_current = true;
}

// A new epoch (every certificate void) once a core node is delta/4 from the epoch's snapshot.
void FixVacuumMembrane::update_epoch() {
  cert_skin = CERT_SKIN * radius_m;
  const double lim2 = 0.0625 * cert_skin * cert_skin;
  bool renew = epoch_x.size() != core_x.size();
  for (size_t j = 0; !renew && j < core_x.size(); j += 3) {
    const double dx = core_x[j] - epoch_x[j], dy = core_x[j + 1] - epoch_x[j + 1], dz = core_x[j + 2] - epoch_x[j + 2];
    renew = dx * dx + dy * dy + dz * dz > lim2;
  }
  if (!renew) return;
  epoch_x = core_x;
  epoch += 1.0;
}

// Nearest segment of bead i (at p, ID tag) through its certificate when it holds (file
// comment), else through the grid (certify()). epoch_now and skin2 = (delta/2)^2 are the step's
// (arguments, so that the bead loop keeps them in registers). The certificate's segments are in
// ascending order: their first strict minimum is the scan's (ties to the lower index).
inline double FixVacuumMembrane::nearest_certified(int i, const double *p, int tag, double epoch_now, double skin2,
                                                   int &kbest, double &tbest) {
  const double *c = cert[i];
  if (c[CERT_EPOCH] == epoch_now && c[CERT_TAG] == (double)tag) {
    const double dx = p[0] - c[CERT_P], dy = p[1] - c[CERT_P + 1], dz = p[2] - c[CERT_P + 2];
    if (dx * dx + dy * dy + dz * dz <= skin2) return core_grid.nearest_of(p, c + CERT_K, (int)c[CERT_N], kbest, tbest);
  }
  return certify(i, kbest, tbest);
}

// Nearest segment of bead i through the grid, and its certificate when its nearest segments are
// few and within the grid's reach (else none: the grid again next step).
double FixVacuumMembrane::certify(int i, int &kbest, double &tbest) {
  double *c = cert[i];
  const double *p = atom->x[i];
  const double d2 = nearest_on_core(p, kbest, tbest);
  c[CERT_EPOCH] = -1.0;
  const double radius = std::sqrt(d2) + 2.0 * cert_skin;
  int ks[CERT_CAP];
  const int nc = radius <= grid_within ? core_grid.collect_within(p, radius, ks, CERT_CAP) : -1;
  if (nc > 0) {
    for (int j = 1; j < nc; ++j)  // ascending (nearest_of()'s tie rule); at most CERT_CAP, insertion
      for (int l = j; l > 0 && ks[l - 1] > ks[l]; --l) std::swap(ks[l - 1], ks[l]);
    c[CERT_EPOCH] = epoch;
    c[CERT_TAG] = atom->tag[i];
    for (int m = 0; m < 3; ++m) c[CERT_P + m] = p[m];
    c[CERT_N] = nc;
    for (int j = 0; j < nc; ++j) c[CERT_K + j] = ks[j];
  }
  return d2;
}

void FixVacuumMembrane::update_zone_levels() {
  zones.evaluate();
  if (zones.dynamic()) {
    zones.prematch();
    for (int i = 0; i < atom->nlocal; ++i)
      if (atom->mask[i] & groupbit) zone[i] = zones.zone_of(atom->x[i]);
  }
}

// Arc length of the current polyline at each node (cum[0] = 0 at the lowest-ID node).
void FixVacuumMembrane::arc_lengths() {
  const int n = (int)chain.size();
  core_s.assign(n, 0.0);
  for (int k = 0; k + 1 < n; ++k) {
    double e[3];
    jamrod::sub3(&core_x[3 * k + 3], &core_x[3 * k], e);
    core_s[k + 1] = core_s[k] + std::sqrt(jamrod::dot3(e, e));
  }
}

// Nearest point of the polyline to x: segment index, parameter t, squared distance.
// Through the grid of segments (segment_grid.h, exact within grid_within >= R_m); a bead
// farther than that from the axis (outside the membrane) falls back to the full scan.
double FixVacuumMembrane::nearest_on_core(const double *x, int &kbest, double &tbest) {
  if (!grid_current) update_grid();
  const double d2 = core_grid.nearest_within(x, grid_within, kbest, tbest);
  if (d2 >= 0.0) return d2;
  return jamrod::nearest_on_polyline(&core_x[0], (int)chain.size(), x, kbest, tbest);
}

// Chamber of every bead from its set-up arc coordinate sigma_0 (chamber c lies between septa
// c-1 and c). Its walls: the chamber's septa, moved out to the bead's own set-up surface
// (sigma_0 -+ r) where the packing straddles a septum (a septum draped over the beads it cuts),
// so no bead starts inside a septum.
void FixVacuumMembrane::assign_chambers() {
  gather_core();
  arc_lengths();
  const int ns = (int)septa.size();
  for (int i = 0; i < atom->nlocal; ++i) {
    septum_lo[i] = -BIG;
    septum_hi[i] = BIG;
    if (!(atom->mask[i] & groupbit)) continue;
    int k;
    double t;
    nearest_on_core(atom->x[i], k, t);
    const double sigma = core_s[k] + t * (core_s[k + 1] - core_s[k]);
    const double r = atom->radius[i];
    const int c = (int)(std::upper_bound(septa.begin(), septa.end(), sigma) - septa.begin());
    if (c > 0) septum_lo[i] = std::min(septa[c - 1], sigma - r);
    if (c < ns) septum_hi[i] = std::max(septa[c], sigma + r);
  }
}

// One step: the core's geometry on every rank, this step's levels, the forces on the
// owned beads (their reactions collected per core node), the reactions applied by the
// nodes' owners, and the pressure work.
void FixVacuumMembrane::post_force(int) {
  gather_core();
  update_zone_levels();
  if (!septa.empty()) arc_lengths();
  beads_local = press_beads();
  apply_core_reactions();
  account_pressure_work();
  outputs_summed = 0;
}

// Wall, pressure and septum forces on every owned bead; their reactions and each zone's
// sum of A g(s) go into core_f (3 n node forces, then one value per zone) for the reduction.
// Bead i (file comment): nearest point q of the core polyline, penetration s = d + r - R_m,
// pressure weight w(s), radial force F = w p A + max(0, kwall s + cwall ds/dt) inward,
// reaction F n on the segment's nodes by the lever rule; the septum walls along the axis.
// (The step's invariants are held in locals: the force stores could alias members.)
FixVacuumMembrane::BeadTally FixVacuumMembrane::press_beads() {
  std::fill(core_f.begin(), core_f.end(), 0.0);
  const int *mask = atom->mask, *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const bool publish = nearest_requested;
  if (publish) {
    NearestOfStep &ns = nearest_step;
    ns.k.resize(nlocal);
    ns.t.resize(nlocal);
    ns.d2.resize(nlocal);
    ns.d.resize(nlocal);
    ns.dx.resize(3 * nlocal);
    ns.step = update->ntimestep;
    ns.neigh_builds = neighbor->ncalls;
    ns.nlocal = nlocal;
    ns.x = atom->x;
    nearest_published = true;
  }
  int *pub_k = publish ? &nearest_step.k[0] : NULL;
  double *pub_t = publish ? &nearest_step.t[0] : NULL, *pub_d2 = publish ? &nearest_step.d2[0] : NULL;
  double *pub_d = publish ? &nearest_step.d[0] : NULL, *pub_dx = publish ? &nearest_step.dx[0] : NULL;
  level_now.resize(zones.size());
  for (int zz = 0; zz < zones.size(); ++zz) level_now[zz] = zones.level(zz);
  const double *level = &level_now[0], *cx = &core_x[0], *cv = &core_v[0], *radius = atom->radius;
  double **x = atom->x, **v = atom->v, **f = atom->f;
  double *cf = &core_f[0];
  double *geom = cf + 3 * chain.size();  // per-zone sum of A g(s), reduced with the reactions
  const double R_m = radius_m, H = band, W = fade, pmax = p_max, kw = kwall, cw = cwall;
  const double epoch_now = epoch, skin2 = 0.25 * cert_skin * cert_skin;
  const bool has_septa = !septa.empty();
  const int groupbit_ = groupbit;
  // the tally in locals too (registers: the force stores could alias a struct in memory)
  double confining = 0.0, touching = 0.0, wall_energy = 0.0, max_pen = -1e300, outer = 0.0, level_sum = 0.0,
         septum = 0.0, beads = 0.0;

  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit_)) continue;
    // Geometry: nearest point of the core polyline.
    const double *xi = x[i];
    int kbest;
    double tbest;
    const double d2best = nearest_certified(i, xi, tag[i], epoch_now, skin2, kbest, tbest);
    if (publish) {
      pub_k[i] = kbest;
      pub_t[i] = tbest;
      pub_d2[i] = d2best;
    }
    const double *a = cx + 3 * kbest;
    double dvec[3];
    offset_from_segment(xi, a, a + 3, tbest, dvec);
    const double d = std::sqrt(d2best);
    const double r = radius[i];
    const double s = d + r - R_m;
    if (publish) {
      pub_d[i] = d;
      for (int m = 0; m < 3; ++m) pub_dx[3 * i + m] = dvec[m];
    }

    // Pressure: this zone's level over the bead's projected disc, weighted by w(s).
    const int z = (int)zone[i];
    const double p = level[z] * pmax;
    const double area = M_PI * r * r;
    double g;
    const double w = pressure_weight(s, H, W, g);
    geom[z] += area * g;
    level_sum += level[z];
    beads += 1.0;
    max_pen = std::max(max_pen, s / r);
    outer = std::max(outer, d + r);
    if (has_septa) septum += septum_force(i, kbest, tbest, dvec);
    if (d <= 0.0) continue;  // on the axis: no direction (never reached with the radius check)

    // Wall: a penalty beyond R_m with its dashpot on the radial closing speed.
    double F = w * p * area;  // radial, inward on the bead (N)
    const double nrm[3] = {dvec[0] / d, dvec[1] / d, dvec[2] / d};
    if (s > 0.0) {
      const double *va = cv + 3 * kbest, *vb = va + 3, *vi = v[i], wa = 1.0 - tbest;
      const double dv[3] = {vi[0] - (wa * va[0] + tbest * vb[0]), vi[1] - (wa * va[1] + tbest * vb[1]),
                            vi[2] - (wa * va[2] + tbest * vb[2])};  // v - v_q (v_q: lever-rule blend)
      const double vrel = jamrod::dot3(dv, nrm);
      F += std::max(0.0, kw * s + cw * vrel);  // a membrane pushes, never pulls
      wall_energy += 0.5 * kw * s * s;
    }
    if (w > 0.0 || s > 0.0) touching += 1.0;
    if (F == 0.0) continue;

    // Reaction: -F n on the bead, F n on the segment's nodes by the lever rule.
    confining += F;
    push_apart(F, nrm, tbest, f[i], cf + 3 * kbest);
  }
  const BeadTally tally = {confining, touching, wall_energy, max_pen, outer, level_sum, septum, beads};
  return tally;
}

// The reactions summed over ranks (with the zones' A g sums) into core_f_total (on one rank the
// buffers are swapped: this rank's sums are the totals); each core node's owner adds its share.
void FixVacuumMembrane::apply_core_reactions() {
  std::vector<double> &total = core_f_total;  // reused every step
  if (comm->nprocs == 1) {
    total.swap(core_f);
    core_f.resize(total.size());  // zeroed by the next press_beads()
  } else {
    total.resize(core_f.size());
    MPI_Allreduce(&core_f[0], &total[0], (int)core_f.size(), MPI_DOUBLE, MPI_SUM, world);
  }
  double **f = atom->f;
  for (int k = 0; k < (int)chain.size(); ++k) {  // this step's owners (gather_core)
    const int i = core_local[k];
    if (i < 0) continue;
    double *fi = f[i];
    const double *tk = &total[3 * k];
    fi[0] += tk[0];
    fi[1] += tk[1];
    fi[2] += tk[2];
  }
}

// Pressure work: dW = -p dG per zone, trapezoid in p (exact for constant levels).
void FixVacuumMembrane::account_pressure_work() {
  const int n = (int)chain.size();
  for (int zz = 0; zz < zones.size(); ++zz) {
    const double G = core_f_total[3 * n + zz], pz = zones.level(zz) * p_max;
    if (have_prev) work -= 0.5 * (pz + zone_p_prev[zz]) * (G - zone_geom_prev[zz]);
    zone_geom_prev[zz] = G;
    zone_p_prev[zz] = pz;
  }
  have_prev = true;
}

// Axial septum wall on bead i (nearest point: segment k at t; dvec = x - q): penetration
// past its chamber's wall along the segment's tangent u, force kwall s + cwall (closing speed)
// along u on the bead; on the segment's nodes the reaction -F u by the lever rule plus the
// couple -dvec x F u as a pair of opposite forces normal to the segment (the septum is a disc
// fixed to the core: a push at its rim bends the core), so force and torque balance exactly.
// Returns |F| (N).
double FixVacuumMembrane::septum_force(int i, int k, double t, const double *dvec) {
  double e[3];
  jamrod::sub3(&core_x[3 * k + 3], &core_x[3 * k], e);
  const double len2 = jamrod::dot3(e, e);
  if (len2 <= 0.0) return 0.0;
  const double len = std::sqrt(len2);
  const double sigma = core_s[k] + t * len;
  const double r = atom->radius[i];
  double sign = 0.0, s = 0.0;  // sign: +1 pushes toward the tip (+u), -1 toward the base
  if (sigma - r < septum_lo[i]) {
    s = septum_lo[i] - (sigma - r);
    sign = 1.0;
  } else if (sigma + r > septum_hi[i]) {
    s = sigma + r - septum_hi[i];
    sign = -1.0;
  }
  if (sign == 0.0) return 0.0;
  double u[3], vq[3], dv[3];
  for (int m = 0; m < 3; ++m) u[m] = e[m] / len;
  jamrod::blend3(&core_v[3 * k], &core_v[3 * k + 3], t, vq);
  jamrod::sub3(atom->v[i], vq, dv);
  const double vrel = jamrod::dot3(dv, u);
  const double F = std::max(0.0, kwall * s - sign * cwall * vrel);  // closing speed -sign vrel; never pulls
  if (F == 0.0) return 0.0;
  double fb[3], M[3], g[3];
  for (int m = 0; m < 3; ++m) fb[m] = sign * F * u[m];
  // couple the core must take: M = -(dvec x fb); as forces -g on a, +g on b: g = M x e / |e|^2
  jamrod::cross3(dvec, fb, M);
  for (int m = 0; m < 3; ++m) M[m] = -M[m];
  jamrod::cross3(M, e, g);
  for (int m = 0; m < 3; ++m) g[m] /= len2;
  double **f = atom->f;
  for (int m = 0; m < 3; ++m) {
    f[i][m] += fb[m];
    core_f[3 * k + m] += -(1.0 - t) * fb[m] - g[m];
    core_f[3 * k + 3 + m] += -t * fb[m] + g[m];
  }
  return F;
}

double FixVacuumMembrane::compute_scalar() { return work; }

// 0: work; 1: confining force; 2: beads touching; 3: wall energy; 4: max s/r; 5: outer radius; 6: mean level;
// 7: septum force.
double FixVacuumMembrane::compute_vector(int n) {
  if (n == 0) return work;
  if (!outputs_summed) {
    const BeadTally &t = beads_local;
    double sums[5] = {t.confining_force, t.touching, t.wall_energy, t.level_sum, t.septum_force}, out[5];
    MPI_Allreduce(sums, out, 5, MPI_DOUBLE, MPI_SUM, world);
    double cnt = t.beads, cnt_all = 0.0;
    MPI_Allreduce(&cnt, &cnt_all, 1, MPI_DOUBLE, MPI_SUM, world);
    double mx[2] = {t.max_penetration, t.outer_radius}, mxo[2];
    MPI_Allreduce(mx, mxo, 2, MPI_DOUBLE, MPI_MAX, world);
    outputs.confining_force = out[0];
    outputs.touching = out[1];
    outputs.wall_energy = out[2];
    outputs.max_penetration = cnt_all > 0.0 ? mxo[0] : 0.0;
    outputs.outer_radius = mxo[1];
    outputs.mean_level = cnt_all > 0.0 ? out[3] / cnt_all : 0.0;
    outputs.septum_force = out[4];
    outputs_summed = 1;
  }
  switch (n) {
    case 1: return outputs.confining_force;
    case 2: return outputs.touching;
    case 3: return outputs.wall_energy;
    case 4: return outputs.max_penetration;
    case 5: return outputs.outer_radius;
    case 6: return outputs.mean_level;
    default: return outputs.septum_force;
  }
}

void FixVacuumMembrane::grow_arrays(int nmax) {
  memory->grow(cert, nmax, CERT_SIZE, "vacuum/membrane:cert");
  for (; cert_nmax < nmax; ++cert_nmax) cert[cert_nmax][CERT_EPOCH] = -1.0;  // no certificate
  memory->grow(zone, nmax, "vacuum/membrane:zone");
  memory->grow(septum_lo, nmax, "vacuum/membrane:septum_lo");
  memory->grow(septum_hi, nmax, "vacuum/membrane:septum_hi");
}

void FixVacuumMembrane::copy_arrays(int i, int j, int) {
  for (int m = 0; m < CERT_SIZE; ++m) cert[j][m] = cert[i][m];
  zone[j] = zone[i];
  septum_lo[j] = septum_lo[i];
  septum_hi[j] = septum_hi[i];
}

int FixVacuumMembrane::pack_exchange(int i, double *buf) {
  buf[0] = zone[i];
  buf[1] = septum_lo[i];
  buf[2] = septum_hi[i];
  return 3;
}

int FixVacuumMembrane::unpack_exchange(int nlocal, double *buf) {
  cert[nlocal][CERT_EPOCH] = -1.0;  // certificates stay behind: a migrated bead queries the grid
  zone[nlocal] = buf[0];
  septum_lo[nlocal] = buf[1];
  septum_hi[nlocal] = buf[2];
  return 3;
}

double FixVacuumMembrane::memory_usage() { return (3.0 + CERT_SIZE) * atom->nmax * sizeof(double); }

// Restart files: `tag static` zones and the chambers are decided once, at the first setup, from
// where the beads are then; a resumed run keeps them. The pressure work goes on from its value,
// with the previous step's per-zone sums and pressures (the setup's post_force then adds
// nothing: the same positions give the same sums). Global: [0] zones assigned, [1] chambers
// assigned, [2] have_prev, [3] work, [4] zone count Z, then Z sums and Z pressures.
void FixVacuumMembrane::write_restart(FILE *fp) {
  const int nz = zones.size();
  std::vector<double> state;
  state.push_back(zones_assigned ? 1.0 : 0.0);
  state.push_back(chambers_assigned ? 1.0 : 0.0);
  state.push_back(have_prev ? 1.0 : 0.0);
  state.push_back(work);
  state.push_back(nz);
  state.insert(state.end(), zone_geom_prev.begin(), zone_geom_prev.end());
  state.insert(state.end(), zone_p_prev.begin(), zone_p_prev.end());
  if (comm->me == 0) {
    const int size = (int)(state.size() * sizeof(double));
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(&state[0], sizeof(double), state.size(), fp);
  }
}

void FixVacuumMembrane::restart(char *buf) {
  double head[5];
  memcpy(head, buf, sizeof(head));
  const int nz = static_cast<int>(head[4]);
  if (nz != zones.size()) {
    char msg[200];
    snprintf(msg, sizeof(msg), "Fix vacuum/membrane: the restart file has %d level zones, the fix %d: "
             "resume with the deck's own region/level keywords", nz, zones.size());
    error->all(FLERR, msg);
  }
  zones_assigned = head[0] != 0.0;
  chambers_assigned = head[1] != 0.0;
  have_prev = head[2] != 0.0;
  work = head[3];
  zone_geom_prev.resize(nz);
  zone_p_prev.resize(nz);
  if (nz > 0) {
    memcpy(&zone_geom_prev[0], buf + sizeof(head), nz * sizeof(double));
    memcpy(&zone_p_prev[0], buf + sizeof(head) + nz * sizeof(double), nz * sizeof(double));
  }
}

int FixVacuumMembrane::pack_restart(int i, double *buf) {
  buf[0] = 4;  // values of this fix, the count included (LIGGGHTS skips by it)
  buf[1] = zone[i];
  buf[2] = septum_lo[i];
  buf[3] = septum_hi[i];
  return 4;
}

void FixVacuumMembrane::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  int m = 0;
  for (int k = 0; k < nth; ++k) m += static_cast<int>(extra[nlocal][m]);
  cert[nlocal][CERT_EPOCH] = -1.0;
  zone[nlocal] = extra[nlocal][m + 1];
  septum_lo[nlocal] = extra[nlocal][m + 2];
  septum_hi[nlocal] = extra[nlocal][m + 3];
}

int FixVacuumMembrane::size_restart(int) { return 4; }

int FixVacuumMembrane::maxsize_restart() { return 4; }
