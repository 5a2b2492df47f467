/* fix chain/kelvinvoigt: the soft core as a chain of particles.

   fix ID group chain/kelvinvoigt kbond K cbond C [bend EI] [cbend C] [rest L0] [sections yes|no]

   The group's atoms, in ascending atom-ID order, are joined by Kelvin-Voigt
   axial bonds (K in N/m, C in N s/m); with `bend EI` (N m^2) every interior
   node also carries discrete-elastic-rod bending, with optional bending
   damping `cbend` (N m^2 s). Rest lengths: the initial spacing of each bond,
   or L0 (m) for all with `rest`. With `sections yes` the nodes are the rod's
   cross-sections (rod_sections.h): contact torques on them become bending
   force pairs and their spin follows the bending rate (integrate the core with
   fix nve, not nve/sphere). Global scalar: elastic energy (J);
   vector: [1] stretching, [2] bending energy (J).
*/
#ifdef FIX_CLASS

FixStyle(chain/kelvinvoigt,FixChainKelvinVoigt)

#else

#ifndef LMP_FIX_CHAIN_KELVINVOIGT_H
#define LMP_FIX_CHAIN_KELVINVOIGT_H

#include <string>
#include <vector>

#include "fix.h"

namespace LAMMPS_NS {

class FixChainKelvinVoigt : public Fix {
 public:
  FixChainKelvinVoigt(class LAMMPS *, int, char **);
  int setmask();
  void init();
  void setup(int);
  void min_setup(int);
  void post_force(int);
  void min_post_force(int);
  double compute_scalar();
  double compute_vector(int);
  double extend_cut_ghost();
  int pack_comm(int, int *, double *, int, int *);
  void unpack_comm(int, int, double *);

 protected:
  double kbond, cbond, bend_EI, cbend, rest_given;
  int sections;                    // 1: nodes are cross-sections (couples -> force pairs, spin = bending rate)
  std::vector<int> chain;          // atom IDs in chain order
  std::vector<double> rest;        // rest length of bond k (chain[k], chain[k+1])

  // Elastic energy (J): this rank's share (bonds counted by the owner of their first atom,
  // triples by the owner of their middle atom) and the sum over ranks (global vector [1], [2]).
  struct Energy {
    double stretching, bending;
  };
  Energy energy_local, energy_total;
  int energy_summed;

  // A bond (2 atoms) or bending triple (3) touching an owned atom: chain index
  // k (of its first bond / middle node), local indices, ownership.
  struct Stencil {
    int k;
    int idx[3];
    bool own[3];
  };
  std::vector<Stencil> bonds, triples;
  int stencils_stale;
  void refresh_stencils();
  void build_stencils();
  void apply_bonds();
  void apply_bending();
  void check_sections_setup();
  void transfer_section_couples();

  void build_chain();
  void measure_rest_lengths();
  void check_time_step();
  int local_index(int k, int near);
  void check_chain_complete();
  std::string broken_message(int k, int neighbour_k);
  void chain_broken(int k, int neighbour_k);
};

}  // namespace LAMMPS_NS

#endif
#endif
