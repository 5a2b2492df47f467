/* fix vacuum/membrane: a vacuum-pressed membrane around the bead sleeve.

   fix ID group vacuum/membrane core CORE_GROUP radius R_m pressure P_MAX level V
       [region REG level V]... [kwall K] [cwall C] [band H] [fade W] [tag static|dynamic]
       [septum S1 [S2 ...]]

   Design. The membrane is a tube of radius R_m (m) around the CURRENT core
   centreline: the polyline through CORE_GROUP's atoms in atom-ID order (the
   chain of fix chain/kelvinvoigt), with hemispherical caps at base and tip (the
   offset surface of the polyline), so it bends with the segment. For a bead of
   the group (radius r) at distance d from the nearest point q of the polyline
   (segment a-b, q = (1-t) a + t b), its penetration is s = d + r - R_m and
   n = (x - q)/d points away from the axis. Two radial forces push it inward:
     wall      F_w = kwall s + cwall ds/dt       for s > 0   (the membrane's radial
               stiffness, N/m; damping N s/m; never pulls)
     pressure  F_p = w(s) p A,  p = v p_max (Pa), A = pi r^2,
               w = 1 for s >= -H, falling linearly to 0 at s = -(H + W).
   A (exposed area) is the bead's projected disc: a membrane draped over a dense
   outer layer of beads carries 2 sqrt(3) r^2 = 1.10 pi r^2 per bead (hexagonal
   monolayer), so pi r^2 is its share of the membrane to 10 %, and unlike a
   Voronoi share it does not jump when a neighbour leaves the membrane. H (band,
   m, default r/2) is how deep the flexible membrane drapes between outer beads:
   a bead whose outer surface is within H of R_m is in the outer layer and
   touched; the fade W (m, default H/4) keeps the force continuous (no chatter).
   Every force on a bead has its reaction on the nearest segment's nodes, split
   by the lever rule ((1-t) on a, t on b): the membrane is attached to the core.
   Total force and torque of the pair bead/segment balance exactly (the force
   is along x - q and the split acts at q), so the membrane adds no net force to
   the segment; with cwall = 0 the forces derive from a potential of the
   distance to the polyline (conservative for constant levels).

   Chambers (septum S1 [S2 ...], arc positions in m along the core from its lowest-ID node,
   increasing): discs fixed to the core that split the sleeve into separately evacuated
   chambers. A bead's arc coordinate sigma is the arc length of its nearest point q on the
   current polyline; at the first setup each bead joins the chamber holding its sigma, whose
   septa become its axial walls (moved out to the bead's own set-up surface sigma -+ r where the
   packing straddles a septum: a septum draped over the beads it cuts). Past a wall by
   s = (sigma + r) - S_hi (or S_lo - (sigma - r)) the bead feels kwall s + cwall (closing
   speed) along the segment's tangent, never pulling; the reaction goes on the segment's nodes
   by the lever rule plus the couple of the push at the septum's rim (two opposite forces
   normal to the segment), so force and torque of bead + core balance exactly. (Not an exact
   potential: sigma's dependence on the earlier segments' lengths is left out, as if the core
   were inextensible; its bonds are stiff.)

   Levels as fix vacuum/contact: a number in [0,1] or v_name (equal-style
   variable, range-checked every step); `region REG level V` sets the level of
   the beads in REG (the last matching region wins; tag static: decided at the
   first setup, dynamic: every step).

   Global scalar: pressure work done so far (J). Vector: [1] pressure work (J),
   [2] confining force sum_i |F_w + F_p| (N), [3] beads on the membrane (w > 0),
   [4] wall elastic energy sum kwall s^2 / 2 (J), [5] largest s / r over beads,
   [6] largest (d + r) over beads (m, the sleeve's outer radius), [7] mean level,
   [8] septum force sum_i |F_septum| (N).
   Needs 3-D, newton off, ghost velocities not required (core state is gathered).
*/
#ifdef FIX_CLASS

FixStyle(vacuum/membrane,FixVacuumMembrane)

#else

#ifndef LMP_FIX_VACUUM_MEMBRANE_H
#define LMP_FIX_VACUUM_MEMBRANE_H

#include <string>
#include <vector>

#include "fix.h"
#include "segment_grid.h"
#include "vacuum_zones.h"

namespace LAMMPS_NS {

class FixVacuumMembrane : public Fix {
 public:
  FixVacuumMembrane(class LAMMPS *, int, char **);
  ~FixVacuumMembrane();
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  double compute_scalar();
  double compute_vector(int);

  void grow_arrays(int);
  void copy_arrays(int, int, int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  double memory_usage();
  // restart files carry the static tags (zone, chamber walls) and the pressure work's state
  void write_restart(FILE *);
  void restart(char *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int);
  int maxsize_restart();

  // Each bead's nearest core segment of this fix's latest force evaluation, for fix core/contact
  // (same query on the same beads and polyline): per local atom index, set for the atoms of this
  // fix's group. Local indices hold only within one force evaluation (atoms migrate and are
  // sorted at re-neighbouring), so a reader checks the stamp (valid_for) and runs after this fix
  // in the same evaluation (fix core/contact checks the fix order at init).
  struct NearestOfStep {
    std::vector<int> k;                   // segment (nodes k, k + 1 of the chain)
    std::vector<double> t, d2, d;         // parameter on it, squared distance (m^2), distance (m)
    std::vector<double> dx;               // x - q, the bead's offset from its nearest point (3 per atom, m)
    long long step, neigh_builds;         // update->ntimestep, neighbor->ncalls when published
    int nlocal;
    const void *x;                        // atom->x when published
    bool valid_for(long long step_, long long builds_, int nlocal_, const void *x_) const {
      return step == step_ && neigh_builds == builds_ && nlocal == nlocal_ && x == x_;
    }
  };
  // Starts publishing (called by a reader at its init); the result, or NULL before the first evaluation.
  void request_nearest() { nearest_requested = true; }
  const NearestOfStep *nearest_of_step() const { return nearest_published ? &nearest_step : NULL; }
  int core_group_index() const { return core_group; }

 protected:
  std::string core_name;
  int core_group, core_bit;
  double radius_m, p_max, kwall, cwall, band, fade;
  bool band_given, fade_given;
  jamrod::VacuumZones zones;  // levels: default, per region, constants or variables
  bool zones_assigned;
  double *zone;  // per-atom zone (double: travels in exchange buffers)

  // chambers: septa at fixed arc positions along the core (m from the lowest-ID node)
  std::vector<double> septa;
  double *septum_lo, *septum_hi;  // per-atom chamber walls (arc positions, m; +-1e300: none)
  bool chambers_assigned;
  std::vector<double> core_s;     // arc length of the current polyline at each node

  std::vector<int> chain;                    // core atom IDs, ascending
  std::vector<double> core_x, core_v, core_f;
  std::vector<int> core_local;               // per core node: its owned local index on this rank, or -1
  long long located_builds;                  // neighbor->ncalls when core_local was found (-1: to find)
  int located_nlocal;                        // atom->nlocal then
  jamrod::SegmentGrid core_grid;             // nearest-segment search over core_x (binned with a margin)
  bool grid_built;                           // binned since the last setup
  bool grid_current;                         // refreshed to this step's core_x (update_grid)
  double grid_within;                        // this step's exact query reach (m, >= radius_m)
  bool nearest_requested, nearest_published;
  NearestOfStep nearest_step;

  // Per-bead certificates of the nearest segment (file comment of the .cpp): the segments within
  // d* + 2 skin of the bead when certified, valid while the bead stays within skin/2 of where it
  // was and the core's nodes within skin/4 of the epoch's snapshot. Not sent with migrating atoms.
  enum { CERT_EPOCH = 0, CERT_TAG, CERT_P, CERT_N = CERT_P + 3, CERT_K, CERT_CAP = 6, CERT_SIZE = CERT_K + CERT_CAP };
  double **cert;                   // per atom: CERT_SIZE values
  int cert_nmax;                   // rows of cert initialised
  double cert_skin;                // skin (m)
  double epoch;                    // current epoch number (certificates of older ones are void)
  std::vector<double> epoch_x;     // core node positions at the epoch's start
  std::vector<double> gather_mine, gather_all, core_f_total;  // per-step MPI buffers, kept allocated  // (3 n) gathered / reaction buffers

  // pressure work bookkeeping: per zone, sum of A_i g(s_i) and the level used
  std::vector<double> zone_geom_prev, zone_p_prev;
  std::vector<double> level_now;  // this step's level per zone (press_beads)
  bool have_prev;
  double work;

  // This rank's share of the step's outputs, summed over its owned beads.
  struct BeadTally {
    double confining_force;  // sum |F_w + F_p| (N)
    double touching;         // beads on the membrane (w > 0 or s > 0)
    double wall_energy;      // sum kwall s^2 / 2 (J)
    double max_penetration;  // largest s / r
    double outer_radius;     // largest d + r (m)
    double level_sum;        // sum of the beads' levels
    double septum_force;     // sum |F_septum| (N)
    double beads;            // beads counted
  };
  // The global vector [2]..[8] (vector [1] and the scalar are the work), reduced over ranks once per step.
  struct Outputs {
    double confining_force, touching, wall_energy, max_penetration, outer_radius, mean_level, septum_force;
  };
  BeadTally beads_local;
  Outputs outputs;
  int outputs_summed;

  void build_chain();
  void check_geometry();
  void locate_core();
  void gather_core();
  void copy_core();
  void reduce_core();
  void core_lost(int k, double owners);
  void update_grid();
  void update_zone_levels();
  void arc_lengths();
  double nearest_on_core(const double *x, int &k, double &t);
  double nearest_certified(int i, const double *p, int tag, double epoch_now, double skin2, int &k, double &t);
  double certify(int i, int &k, double &t);
  void update_epoch();
  void assign_chambers();
  BeadTally press_beads();
  double septum_force(int i, int k, double t, const double *dvec);
  void apply_core_reactions();
  void account_pressure_work();
};

}  // namespace LAMMPS_NS

#endif
#endif
