// Each bead's nearest core segment of one fix's force evaluation, handed to another fix on the
// same core: fix vacuum/membrane publishes its query of the step, fix core/contact (later in the
// deck, the same beads and polyline) takes it instead of repeating the query. Pure C++.
//
// Per local atom index, valid within one force evaluation only (atoms migrate and are sorted at
// re-neighbouring): a reader checks the stamp (valid_for) and runs after the publisher in the same
// evaluation (fix core/contact checks the fix order at init).
#ifndef JAMROD_NEAREST_SEGMENTS_H
#define JAMROD_NEAREST_SEGMENTS_H

#include <vector>

namespace jamrod {

struct NearestOfStep {
  std::vector<int> k;            // segment (nodes k, k + 1 of the chain)
  std::vector<double> t, d2, d;  // parameter on it, squared distance (m^2), distance (m)
  std::vector<double> dx;        // x - q, the bead's offset from its nearest point (3 per atom, m)
  long long step, neigh_builds;  // update->ntimestep, neighbor->ncalls when published
  int nlocal;
  const void *x;                 // atom->x when published
  bool valid_for(long long step_, long long builds_, int nlocal_, const void *x_) const {
    return step == step_ && neigh_builds == builds_ && nlocal == nlocal_ && x == x_;
  }
};

// What a publishing fix offers (a fix class derives from it besides LAMMPS_NS::Fix).
class NearestSegmentSource {
 public:
  virtual ~NearestSegmentSource() {}
  virtual void request_nearest() = 0;                       // start publishing (a reader's init)
  virtual const NearestOfStep *nearest_of_step() const = 0;  // NULL before the first evaluation
  virtual int nearest_core_group() const = 0;               // index of the core group it queries
  virtual int nearest_bead_bit() const = 0;                 // group bit of the beads it serves
};

}  // namespace jamrod

#endif
