// The core chain's atom IDs (ascending, from all ranks) and an ID's place in them: shared by the core's fixes.
#ifndef JAMROD_CHAIN_GATHER_H
#define JAMROD_CHAIN_GATHER_H

#include <mpi.h>

#include <algorithm>
#include <vector>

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

}  // namespace jamrod

#endif
