// Nearest segment of a polyline, found through a uniform grid of segment midpoints
// (fix vacuum/membrane: every bead's nearest point of the core, every step).
//
// Exactness: cells are at least `reach` + the longest half-segment h wide. If the
// nearest point q of a segment lies within `reach` of p, that segment's midpoint
// lies within reach + h of p (|mid - q| <= h), i.e. in p's cell or one of its 26
// neighbours: the minimum over those candidates is the true minimum whenever it is
// within reach. nearest() reports a miss (-1) otherwise, and the caller scans all
// segments. Each cell keeps the list of segments of its 3 x 3 x 3 neighbourhood (built
// once per step, compressed rows), so a query reads one list: O(27 n) to build, O(that
// list) per query (~7 segments for the scenes' cores), against O(n) per query for a
// scan. Pure C++, no LIGGGHTS includes.
#ifndef JAMROD_SEGMENT_GRID_H
#define JAMROD_SEGMENT_GRID_H

#include <algorithm>
#include <cmath>
#include <vector>

#include "vec3.h"

namespace jamrod {

// Nearest point of segment a-b to x: parameter t in [0,1] and squared distance.
inline double nearest_on_segment(const double *x, const double *a, const double *b, double &t) {
  double ab[3], ax[3], dx[3];
  sub3(b, a, ab);
  sub3(x, a, ax);
  const double l2 = dot3(ab, ab);
  t = l2 > 0.0 ? dot3(ax, ab) / l2 : 0.0;
  t = std::min(1.0, std::max(0.0, t));
  for (int m = 0; m < 3; ++m) dx[m] = ax[m] - t * ab[m];
  return dot3(dx, dx);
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
    const int nseg = std::max(0, n - 1);
    mid_.resize(3 * nseg);
    half_.resize(nseg);
    for (int k = 0; k < nseg; ++k) {
      double l2 = 0.0;
      for (int m = 0; m < 3; ++m) {
        const double dm = x[3 * k + 3 + m] - x[3 * k + m];
        l2 += dm * dm;
        mid_[3 * k + m] = x[3 * k + m] + 0.5 * dm;
      }
      half_[k] = 0.5 * std::sqrt(l2);
      h = std::max(h, half_[k]);
    }
    mid_built_ = mid_;
    h_built_ = h;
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
    // Candidate lists: segment k joins the list of every cell around its midpoint's cell.
    home_.resize(3 * nseg);
    start_.assign(ncells + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
      for (int k = 0; k < nseg; ++k) {
        int *c = &home_[3 * k];
        if (pass == 0) cell_coords(&mid_[3 * k], c);
        for (int i = std::max(0, c[0] - 1); i <= std::min(dims_[0] - 1, c[0] + 1); ++i)
          for (int j = std::max(0, c[1] - 1); j <= std::min(dims_[1] - 1, c[1] + 1); ++j)
            for (int l = std::max(0, c[2] - 1); l <= std::min(dims_[2] - 1, c[2] + 1); ++l) {
              const long cell = ((long)i * dims_[1] + j) * dims_[2] + l;
              if (pass == 0) ++start_[cell + 1];
              else list_[fill_[cell]++] = k;
            }
      }
      if (pass == 0) {
        for (long c = 0; c < ncells; ++c) start_[c + 1] += start_[c];
        list_.resize(start_[ncells]);
        fill_.assign(start_.begin(), start_.end() - 1);
      }
    }
  }

  // Nearest segment to p within reach: squared distance, or -1 when none is within reach.
  // A candidate is skipped when it cannot be closer than the best so far
  // (|p - mid| > best + half: an exact lower bound; a margin of 1e-12 cell keeps
  // round-off from skipping a tie).
  double nearest(const double *p, int &kbest, double &tbest) const {
    long cell = 0;
    for (int m = 0; m < 3; ++m) {
      const double u = std::floor((p[m] - lo_[m]) / cell_);
      if (u < 0.0 || u >= dims_[m]) return -1.0;  // outside the grid: farther than reach from every segment
      cell = cell * dims_[m] + (long)u;
    }
    double d2best = 1e300, dbest = 1e300;
    kbest = -1;
    tbest = 0.0;
    for (int idx = start_[cell]; idx < start_[cell + 1]; ++idx) {
      const int k = list_[idx];
      double pm[3];
      sub3(p, &mid_[3 * k], pm);
      const double dm2 = dot3(pm, pm);
      const double bound = dbest + half_[k] + 1e-12 * cell_;
      if (kbest >= 0 && dm2 > bound * bound) continue;
      double t;
      const double d2 = nearest_on_segment(p, &x_[3 * k], &x_[3 * k + 3], t);
      // ties to the lower index, as the scan's first strict minimum
      if (kbest < 0 || d2 < d2best || (d2 == d2best && k < kbest)) {
        d2best = d2;
        dbest = std::sqrt(d2);
        kbest = k;
        tbest = t;
      }
    }
    return (kbest >= 0 && d2best <= reach_ * reach_) ? d2best : -1.0;
  }

  // Moves the segments to the same polyline's new node positions x (as given to build, n
  // nodes) without binning them again: midpoints and half lengths are recomputed, the cells'
  // candidate lists kept. Returns the drift D = largest midpoint displacement since build()
  // + largest growth of a half length beyond build()'s longest. nearest_within(p, w) stays
  // exact for w + D <= reach: the nearest segment's midpoint at build() lay within
  // w + h + D <= cell of p, in p's 3 x 3 x 3 neighbourhood. (A caller builds with a margin in
  // reach and rebuilds when D exceeds it.)
  double refresh(const double *x) {
    x_ = x;
    const int nseg = (int)half_.size();
    double move2 = 0.0, h = 0.0;
    for (int k = 0; k < nseg; ++k) {
      double l2 = 0.0, d2 = 0.0;
      for (int m = 0; m < 3; ++m) {
        const double dm = x[3 * k + 3 + m] - x[3 * k + m];
        l2 += dm * dm;
        mid_[3 * k + m] = x[3 * k + m] + 0.5 * dm;
        const double dd = mid_[3 * k + m] - mid_built_[3 * k + m];
        d2 += dd * dd;
      }
      half_[k] = 0.5 * std::sqrt(l2);
      h = std::max(h, half_[k]);
      move2 = std::max(move2, d2);
    }
    return std::sqrt(move2) + std::max(0.0, h - h_built_);
  }

  // Nearest segment to p if it lies within `within` (<= reach): squared distance, or -1.
  // As nearest(), but a candidate farther than `within` is skipped by its midpoint alone
  // (|p - mid| > within + half: no point of it is within reach), so a point far from
  // the polyline costs one distance per candidate (fix core/contact: most beads of a
  // sleeve do not touch the core).
  double nearest_within(const double *p, double within, int &kbest, double &tbest) const {
    long cell = 0;
    const double inv_cell = 1.0 / cell_;
    for (int m = 0; m < 3; ++m) {
      const double u = (p[m] - lo_[m]) * inv_cell;  // outside the grid (u < 0): farther than reach
      if (!(u >= 0.0 && u < dims_[m])) return -1.0;
      cell = cell * dims_[m] + (long)u;
    }
    double d2best = within * within, dbest = within;
    kbest = -1;
    tbest = 0.0;
    for (int idx = start_[cell]; idx < start_[cell + 1]; ++idx) {
      const int k = list_[idx];
      const double *c = &mid_[3 * k];
      const double dm2 = (p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) + (p[2] - c[2]) * (p[2] - c[2]);
      const double bound = dbest + half_[k] + 1e-12 * cell_;
      if (dm2 > bound * bound) continue;
      double t;
      const double d2 = nearest_on_segment(p, &x_[3 * k], &x_[3 * k + 3], t);
      // ties to the lower index, as the scan's first strict minimum
      if (d2 < d2best || (d2 == d2best && kbest >= 0 && k < kbest)) {
        d2best = d2;
        dbest = std::sqrt(d2);
        kbest = k;
        tbest = t;
      }
    }
    return kbest >= 0 ? d2best : -1.0;
  }

 private:
  void cell_coords(const double *p, int *ic) const {
    for (int m = 0; m < 3; ++m) ic[m] = std::min(dims_[m] - 1, std::max(0, (int)std::floor((p[m] - lo_[m]) / cell_)));
  }

  const double *x_ = nullptr;
  double reach_ = 0.0, cell_ = 1.0, lo_[3] = {0, 0, 0};
  std::vector<double> mid_, half_;  // per segment: midpoint, half length
  std::vector<double> mid_built_;   // midpoints when binned (refresh() measures the drift from them)
  double h_built_ = 0.0;            // longest half length when binned
  int dims_[3] = {1, 1, 1};
  std::vector<int> home_;                 // per segment: the cell of its midpoint
  std::vector<int> start_, fill_, list_;  // compressed rows: candidates of cell c are list_[start_[c] .. start_[c+1])
};

}  // namespace jamrod

#endif
