// Set-up steps the fixes share: their global outputs' flags and a neighbour-list request.
#ifndef JAMROD_FIX_COMMON_H
#define JAMROD_FIX_COMMON_H

#include "fix.h"
#include "neigh_request.h"
#include "neighbor.h"

namespace jamrod {

// A fix's global outputs, evaluated every step: a scalar (scalar < 0: none; 0 intensive, 1
// extensive) and a vector of n entries (n 0: none), entry k extensive when extensive[k] is 1
// (LAMMPS' extvector, or extlist when the entries differ).
inline void set_global_outputs(LAMMPS_NS::Fix *fix, int scalar, int n, const int *extensive) {
  fix->global_freq = 1;
  if (scalar >= 0) {
    fix->scalar_flag = 1;
    fix->extscalar = scalar;
  }
  if (n <= 0) return;
  fix->vector_flag = 1;
  fix->size_vector = n;
  bool same = true;
  for (int k = 1; k < n; ++k) same = same && extensive[k] == extensive[0];
  fix->extvector = same ? extensive[0] : -1;
  if (same) return;
  fix->extlist = new int[n];
  for (int k = 0; k < n; ++k) fix->extlist[k] = extensive[k];
}

// A full granular neighbour list of the fix's own (LIGGGHTS' request flags for a fix).
inline void request_granular_list(LAMMPS_NS::Neighbor *neighbor, LAMMPS_NS::Fix *fix) {
  const int irequest = neighbor->request((void *)fix);
  neighbor->requests[irequest]->pair = 0;
  neighbor->requests[irequest]->fix = 1;
  neighbor->requests[irequest]->half = 0;
  neighbor->requests[irequest]->gran = 1;
}

}  // namespace jamrod

#endif
