// The bag's rigid bodies (fix membrane/bag): the tip cap (mesh role cap) and the discs (role
// disc K), each a set of carried nodes moved as one body.
//
// On the core (tip_cap core; every disc): the body's origin is its carrier, core node K (the
// tip's last node for the cap), its direction t the carrier's tangent, the centred difference
// x_{K+1} - x_{K-1} (at the tip: x_K - x_{K-1}). Its nodes sit at x = x_K + Q d, v = v_K + w x (Q d),
// d the node's offset from the carrier at the reference, Q the smallest rotation taking the
// reference direction t0 to t (Rodrigues, Q = c I + [k]x + k k^T/(1 + c), k = t0 x t, c = t0 . t),
// w = t x dt/dt + t ((t x t0) . dt/dt)/(1 + t0 . t) its angular velocity (also the nodes' spin).
// The body's summed force F and moment M about the carrier go to the core: F on the carrier, the
// pair f = (M_perp x t)/l on the node after it and -f on the node before (l = |x_after - x_before|):
// the pair's moment about K is (x_{K+1} - x_{K-1}) x f = t x (M_perp x t) = M_perp and its net force 0,
// so the core receives the body's force and bending moment exactly, for any shape of the core;
// M's axial part is dropped (the core carries no twist). The body's own inertia is not modelled.
//
// The free cap (tip_cap free) translates rigidly: mass the sum of its nodes', velocity Verlet
// from the summed force.
#ifndef JAMROD_BAG_BODIES_H
#define JAMROD_BAG_BODIES_H

#include <string>
#include <vector>

#include "bag_mesh.h"
#include "chain_gather.h"
#include "pointers.h"

namespace jamrod {

struct BagBody {
  int key;                     // K (atom ID) or -1 for the cap
  int line;                    // mesh line of its first node
  bool on_core;                // carried by the core (false: the free cap)
  int carrier, before, after;  // atom IDs: K, the node before it, the node after it (K at the tip)
  int place[3];                // their places in the core chain
  double t0[3];                // reference direction (x_after - x_before)/|...|
  double x[3][3], v[3][3];     // current positions and velocities of carrier, before, after
};

// Per body, the sums of its nodes this step: [0..2] total force, [3..5] moment about its carrier
// (the free cap: about the origin, unused), [6..8] pressure force, [9..11] the skin's elastic force.
const int BODY_SUMS = 12;

class BagBodies : protected LAMMPS_NS::Pointers {
 public:
  BagBodies(LAMMPS_NS::LAMMPS *lmp, const char *style);

  // One body per key of the mesh (the cap first); the cap rides the core when cap_on_core.
  void create(const BagMesh &mesh, bool cap_on_core);
  // Each core-carried body's carrier and neighbours in the core chain (ascending IDs).
  void resolve(const char *core_name, const std::string &mesh_file);
  // Each core-carried body's carrier, before and after nodes: x and v on every rank.
  void gather();
  void relocate() { core.relocate(); }  // the core's nodes found again at the next gather (set-up)
  // The reference: each core-carried body's t0, and each carried node's offset from its carrier
  // (3 per carried node, from the nodes' positions, 4 per node as gather_reference lays them out).
  void set_reference(const BagMesh &mesh, const std::vector<double> &pos, std::vector<double> &offset);
  void frame(const BagBody &b, double *q, double *w, double *t, double &len) const;
  // Every owned carried node of a core-carried body at its place, with its velocity and spin.
  void place(const std::vector<int> &local_carried, const BagMesh &mesh, const std::vector<double> &offset);
  // The sums (BODY_SUMS per body) of the owned carried nodes' forces and torques, which are then
  // zeroed (the bodies carry them); fpress: this step's pressure force, 3 per local atom.
  void collect(const std::vector<int> &local_carried, const BagMesh &mesh, const std::vector<double> &fpress,
               double *sums);
  // The summed forces to the core (or to the free cap); the outputs: the cap's contact force
  // along -t, its pressure force along t, the discs' pressure forces along their t.
  void transfer(const double *sums, double &cap_axial, double &cap_pressure, double &disc_pressure);

  // The free cap: its mass and (first set-up) momentum from the nodes, its velocity on them;
  // half kicks and the drift.
  void start_free_cap(const std::vector<int> &local_carried, const BagMesh &mesh);
  void kick_free_cap(const std::vector<int> &local_carried, const BagMesh &mesh, bool drift);

  std::vector<BagBody> list;  // the cap first (if any), then the discs by ascending K
  int cap;                    // the cap's index, -1 without cap nodes
  bool any_on_core;
  double cap_mass, cap_v[3], cap_force[3];  // tip_cap free
  bool cap_started;                          // cap_v taken from the atoms (first set-up) or a restart file

 private:
  std::string style;
  CoreChain core;
};

}  // namespace jamrod

#endif
