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
   every rank each step (CoreChain, chain_gather.h: one MPI_Allreduce of 7 n doubles;
   each rank finds its own nodes through the atom map); each rank computes the forces of its owned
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
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_args.h"
#include "fix_common.h"
#include "force.h"
#include "group.h"
#include "neighbor.h"
#include "restart_blob.h"
#include "timestep_check.h"
#include "update.h"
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
// A new bead: zone 0, no chamber walls, no certificate (epoch -1 is never current).
const double NO_TAGS[3] = {0.0, -BIG, BIG};
const double NO_CERTIFICATE[12] = {-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
const int RESTART_VERSION = 1;  // see write_restart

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
      chambers_assigned(false), tags(lmp, "tags", TAG_SIZE, NO_TAGS, true, false), core(lmp, STYLE, "the membrane's axis"),
      grid_built(false), grid_current(false), grid_within(0.0), nearest_requested(false), nearest_published(false),
      certificates(lmp, "certificates", CERT_SIZE, NO_CERTIFICATE, false, false), cert(NULL), cert_skin(0.0),
      epoch(0.0),
      have_prev(false), work(0.0), outputs_summed(0) {
  parse(narg, arg);
  if (core_group == igroup)
    error->all(FLERR, "Fix vacuum/membrane: the bead group and the core group must differ");
  if (!atom->sphere_flag) error->all(FLERR, "Fix vacuum/membrane: needs atom_style sphere");
  if (domain->dimension != 3) error->all(FLERR, "Fix vacuum/membrane: the membrane is a 3-D tube (dimension 3)");

  zone_geom_prev.assign(zones.size(), 0.0);
  zone_p_prev.assign(zones.size(), 0.0);
  const int extensive[8] = {1, 1, 1, 1, 0, 0, 0, 1};
  jamrod::set_global_outputs(this, 1, 8, extensive);
  restart_global = 1;  // the work's state; the per-bead tags: their fix property/atom
  const BeadTally none = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  beads_local = none;
  const Outputs zero = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  outputs = zero;
}

void FixVacuumMembrane::parse(int narg, char **arg) {
  jamrod::FixArgs args(lmp, STYLE, narg, arg);
  while (args.more()) {
    if (const int used = zones.parse(narg, arg, args.position())) {  // level, region REG level V, tag
      args.skip(used);
    } else if (args.is("septum")) {
      args.skip(parse_septa(narg, arg, args.position()));
    } else if (args.is("core")) {
      core_group = args.group_index("core");
      core_name = group->names[core_group];
      core_bit = group->bitmask[core_group];
    } else if (args.is("radius")) {
      radius_m = args.positive("m");
    } else if (args.is("pressure")) {
      p_max = args.non_negative("Pa");
    } else if (args.is("kwall")) {
      kwall = args.positive("N/m");
    } else if (args.is("cwall")) {
      cwall = args.non_negative("N s/m");
    } else if (args.is("band")) {
      band = args.non_negative("m");
      band_given = true;
    } else if (args.is("fade")) {
      fade = args.positive("m");
      fade_given = true;
    } else {
      args.unknown("core, radius, pressure, level, region, kwall, cwall, band, fade, tag, septum");
    }
  }
  args.require(core_group >= 0, "core", "group of the core chain");
  args.require(radius_m >= 0.0, "radius", "membrane radius R_m, m");
  args.require(p_max >= 0.0, "pressure", "vacuum pressure at level 1, Pa");
  args.require(zones.has_default(), "level", "default vacuum level, 0..1");
  args.require(kwall >= 0.0, "kwall", "membrane radial stiffness, N/m");
}

// septum S1 [S2 ...] at arg[iarg]: arc positions (m), positive and increasing, up to the next
// keyword (the first word that is not a number). Returns the words used.
int FixVacuumMembrane::parse_septa(int narg, char **arg, int iarg) {
  char msg[512];
  int used = 0;
  for (int j = iarg + 1; j < narg; ++j) {
    char *end = NULL;
    const double S = strtod(arg[j], &end);
    if (end == arg[j] || *end != '\0') break;  // the next keyword
    if (!(S > 0.0) || (!septa.empty() && S <= septa.back())) {
      snprintf(msg, sizeof(msg), "%s: keyword 'septum' positions must be > 0 and increasing (m), got %s", STYLE,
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
  return 1 + used;
}

int FixVacuumMembrane::setmask() { return POST_FORCE; }

void FixVacuumMembrane::post_create() { jamrod::PerAtomState::attach(this, &tags, &certificates); }

void FixVacuumMembrane::pre_delete(bool unfixflag) { jamrod::PerAtomState::detach(unfixflag, &tags, &certificates); }

void FixVacuumMembrane::init() {
  if (force->newton_pair)
    error->all(FLERR, "Fix vacuum/membrane: needs 'newton off' (it adds forces to owned atoms only)");
  if (!atom->tag_enable) error->all(FLERR, "Fix vacuum/membrane: atoms need IDs (atom_modify id yes)");
  if (domain->xperiodic || domain->yperiodic || domain->zperiodic)
    error->all(FLERR, "Fix vacuum/membrane: needs a non-periodic box (the core polyline is not unwrapped)");
  core_group = core.find_group(core_name.c_str());
  core_bit = group->bitmask[core_group];
  zones.init();
  if (core.empty()) build_chain();
  check_geometry();
}

// The core group's chain (atom IDs ascending: the chain order of fix chain/kelvinvoigt); the
// bead and core groups must not share atoms.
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
  core.build(core_bit, core_name.c_str(), 2);
  core_f.assign(3 * core.size() + zones.size(), 0.0);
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
  grid_built = false;  // atoms may have been moved between runs
  epoch_x.clear();     // and every certificate is void
  core.relocate();     // and the core's nodes found again
  if (!zones_assigned) {
    assign_zones();
    zones_assigned = true;
  }
  if (!septa.empty() && !chambers_assigned) {
    assign_chambers();
    chambers_assigned = true;
  }
  post_force(vflag);
}

// `tag static`: each owned bead's zone from where it is at the first set-up (other atoms: 0).
void FixVacuumMembrane::assign_zones() {
  double **t = tags.array();
  for (int i = 0; i < atom->nlocal; ++i)
    t[i][TAG_ZONE] = (atom->mask[i] & groupbit) ? zones.zone_of(atom->x[i]) : 0;
}

// The core's positions and velocities on every rank (CoreChain), this step's segments for the
// certificates' distances (the grid's bounds wait for the step's first grid query: update_grid)
// and the epoch.
void FixVacuumMembrane::gather_core() {
  core.gather(false);
  if (grid_built) core_grid.move_nodes(&core.x[0]);
  grid_current = false;
  update_epoch();
}

// The grid at this step's core.x, before the step's first grid query: refreshed, and binned
// again once the polyline has drifted by more than the margin; grid_within is the reach exact
// for this drift (segment_grid.h, refresh()).
void FixVacuumMembrane::update_grid() {
  const double margin = GRID_MARGIN * radius_m, guard = GRID_GUARD * radius_m;
  double drift = grid_built ? core_grid.refresh(&core.x[0]) : 0.0;
  if (!grid_built || drift > margin - guard) {
    core_grid.build(&core.x[0], core.size(), radius_m + margin);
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
  bool renew = epoch_x.size() != core.x.size();
  for (size_t j = 0; !renew && j < core.x.size(); j += 3) {
    const double dx = core.x[j] - epoch_x[j], dy = core.x[j + 1] - epoch_x[j + 1], dz = core.x[j + 2] - epoch_x[j + 2];
    renew = dx * dx + dy * dy + dz * dz > lim2;
  }
  if (!renew) return;
  epoch_x = core.x;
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
      if (atom->mask[i] & groupbit) tags.array()[i][TAG_ZONE] = zones.zone_of(atom->x[i]);
  }
}

// Arc length of the current polyline at each node (cum[0] = 0 at the lowest-ID node).
void FixVacuumMembrane::arc_lengths() {
  const int n = core.size();
  core_s.assign(n, 0.0);
  for (int k = 0; k + 1 < n; ++k) {
    double e[3];
    jamrod::sub3(&core.x[3 * k + 3], &core.x[3 * k], e);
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
  return jamrod::nearest_on_polyline(&core.x[0], core.size(), x, kbest, tbest);
}

// Chamber of every bead from its set-up arc coordinate sigma_0 (chamber c lies between septa
// c-1 and c). Its walls: the chamber's septa, moved out to the bead's own set-up surface
// (sigma_0 -+ r) where the packing straddles a septum (a septum draped over the beads it cuts),
// so no bead starts inside a septum.
void FixVacuumMembrane::assign_chambers() {
  gather_core();
  arc_lengths();
  const int ns = (int)septa.size();
  double **t = tags.array();
  for (int i = 0; i < atom->nlocal; ++i) {
    double *septum_lo = &t[i][TAG_SEPTUM_LO], *septum_hi = &t[i][TAG_SEPTUM_HI];
    *septum_lo = -BIG;
    *septum_hi = BIG;
    if (!(atom->mask[i] & groupbit)) continue;
    int k;
    double t;
    nearest_on_core(atom->x[i], k, t);
    const double sigma = core_s[k] + t * (core_s[k + 1] - core_s[k]);
    const double r = atom->radius[i];
    const int c = (int)(std::upper_bound(septa.begin(), septa.end(), sigma) - septa.begin());
    if (c > 0) *septum_lo = std::min(septa[c - 1], sigma - r);
    if (c < ns) *septum_hi = std::max(septa[c], sigma + r);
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

// The step's invariants of the bead loop, in locals the compiler keeps in registers (the force
// stores could alias members).
struct FixVacuumMembrane::StepData {
  double **x, **v, **f, **tag_rows;
  const int *tag;
  const double *radius, *level, *cx, *cv;
  double *cf, *geom;  // reactions per node (3 n), then per zone: sum A g(s)
  double R_m, H, W, pmax, kw, cw, epoch_now, skin2;
  bool has_septa;
  int *pub_k;  // the published nearest segments (NULL: not publishing)
  double *pub_t, *pub_d2, *pub_d, *pub_dx;
};

// The nearest segments of this evaluation go out stamped (nearest_segments.h).
void FixVacuumMembrane::start_publishing(int nlocal) {
  jamrod::NearestOfStep &ns = nearest_step;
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

// Wall, pressure and septum forces on every owned bead; their reactions and each zone's
// sum of A g(s) go into core_f (3 n node forces, then one value per zone) for the reduction.
FixVacuumMembrane::BeadTally FixVacuumMembrane::press_beads() {
  std::fill(core_f.begin(), core_f.end(), 0.0);
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const bool publish = nearest_requested;
  if (publish) start_publishing(nlocal);
  level_now.resize(zones.size());
  for (int zz = 0; zz < zones.size(); ++zz) level_now[zz] = zones.level(zz);
  cert = certificates.array();
  jamrod::NearestOfStep &ns = nearest_step;
  const StepData sd = {atom->x, atom->v, atom->f, tags.array(), atom->tag, atom->radius, &level_now[0],
                       &core.x[0], &core.v[0], &core_f[0], &core_f[0] + 3 * core.size(), radius_m, band, fade,
                       p_max, kwall, cwall, epoch, 0.25 * cert_skin * cert_skin, !septa.empty(),
                       publish ? ns.k.data() : NULL, publish ? ns.t.data() : NULL, publish ? ns.d2.data() : NULL,
                       publish ? ns.d.data() : NULL, publish ? ns.dx.data() : NULL};
  BeadTally tally = {0.0, 0.0, 0.0, -1e300, 0.0, 0.0, 0.0, 0.0};
  const int groupbit_ = groupbit;
  for (int i = 0; i < nlocal; ++i)
    if (mask[i] & groupbit_) press_bead(i, sd, tally);
  return tally;
}

// Bead i (file comment): nearest point q of the core polyline, penetration s = d + r - R_m,
// pressure weight w(s), radial force F = w p A + max(0, kwall s + cwall ds/dt) inward,
// reaction F n on the segment's nodes by the lever rule; the septum walls along the axis.
JAMROD_KERNEL void FixVacuumMembrane::press_bead(int i, const StepData &sd, BeadTally &tally) {
  // Geometry: nearest point of the core polyline.
  const double *xi = sd.x[i];
  int kbest;
  double tbest;
  const double d2best = nearest_certified(i, xi, sd.tag[i], sd.epoch_now, sd.skin2, kbest, tbest);
  const double *a = sd.cx + 3 * kbest;
  double dvec[3];
  offset_from_segment(xi, a, a + 3, tbest, dvec);
  const double d = std::sqrt(d2best);
  const double r = sd.radius[i];
  const double s = d + r - sd.R_m;
  if (sd.pub_k) {
    sd.pub_k[i] = kbest;
    sd.pub_t[i] = tbest;
    sd.pub_d2[i] = d2best;
    sd.pub_d[i] = d;
    for (int m = 0; m < 3; ++m) sd.pub_dx[3 * i + m] = dvec[m];
  }

  // Pressure: this zone's level over the bead's projected disc, weighted by w(s).
  const int z = (int)sd.tag_rows[i][TAG_ZONE];
  const double p = sd.level[z] * sd.pmax;
  const double area = M_PI * r * r;
  double g;
  const double w = pressure_weight(s, sd.H, sd.W, g);
  sd.geom[z] += area * g;
  tally.level_sum += sd.level[z];
  tally.beads += 1.0;
  tally.max_penetration = std::max(tally.max_penetration, s / r);
  tally.outer_radius = std::max(tally.outer_radius, d + r);
  if (sd.has_septa) tally.septum_force += septum_force(i, kbest, tbest, dvec);
  if (d <= 0.0) return;  // on the axis: no direction (never reached with the radius check)

  // Wall: a penalty beyond R_m with its dashpot on the radial closing speed.
  double F = w * p * area;  // radial, inward on the bead (N)
  const double nrm[3] = {dvec[0] / d, dvec[1] / d, dvec[2] / d};
  if (s > 0.0) {
    const double *va = sd.cv + 3 * kbest, *vb = va + 3, *vi = sd.v[i], wa = 1.0 - tbest;
    const double dv[3] = {vi[0] - (wa * va[0] + tbest * vb[0]), vi[1] - (wa * va[1] + tbest * vb[1]),
                          vi[2] - (wa * va[2] + tbest * vb[2])};  // v - v_q (v_q: lever-rule blend)
    const double vrel = jamrod::dot3(dv, nrm);
    F += std::max(0.0, sd.kw * s + sd.cw * vrel);  // a membrane pushes, never pulls
    tally.wall_energy += 0.5 * sd.kw * s * s;
  }
  if (w > 0.0 || s > 0.0) tally.touching += 1.0;
  if (F == 0.0) return;

  // Reaction: -F n on the bead, F n on the segment's nodes by the lever rule.
  tally.confining_force += F;
  push_apart(F, nrm, tbest, sd.f[i], sd.cf + 3 * kbest);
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
  for (int k = 0; k < core.size(); ++k) {  // this step's owners (gather_core)
    const int i = core.local[k];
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
  const int n = core.size();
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
  jamrod::sub3(&core.x[3 * k + 3], &core.x[3 * k], e);
  const double len2 = jamrod::dot3(e, e);
  if (len2 <= 0.0) return 0.0;
  const double len = std::sqrt(len2);
  const double sigma = core_s[k] + t * len;
  const double r = atom->radius[i];
  const double septum_lo = tags.array()[i][TAG_SEPTUM_LO], septum_hi = tags.array()[i][TAG_SEPTUM_HI];
  double sign = 0.0, s = 0.0;  // sign: +1 pushes toward the tip (+u), -1 toward the base
  if (sigma - r < septum_lo) {
    s = septum_lo - (sigma - r);
    sign = 1.0;
  } else if (sigma + r > septum_hi) {
    s = sigma + r - septum_hi;
    sign = -1.0;
  }
  if (sign == 0.0) return 0.0;
  double u[3], vq[3], dv[3];
  for (int m = 0; m < 3; ++m) u[m] = e[m] / len;
  jamrod::blend3(&core.v[3 * k], &core.v[3 * k + 3], t, vq);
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

// Restart files: `tag static` zones and the chambers are decided once, at the first setup, from
// where the beads are then; a resumed run keeps them (per bead: the fix property/atom "ID_tags").
// The pressure work goes on from its value, with the previous step's per-zone sums and pressures
// (the setup's post_force then adds nothing: the same positions give the same sums). Global blob:
// zones assigned, chambers assigned, have_prev, work, then Z sums and Z pressures (Z zones).
void FixVacuumMembrane::write_restart(FILE *fp) {
  jamrod::RestartWriter blob(RESTART_VERSION);
  blob.add(zones_assigned ? 1.0 : 0.0);
  blob.add(chambers_assigned ? 1.0 : 0.0);
  blob.add(have_prev ? 1.0 : 0.0);
  blob.add(work);
  blob.add(zone_geom_prev);
  blob.add(zone_p_prev);
  blob.write(fp, comm->me);
}

void FixVacuumMembrane::restart(char *buf) {
  jamrod::RestartReader blob(error, STYLE, buf, RESTART_VERSION, -1);
  const int nz = zones.size();
  if (blob.count() != 4 + 2 * nz) {
    char msg[320];
    snprintf(msg, sizeof(msg), "%s: the restart file has %d level zones, the fix %d: resume with the deck's own "
             "region/level keywords", STYLE, (blob.count() - 4) / 2, nz);
    error->all(FLERR, msg);
  }
  zones_assigned = blob.next_flag();
  chambers_assigned = blob.next_flag();
  have_prev = blob.next_flag();
  work = blob.next();
  for (int z = 0; z < nz; ++z) zone_geom_prev[z] = blob.next();
  for (int z = 0; z < nz; ++z) zone_p_prev[z] = blob.next();
}
