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
   Restart files carry the static tags (zone, chamber walls: a fix property/atom "ID_tags") and
   the pressure work's state. Needs 3-D, newton off, a non-periodic box; ghost velocities are not
   required (core state is gathered).
*/
#ifdef FIX_CLASS

FixStyle(vacuum/membrane,FixVacuumMembrane)

#else

#ifndef LMP_FIX_VACUUM_MEMBRANE_H
#define LMP_FIX_VACUUM_MEMBRANE_H

#include <string>
#include <vector>

#include "chain_gather.h"
#include "fix.h"
#include "nearest_segments.h"
#include "per_atom_state.h"
#include "segment_grid.h"
#include "vacuum_zones.h"

namespace LAMMPS_NS {

class FixVacuumMembrane : public Fix, public jamrod::NearestSegmentSource {
 public:
  FixVacuumMembrane(class LAMMPS *, int, char **);
  int setmask();
  void post_create();
  void pre_delete(bool);
  void init();
  void setup(int);
  void post_force(int);
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);

  // The nearest segments of this fix's latest force evaluation, for fix core/contact (same
  // query on the same beads and polyline): per local atom index, set for this fix's group.
  void request_nearest() { nearest_requested = true; }
  const jamrod::NearestOfStep *nearest_of_step() const { return nearest_published ? &nearest_step : NULL; }
  int nearest_core_group() const { return core_group; }
  int nearest_bead_bit() const { return groupbit; }

 protected:
  std::string core_name;
  int core_group, core_bit;
  double radius_m, p_max, kwall, cwall, band, fade;
  bool band_given, fade_given;
  jamrod::VacuumZones zones;  // levels: default, per region, constants or variables
  bool zones_assigned;

  // chambers: septa at fixed arc positions along the core (m from the lowest-ID node)
  std::vector<double> septa;
  bool chambers_assigned;
  std::vector<double> core_s;     // arc length of the current polyline at each node

  // per bead, kept with the atom: its zone and chamber walls (arc positions, m; +-1e300: none)
  enum { TAG_ZONE = 0, TAG_SEPTUM_LO, TAG_SEPTUM_HI, TAG_SIZE };
  jamrod::PerAtomState tags;

  jamrod::CoreChain core;                    // core atom IDs, ascending; x, v of the step
  std::vector<double> core_f;                // per node: reaction (3), then per zone: sum A g(s)
  jamrod::SegmentGrid core_grid;             // nearest-segment search over the core (binned with a margin)
  bool grid_built;                           // binned since the last setup
  bool grid_current;                         // refreshed to this step's core positions (update_grid)
  double grid_within;                        // this step's exact query reach (m, >= radius_m)
  bool nearest_requested, nearest_published;
  jamrod::NearestOfStep nearest_step;

  // Per-bead certificates of the nearest segment (file comment of the .cpp): the segments within
  // d* + 2 skin of the bead when certified, valid while the bead stays within skin/2 of where it
  // was and the core's nodes within skin/4 of the epoch's snapshot (a fix property/atom
  // "ID_certificates", not in restart files: a certificate is valid on any rank that holds the bead).
  enum { CERT_EPOCH = 0, CERT_TAG, CERT_P, CERT_N = CERT_P + 3, CERT_K, CERT_CAP = 6, CERT_SIZE = CERT_K + CERT_CAP };
  jamrod::PerAtomState certificates;
  double **cert;                   // their rows, this force evaluation (press_beads)
  double cert_skin;                // skin (m)
  double epoch;                    // current epoch number (certificates of older ones are void)
  std::vector<double> epoch_x;     // core node positions at the epoch's start
  std::vector<double> core_f_total;  // the reactions summed over ranks (kept allocated)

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

  // The step's invariants of the bead loop (press_beads), in locals the compiler keeps in registers.
  struct StepData;

  void parse(int narg, char **arg);
  int parse_septa(int narg, char **arg, int iarg);
  void build_chain();
  void check_geometry();
  void gather_core();
  void update_grid();
  void update_zone_levels();
  void arc_lengths();
  double nearest_on_core(const double *x, int &k, double &t);
  double nearest_certified(int i, const double *p, int tag, double epoch_now, double skin2, int &k, double &t);
  double certify(int i, int &k, double &t);
  void update_epoch();
  void assign_zones();
  void assign_chambers();
  void start_publishing(int nlocal);
  BeadTally press_beads();
  void press_bead(int i, const StepData &sd, BeadTally &tally);
  double septum_force(int i, int k, double t, const double *dvec);
  void apply_core_reactions();
  void account_pressure_work();
};

}  // namespace LAMMPS_NS

#endif
#endif
