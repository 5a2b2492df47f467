/* fix membrane/bag: a sealed elastic bag, a triangulated skin of sphere atoms under follower pressure.

   fix ID GROUP membrane/bag mesh FILE youngs E thickness T poisson NU pressure P level V
       [region REG level V ...] [tag static|dynamic] [core CORE_GROUP] [tip_cap core|free]

   GROUP   every bag node (atoms of the mesh; every group atom must be a mesh node).
   mesh    text file (format below) naming each node's role and the triangles.
   youngs  E > 0 (Pa), thickness T > 0 (m), poisson NU in [0, 0.5] (-): the skin's material.
   pressure P (Pa at level 1): a triangle of level v takes f = -P v A n (A current area, n
           current unit outward normal), 1/3 on each node; P v > 0 presses the skin inward
           (vacuum inside), P < 0 inflates. level / region / tag: the vacuum zones
           (vacuum_zones.h); a triangle's zone is its centroid's, at set-up (`tag static`,
           the default) or every step (`tag dynamic`). A `septum` triangle (an internal disc
           between two chambers) takes f = P (v_out - v_in) A n, v_out / v_in the levels of
           the zones at centroid +/- 0.01 sqrt(2 A) n.
   core    the core chain's group (its atoms in ascending ID order: node 1 at the clamp): the cap
           rides on its last segment (the two highest atom IDs), a disc on its node K.
   tip_cap core (default with `core`) | free (a rigid cap translating without rotation,
           integrated by this fix): see "Cap" below. A mesh with cap nodes needs one of them.

   Mesh file (bag_mesh.h; # starts a comment; blank lines are skipped):
     nodes N
     triangles M
     Nodes
     TAG ROLE            N lines, ROLE skin | base | cap | disc K (atom IDs as in the data file;
                         K the atom ID of a core node, not the first)
     Triangles
     T1 T2 T3 KIND       M lines, KIND skin | septum; (x2 - x1) x (x3 - x1) points out of the bag
   Checked (errors name the file and line): malformed lines, counts, unknown or repeated tags, a
   repeated triangle, roles and kinds; the skin triangles must close: every edge belongs to
   exactly two skin triangles, of opposite orientation ("caps that do not close" names an open
   edge; a triangle facing inward is named with its index); a septum's edges are shared with
   another septum triangle or lie on the skin; every triangle must have an area at the
   reference (one that has none is named); the enclosed volume must be positive (normals out);
   every node must be an atom (once) in GROUP; a disc node needs `core`, and its K must be an
   atom of the core group other than its first.

   Skin: constant-strain triangles, St Venant-Kirchhoff in plane stress. Reference = node
   positions at the first init (kept in restart files): per triangle the 2x2 shape Dm in its own
   plane, A0 = its area. F = [x2-x1, x3-x1] Dm^-1 (3x2), Green strain E = (F^T F - I)/2,
   W = A0 T (lambda/2 (tr E)^2 + mu E:E), lambda = E NU/(1 - NU^2), mu = E/(2 (1 + NU)),
   nodal forces -dW/dx analytic. Triangles with no skin node (of either kind) are rigid (no
   energy). No bending.

   Roles. skin: integrated by the deck (fix nve: translation only). base: held; this fix zeroes
   their force (do not integrate them). cap: moved by this fix (do not integrate them; an
   error names a time integrator that does):
     tip_cap core: cap node x = x_tip + Q d, v = v_tip + w x (Q d), d the node's offset from the
       tip node at the reference, Q the smallest rotation taking the reference last-segment
       direction t0 to the current t, w = t x dt/dt + t ((t x t0) . dt/dt)/(1 + t0 . t) its
       angular velocity (also the nodes' spin). The summed force F and moment M about the tip
       node of the cap nodes (forces and torques on them: pair contacts, fixes defined before
       this one, pressure, skin elasticity) are moved to the core: F on the tip node, the couple f = (M_perp x t)/l
       on the tip node and -f on the node before (l the segment length); M's axial part is
       dropped (the core carries no twist). The cap's own inertia is not modelled.
     tip_cap free: the cap translates rigidly, mass = sum of its nodes' masses, velocity Verlet
       from the summed force.
   disc K: a rigid disc (e.g. a septum glued to the core) carried by core node K as the cap by the
     tip (do not integrate them): the frame's direction t is node K's tangent, the centred
     difference x_{K+1} - x_{K-1} of its neighbours in the chain (for K the tip: the last
     segment, x_K - x_{K-1}); x = x_K + Q d, v = v_K + w x (Q d), w from t as above. The disc's
     summed force F and moment M about node K go to the core: F on K, f = (M_perp x t)/l on
     K+1 and -f on K-1, l = |x_{K+1} - x_{K-1}| (the pair's moment about K is l t x f = M_perp,
     its net force 0); M's axial part is dropped. `disc K` with K the tip is the cap's transfer
     (the pair on K and K-1), as a disc of its own. Each K is one rigid body.
   Forces other fixes add to cap, disc or base nodes count only if they are defined before this fix.

   Global scalar: elastic energy of the skin (J). Vector (t = the core tip's current direction,
   +x with tip_cap free; forces summed over the cap nodes):
     [1] -t . (force on the cap from the pair style and the fixes defined before this one: the
         beads' push, positive toward the base) (N)
     [2] t . (pressure force on the cap) (N; about -P v pi R^2 for a cap of radius R)
     [3] pressure work so far, trapezoid rule on sum f_p . v at full steps (J)
     [4] number of elastic triangles (with a skin node, either KIND)
     [5] mean hoop Cauchy stress sigma_theta (Pa) and [6] mean axial sigma_x (Pa) over the skin
         triangles whose centroid lies in the middle third of the reference x-range of the
         nodes: sigma = F S F^T / (J lambda3), S = lambda tr(E) I + 2 mu E, J = A / A0,
         lambda3 = sqrt(1 - 2 NU/(1 - NU) tr E) the thickness stretch of plane stress;
         theta about the x axis (y = z = 0)
     [7] largest |eigenvalue| of the Green strain over the skin triangles (-)
     [8] sum over the discs (role disc K) of t_K . (pressure force on the disc's nodes) (N; for
         a septum between chambers at levels v_in (-x side) and v_out: P (v_out - v_in) times the
         area the disc's nodes carry, a third of each septum triangle per disc node)
   Parallel: triangles are replicated; every rank computes each triangle with an owned node and
   adds forces to its owned nodes only (no reverse communication, energies counted by the owner
   of the first node). Ghosts must reach the longest edge: extend_cut_ghost() asks for it.
   Needs atom IDs with a map, a non-periodic box, 3-D.

   Parts: the mesh file (bag_mesh.h), the skin's elasticity (skin_kernels.h), the pressure
   (bag_pressure.h), the rigid cap and discs (bag_bodies.h), the outputs and restart state
   (fix_membrane_bag_output.cpp).
*/
#ifdef FIX_CLASS

FixStyle(membrane/bag,FixMembraneBag)

#else

#ifndef LMP_FIX_MEMBRANE_BAG_H
#define LMP_FIX_MEMBRANE_BAG_H

#include <string>
#include <vector>

#include "bag_bodies.h"
#include "bag_mesh.h"
#include "fix.h"
#include "vacuum_zones.h"

namespace LAMMPS_NS {

class FixMembraneBag : public Fix {
 public:
  FixMembraneBag(class LAMMPS *, int, char **);
  ~FixMembraneBag();
  int setmask();
  void init();
  void setup(int);
  void initial_integrate(int);
  void post_integrate();
  void post_force(int);
  void final_integrate();
  void end_of_step();
  double compute_scalar();
  double compute_vector(int);
  double extend_cut_ghost();
  void write_restart(FILE *);
  void restart(char *);

 protected:
  enum CapMode { CAP_NONE, CAP_CORE, CAP_FREE };
  // A triangle's reference state (the mesh's triangle: mesh.tris, same index).
  struct Tri {
    int septum;       // the mesh's KIND septum
    int elastic;      // the mesh's: at least one skin node (kept here beside the data the step reads)
    double dinv[4];   // Dm^-1, row major
    double area0;     // m^2
    int zone[2];      // static zone (skin: [0]; septum: out, in)
    int carried;      // bit m set: node m is carried by a rigid body (cap or disc)
    double gram0[3];  // reference Gram entries of the edges e1 = x2 - x1, e2 = x3 - x1: e1.e1, e1.e2, e2.e2
    double hess[6];   // energy Hessian in those entries: K00 K01 K02 K11 K12 K22 (skin_kernels.h, gram_form)
  };

  jamrod::VacuumZones *zones;
  std::string mesh_file, core_name;
  double youngs, thick, poisson, pressure, lam, mu;
  int core_group, core_bit;
  CapMode cap_mode;

  jamrod::BagMesh mesh;
  jamrod::BagBodies bodies;
  std::vector<Tri> tris;

  bool ref_set;                    // reference shapes, zones, frame and offsets stored
  double ref_xmin, ref_xmax;       // reference x-range of the nodes (m)
  double ref_len;                  // longest reference edge (m)
  double cur_len;                  // longest current edge at the last init (m)
  std::vector<double> cap_offset;  // 3 per carried node, reference offset from its carrier

  // local triangle list (rebuilt on re-neighbouring steps and at set-up)
  std::vector<int> local_tri;     // indices into tris
  std::vector<int> local_idx;     // 3 local atom indices per entry
  std::vector<unsigned char> local_owned;  // per entry: bit k set when node k is owned
  std::vector<int> local_cap;     // owned carried atoms (cap and discs)
  std::vector<int> local_base;    // owned base atoms
  std::vector<int> local_nodes;   // owned bag nodes, ascending local index
  std::vector<double> fpress;     // pressure force on owned atoms (3 per atom), this step; set on bag nodes only
  std::vector<double> skin_coef;  // per zone, this step: -p v / 6, a skin triangle's pressure factor (static tagging)
  std::vector<double> body_sums;  // this step's sums per body (jamrod::BODY_SUMS each), this rank's and all ranks'
  std::vector<double> body_totals;
  bigint built_step;              // neighbor->lastcall of the lists above

  // outputs
  double energy_local;             // this rank's elastic energy (J), when energy_sampled
  bool energy_sampled;             // energy_local computed for this step's positions
  bool stats_sampled;              // [5]-[7] computed for this step's positions
  double out_axial, out_press, out_disc;
  double out_energy, out_stat[3], out_strain;
  int out_summed;
  double work_committed;  // global pressure work up to the run's start (rank 0 holds it)
  double work_local;      // this rank's dt sum P of this run's steps
  double power_local;     // this rank's power at the current step
  double pend_local;      // dt/2 power_local: the trapezoid's open end, subtracted from the output
  double power_restart;   // global full-step power at the restart's step
  bool have_power_restart;

  int parse(int narg, char **arg);
  void choose_cap(int tip_choice);
  void read_mesh();
  void mesh_error(int line, const char *what);
  void gather_reference(std::vector<double> &pos);
  void check_nodes(const std::vector<double> &pos, int stray, int outside, int not_in_group);
  void set_reference(const std::vector<double> &pos);
  void set_gram_forms();
  void check_integrators();
  void build_local();
  void lost_node(int tri, int tag);
  void stretch_and_press();
  double power_at_step() const;
  void sample_stresses();
  void sample_energy();
  int restart_count() const;
};

}  // namespace LAMMPS_NS

#endif
#endif
