// The core chain shared by the core's fixes: its atom IDs (ascending, from all ranks), an ID's
// place in them, and (CoreChain) its nodes' positions, velocities and spins on every rank each
// step with the check that every node has exactly one owner ("core lost").
#ifndef JAMROD_CHAIN_GATHER_H
#define JAMROD_CHAIN_GATHER_H

#include <mpi.h>

#include <algorithm>
#include <string>
#include <vector>

#include "pointers.h"

namespace jamrod {

// IDs of the owned atoms (tag[0..nlocal)) whose mask has `bit`, gathered from every rank of
// `world` and sorted ascending: the chain order (fix chain/kelvinvoigt's, fix vacuum/membrane's
// axis). Collective; duplicates are kept, for the caller to reject.
inline std::vector<int> gather_chain_ids(MPI_Comm world, const int *mask, const int *tag, int nlocal, int bit) {
  std::vector<int> mine;
  for (int i = 0; i < nlocal; ++i)
    if (mask[i] & bit) mine.push_back(tag[i]);
  int nprocs = 1;
  MPI_Comm_size(world, &nprocs);
  int nmine = (int)mine.size();
  std::vector<int> counts(nprocs), offsets(nprocs, 0);
  MPI_Allgather(&nmine, 1, MPI_INT, &counts[0], 1, MPI_INT, world);
  int n = 0;
  for (int p = 0; p < nprocs; ++p) {
    offsets[p] = n;
    n += counts[p];
  }
  std::vector<int> chain(n, 0);
  MPI_Allgatherv(nmine ? &mine[0] : NULL, nmine, MPI_INT, n ? &chain[0] : NULL, &counts[0], &offsets[0], MPI_INT,
                 world);
  std::sort(chain.begin(), chain.end());
  return chain;
}

// Place of atom ID `tag` in the sorted chain (binary search), -1 if the ID is not in it.
inline int chain_index(const std::vector<int> &chain, int tag) {
  const std::vector<int>::const_iterator it = std::lower_bound(chain.begin(), chain.end(), tag);
  return (it != chain.end() && *it == tag) ? (int)(it - chain.begin()) : -1;
}

// The chain of a core group and its nodes' state on every rank (fix core/contact, fix
// vacuum/membrane, fix membrane/bag). Each rank finds the owned copy of each node through the atom
// map (else a scan of its owned atoms), once per neighbour-list build (local indices change only
// when atoms are exchanged or sorted). A run's set-up sorts the atoms and resets LIGGGHTS' count of
// builds, and atoms may be moved between runs: a fix calls relocate() at its set-up and before a
// gather at init. gather() then sums each node's x, v (and spin) from its
// owner: one MPI_Allreduce of 7 n (10 n with spins) doubles, a copy on one rank. A node that no
// rank owns (it left the box or was deleted) or two ranks do stops the run:
//   jamrod-status: failed Fix STYLE: core atom ID N is lost (AXIS is broken)
class CoreChain : protected LAMMPS_NS::Pointers {
 public:
  // `axis` names what the chain is to the fix, e.g. "the membrane's axis".
  CoreChain(LAMMPS_NS::LAMMPS *lmp, const char *style, const char *axis);

  // The chain of the atoms with group bit `bit` (group `name`): each ID once, at least
  // `min_nodes` of them ("core group 'G' has N atoms, AXIS needs at least M").
  void build(int bit, const char *name, int min_nodes);
  // The core group found again at an init (it may have been redefined since the fix was): its
  // index, its bit kept for the chain; an error names a group that no longer exists.
  int find_group(const char *name);
  bool empty() const { return ids.empty(); }
  int size() const { return (int)ids.size(); }
  int index_of(int tag) const { return chain_index(ids, tag); }
  void relocate() { located_builds = -1; }  // find the nodes again at the next locate()
  void locate();
  void gather(bool spins);
  void lost(int k, double owners) const;

  std::vector<int> ids;       // atom IDs, ascending (node 0 at the clamp)
  std::vector<int> local;     // per node: its owned local index on this rank, -1 elsewhere
  std::vector<double> x, v, w;  // per node (3 each): position, velocity, spin (gather)

 private:
  std::string style, axis;
  int group_bit;
  long long located_builds;  // neighbor->ncalls at the last locate(), -1: to find
  long long located_step;    // neighbor->lastcall then
  int located_nlocal;
  std::vector<double> mine, all;  // gather buffers
};

}  // namespace jamrod

#endif
