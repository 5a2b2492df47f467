// Nearest segment of a polyline, found through a uniform grid of segment midpoints
// (fix vacuum/membrane: every bead's nearest point of the core, every step).
//
// Exactness: cells are at least `reach` + the longest half-segment h wide. If the
// nearest point q of a segment lies within `reach` of p, that segment's midpoint
// lies within reach + h of p (|mid - q| <= h), i.e. in p's cell or one of its 26
// neighbours: the minimum over those candidates is the true minimum whenever it is
// within reach. nearest() reports a miss (-1) otherwise, and the caller scans all
// segments. Cost: O(n) to build, O(segments per cell) per query, against O(n) per
// query for a scan. Pure C++, no LIGGGHTS includes.
#ifndef JAMROD_SEGMENT_GRID_H
#define JAMROD_SEGMENT_GRID_H

#include <algorithm>
#include <cmath>
#include <vector>

namespace jamrod {

// Nearest point of segment a-b to x: parameter t in [0,1] and squared distance.
inline double nearest_on_segment(const double *x, const double *a, const double *b, double &t) {
  double ab[3], ax[3];
  for (int m = 0; m < 3; ++m) {
    ab[m] = b[m] - a[m];
    ax[m] = x[m] - a[m];
  }
  const double l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
  t = l2 > 0.0 ? (ax[0] * ab[0] + ax[1] * ab[1] + ax[2] * ab[2]) / l2 : 0.0;
  t = std::min(1.0, std::max(0.0, t));
  double d2 = 0.0;
  for (int m = 0; m < 3; ++m) {
    const double dm = ax[m] - t * ab[m];
    d2 += dm * dm;
  }
  return d2;
}

// Full scan of the n - 1 segments of the polyline x (3 n values): segment, t, squared distance.
inline double nearest_on_polyline(const double *x, int n, const double *p, int &kbest, double &tbest) {
  kbest = 0;
  tbest = 0.0;
  double d2best = 1e300;
  for (int k = 0; k + 1 < n; ++k) {
    double t;
    const double d2 = nearest_on_segment(p, &x[3 * k], &x[3 * k + 3], t);
    if (d2 < d2best) {
      d2best = d2;
      kbest = k;
      tbest = t;
    }
  }
  return d2best;
}

class SegmentGrid {
 public:
  // Bin the segments of polyline x (n nodes) for queries within `reach`.
  void build(const double *x, int n, double reach) {
    x_ = x;
    reach_ = reach;
    double hi[3], h = 0.0;
    for (int m = 0; m < 3; ++m) lo_[m] = hi[m] = x[m];
    for (int k = 0; k < n; ++k)
      for (int m = 0; m < 3; ++m) {
        lo_[m] = std::min(lo_[m], x[3 * k + m]);
        hi[m] = std::max(hi[m], x[3 * k + m]);
      }
    for (int k = 0; k + 1 < n; ++k) {
      double l2 = 0.0;
      for (int m = 0; m < 3; ++m) l2 += (x[3 * k + 3 + m] - x[3 * k + m]) * (x[3 * k + 3 + m] - x[3 * k + m]);
      h = std::max(h, 0.5 * std::sqrt(l2));
    }
    // Wider cells than needed when the box is large for the polyline (a coiled core):
    // at most ~8 cells per segment, so building stays O(n).
    double volume = 1.0;
    for (int m = 0; m < 3; ++m) volume *= hi[m] - lo_[m] + 2.0 * (reach + h);
    cell_ = std::max(reach + h, std::cbrt(volume / (8.0 * std::max(1, n - 1))));
    long ncells = 1;
    for (int m = 0; m < 3; ++m) {
      lo_[m] -= cell_;
      dims_[m] = (int)((hi[m] - lo_[m]) / cell_) + 2;
      ncells *= dims_[m];
    }
    head_.assign(ncells, -1);
    next_.assign(std::max(0, n - 1), -1);
    for (int k = 0; k + 1 < n; ++k) {
      double mid[3];
      for (int m = 0; m < 3; ++m) mid[m] = 0.5 * (x[3 * k + m] + x[3 * k + 3 + m]);
      const long c = cell_of(mid);
      next_[k] = head_[c];
      head_[c] = k;
    }
  }

  // Nearest segment to p within reach: squared distance, or -1 when none is within reach.
  double nearest(const double *p, int &kbest, double &tbest) const {
    int ic[3];
    for (int m = 0; m < 3; ++m) {
      const double u = std::floor((p[m] - lo_[m]) / cell_);
      if (u < 0.0 || u >= dims_[m]) return -1.0;  // outside the grid: farther than reach from every segment
      ic[m] = (int)u;
    }
    double d2best = 1e300;
    kbest = -1;
    tbest = 0.0;
    for (int i = std::max(0, ic[0] - 1); i <= std::min(dims_[0] - 1, ic[0] + 1); ++i)
      for (int j = std::max(0, ic[1] - 1); j <= std::min(dims_[1] - 1, ic[1] + 1); ++j)
        for (int l = std::max(0, ic[2] - 1); l <= std::min(dims_[2] - 1, ic[2] + 1); ++l)
          for (int k = head_[((long)i * dims_[1] + j) * dims_[2] + l]; k >= 0; k = next_[k]) {
            double t;
            const double d2 = nearest_on_segment(p, &x_[3 * k], &x_[3 * k + 3], t);
            // ties to the lower index, as the scan's first strict minimum
            if (d2 < d2best || (d2 == d2best && k < kbest)) {
              d2best = d2;
              kbest = k;
              tbest = t;
            }
          }
    return (kbest >= 0 && d2best <= reach_ * reach_) ? d2best : -1.0;
  }

 private:
  long cell_of(const double *p) const {
    int ic[3];
    for (int m = 0; m < 3; ++m) ic[m] = std::min(dims_[m] - 1, std::max(0, (int)std::floor((p[m] - lo_[m]) / cell_)));
    return ((long)ic[0] * dims_[1] + ic[1]) * dims_[2] + ic[2];
  }

  const double *x_ = nullptr;
  double reach_ = 0.0, cell_ = 1.0, lo_[3] = {0, 0, 0};
  int dims_[3] = {1, 1, 1};
  std::vector<int> head_, next_;
};

}  // namespace jamrod

#endif
