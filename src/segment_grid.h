// Nearest segment of a polyline, found through a uniform grid of segment midpoints
// (fix vacuum/membrane and fix core/contact: every bead's nearest point of the core, every step).
//
// Exactness: cells are at least `reach` + the longest half-segment h wide. If the
// nearest point q of a segment lies within `reach` of p, that segment's midpoint
// lies within reach + h of p (|mid - q| <= h), i.e. in p's cell or one of its 26
// neighbours: the minimum over those candidates is the true minimum whenever it is
// within reach. A query reports a miss (-1) otherwise, and the caller scans all
// segments. Each cell keeps the list of segments of its 3 x 3 x 3 neighbourhood
// (compressed rows, ~7 segments for the scenes' cores), sorted by their midpoints'
// coordinate along the axis (x, y or z) in which the list spreads most. A query starts
// at p's own coordinate and walks outward both ways: a candidate whose coordinate differs
// from p's by more than best + h (+ the drift since binning) is farther than the best,
// and so is every candidate after it, so the walk stops there. Along a rod that is ~3
// segments evaluated and one coordinate compared on each side, instead of every
// candidate's midpoint distance. O(27 n) to build, against O(n) per query for a scan.
//
// Moving polylines: build() with a margin in reach, then refresh() before a step's first query
// (O(n), ~30x cheaper than binning) and build() again only once the drift refresh() returns
// exceeds the margin (see refresh() for why queries stay exact). A step without queries needs
// only move_nodes() (cheaper still) for distance2() and nearest_of() on known candidates.
//
// Results do not depend on the candidates' order: the minimum is exact, ties go to the lower
// segment index (as the scan's first strict minimum), and a skipped candidate is provably
// farther than the best. Pure C++, no LIGGGHTS includes.
#ifndef JAMROD_SEGMENT_GRID_H
#define JAMROD_SEGMENT_GRID_H

#include <algorithm>
#include <cmath>
#include <utility>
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
    reach_ = reach;
    double hi[3], h = 0.0;
    for (int m = 0; m < 3; ++m) lo_[m] = hi[m] = x[m];
    for (int k = 0; k < n; ++k)
      for (int m = 0; m < 3; ++m) {
        lo_[m] = std::min(lo_[m], x[3 * k + m]);
        hi[m] = std::max(hi[m], x[3 * k + m]);
      }
    const int nseg = std::max(0, n - 1);
    seg_.resize(SEG * nseg);
    mid_built_.resize(3 * nseg);
    store_segments(x, nseg);
    store_bounds(x, nseg, h);
    for (int k = 0; k < nseg; ++k)
      for (int m = 0; m < 3; ++m) mid_built_[3 * k + m] = seg_[SEG * k + MID + m];
    h_built_ = h;
    // Wider cells than needed when the box is large for the polyline (a coiled core):
    // at most ~8 cells per segment, so building stays O(n).
    double volume = 1.0;
    for (int m = 0; m < 3; ++m) volume *= hi[m] - lo_[m] + 2.0 * (reach + h);
    cell_ = std::max(reach + h, std::cbrt(volume / (8.0 * std::max(1, n - 1))));
    inv_cell_ = 1.0 / cell_;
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
        if (pass == 0) cell_coords(&mid_built_[3 * k], c);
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
    // Each list sorted by its midpoints' coordinate along its widest axis (ties by index).
    std::vector<std::pair<double, int> > order;
    axis_.assign(ncells, 0);
    key_.resize(list_.size());
    for (long cell = 0; cell < ncells; ++cell) {
      const int b = start_[cell], e = start_[cell + 1];
      double widest = -1.0;
      for (int m = 0; m < 3; ++m) {
        double kmin = 1e300, kmax = -1e300;
        for (int idx = b; idx < e; ++idx) {
          kmin = std::min(kmin, mid_built_[3 * list_[idx] + m]);
          kmax = std::max(kmax, mid_built_[3 * list_[idx] + m]);
        }
        if (kmax - kmin > widest) {
          widest = kmax - kmin;
          axis_[cell] = m;
        }
      }
      order.clear();
      for (int idx = b; idx < e; ++idx) order.push_back(std::make_pair(mid_built_[3 * list_[idx] + axis_[cell]], list_[idx]));
      std::sort(order.begin(), order.end());
      for (size_t o = 0; o < order.size(); ++o) {
        list_[b + o] = order[o].second;
        key_[b + o] = order[o].first;
      }
    }
    move_ = 0.0;
    h_now_ = h;
  }

  // Nearest segment to p within reach: squared distance, or -1 when none is within reach
  // (then the caller scans every segment).
  double nearest(const double *p, int &kbest, double &tbest) const {
    return nearest_within(p, reach_, kbest, tbest);
  }

  // Moves the segments to the same polyline's new node positions x (as given to build, n
  // nodes) without binning them again: midpoints and half lengths are recomputed, the cells'
  // candidate lists kept. Returns the drift D = largest midpoint displacement since build()
  // + largest growth of a half length beyond build()'s longest. nearest_within(p, w) stays
  // exact for w + D <= reach: the nearest segment's midpoint at build() lay within
  // w + h + D <= cell of p, in p's 3 x 3 x 3 neighbourhood. (A caller builds with a margin in
  // reach and rebuilds when D exceeds it.)
  double refresh(const double *x) {
    const int nseg = (int)mid_built_.size() / 3;
    double h = 0.0;
    store_segments(x, nseg);
    store_bounds(x, nseg, h);
    double move2 = 0.0;
    for (int k = 0; k < nseg; ++k) {
      double dd[3];
      sub3(&seg_[SEG * k + MID], &mid_built_[3 * k], dd);
      move2 = std::max(move2, dot3(dd, dd));
    }
    move_ = std::sqrt(move2);
    h_now_ = h;
    return move_ + std::max(0.0, h - h_built_);
  }

  // Moves only what distance2() reads (node a, b - a, |b - a|^2) to the same polyline's new node
  // positions x: O(n) and cheaper than refresh(). The grid's bounds (midpoints, half lengths)
  // stay those of the last build() or refresh(), so nearest_within() and collect_within() need a
  // refresh() before they are asked again; distance2() and nearest_of() are exact at x.
  void move_nodes(const double *x) { store_segments(x, (int)mid_built_.size() / 3); }

  double reach() const { return reach_; }

  // Nearest of the candidate segments k[0 .. n) (n >= 1, ascending indices, stored as any
  // number type) to p: squared distance, segment and parameter, with distance2()'s arithmetic;
  // ties go to the lower index (the first strict minimum of the ascending list), as in a scan.
  template <class Index>
  double nearest_of(const double *p, const Index *k, int n, int &kbest, double &tbest) const {
    kbest = (int)k[0];
    double d2best = distance2(p, kbest, tbest);
    for (int j = 1; j < n; ++j) {
      double t;
      const int kj = (int)k[j];
      const double d2 = distance2(p, kj, t);
      if (d2 < d2best) {
        d2best = d2;
        kbest = kj;
        tbest = t;
      }
    }
    return d2best;
  }

  // Nearest segment to p if it lies within `within` (<= reach - drift): squared distance,
  // or -1. Exact lower bounds skip the rest (a margin of 1e-12 cell keeps round-off from
  // skipping a tie): candidate j is at least |p - mid_j| - half_j away, and at least
  // |p_a - key_j| - move - h away (key_j: its midpoint's coordinate along the list's axis a
  // when binned; move: the largest midpoint displacement since; h: the longest half length),
  // which grows along the sorted list away from p_a. So a point far from the polyline costs
  // a cell lookup and a short search (fix core/contact: most beads of a thick sleeve do not
  // touch the core).
  double nearest_within(const double *p, double within, int &kbest, double &tbest) const {
    kbest = -1;
    tbest = 0.0;
    Candidates cand;
    if (!candidates_of(p, cand)) return -1.0;
    const int len = cand.len, *lst = cand.list;
    const double *key = cand.key, pa = cand.pa;
    int lo = 0, hi = len;  // first key >= p_a
    while (lo < hi) {
      const int md = (lo + hi) >> 1;
      if (key[md] < pa) lo = md + 1;
      else hi = md;
    }
    const double slack = 1e-12 * cell_, pad = move_ + h_now_ + slack;
    Best best;
    best.d2 = within * within;
    best.d_slack = within + slack;
    best.d_pad = within + pad;
    best.k = -1;
    best.t = 0.0;
    for (int j = lo; j < len && key[j] - pa <= best.d_pad; ++j) consider(p, lst[j], slack, pad, best);
    for (int j = lo - 1; j >= 0 && pa - key[j] <= best.d_pad; --j) consider(p, lst[j], slack, pad, best);
    kbest = best.k;
    tbest = best.t;
    return best.k >= 0 ? best.d2 : -1.0;
  }

  // Every segment whose distance from p is at most `radius` (<= reach - drift; a few beyond
  // it by round-off may join: a superset is what callers need), into out[0 .. cap): their
  // count, or -1 when p is outside the grid or more than cap segments are that close.
  int collect_within(const double *p, double radius, int *out, int cap) const {
    Candidates cand;
    if (!candidates_of(p, cand)) return -1;
    const int len = cand.len, *lst = cand.list;
    const double *key = cand.key, pa = cand.pa;
    const double slack = 1e-12 * cell_, r_slack = radius + slack, r_pad = radius + move_ + h_now_ + slack;
    int count = 0;
    for (int j = 0; j < len; ++j) {
      if (std::fabs(key[j] - pa) > r_pad) continue;  // |p - mid| >= |p_a - key| - move > radius + h
      const int k = lst[j];
      const double *sg = &seg_[SEG * k];
      double pm[3];
      sub3(p, &sg[MID], pm);
      const double bound = r_slack + sg[HALF];
      if (dot3(pm, pm) > bound * bound) continue;
      double t;
      if (distance2(p, k, t) > r_slack * r_slack) continue;
      if (count == cap) return -1;
      out[count++] = k;
    }
    return count;
  }

  // Squared distance from p to segment k and the parameter of its nearest point: the
  // operations of nearest_on_segment() on the stored a, b - a and |b - a|^2 (the same bits).
  double distance2(const double *p, int k, double &t) const {
    const double *sg = &seg_[SEG * k];
    double ax[3], dv[3];
    sub3(p, &sg[A], ax);
    const double *ab = &sg[AB];
    const double l2 = sg[L2];
    t = l2 > 0.0 ? dot3(ax, ab) / l2 : 0.0;
    t = std::min(1.0, std::max(0.0, t));
    for (int m = 0; m < 3; ++m) dv[m] = ax[m] - t * ab[m];
    return dot3(dv, dv);
  }

 private:
  // Per segment, packed: midpoint (3), half length, node a (3), |b - a|^2, b - a (3), unused.
  enum { MID = 0, HALF = 3, A = 4, L2 = 7, AB = 8, SEG = 12 };

  struct Best {
    double d2, d_slack, d_pad, t;  // squared distance, distance + slack, distance + pad, parameter
    int k;
  };

  // Candidate segment k for p: skipped by its midpoint when it cannot beat the best, else
  // nearest_on_segment() with the stored a, b - a and |b - a|^2 (the same operations).
#if defined(__GNUC__)
  __attribute__((always_inline))
#endif
  inline void consider(const double *p, int k, double slack, double pad, Best &best) const {
    const double *s = &seg_[SEG * k];
    const double dx = p[0] - s[MID], dy = p[1] - s[MID + 1], dz = p[2] - s[MID + 2];
    const double bound = best.d_slack + s[HALF];
    if (dx * dx + dy * dy + dz * dz > bound * bound) return;
    double ax[3], dv[3];
    sub3(p, &s[A], ax);
    const double *ab = &s[AB];
    const double l2 = s[L2];
    double t = l2 > 0.0 ? dot3(ax, ab) / l2 : 0.0;
    t = std::min(1.0, std::max(0.0, t));
    for (int m = 0; m < 3; ++m) dv[m] = ax[m] - t * ab[m];
    const double d2 = dot3(dv, dv);
    // ties to the lower index, as the scan's first strict minimum
    if (d2 < best.d2 || (d2 == best.d2 && best.k >= 0 && k < best.k)) {
      const double d = std::sqrt(d2);
      best.d2 = d2;
      best.d_slack = d + slack;
      best.d_pad = d + pad;
      best.k = k;
      best.t = t;
    }
  }

  // What distance2() reads of each segment, from node positions x: node a, b - a, |b - a|^2.
  void store_segments(const double *x, int nseg) {
    for (int k = 0; k < nseg; ++k) {
      double *s = &seg_[SEG * k];
      const double *a = &x[3 * k], *b = &x[3 * k + 3];
      s[A] = a[0];
      s[A + 1] = a[1];
      s[A + 2] = a[2];
      sub3(b, a, &s[AB]);
      s[L2] = dot3(&s[AB], &s[AB]);
      s[SEG - 1] = 0.0;
    }
  }

  // The queries' bounds of each segment from node positions x: midpoint and half length;
  // h: the longest half length.
  void store_bounds(const double *x, int nseg, double &h) {
    h = 0.0;
    for (int k = 0; k < nseg; ++k) {
      double *s = &seg_[SEG * k];
      const double *a = &x[3 * k];
      for (int m = 0; m < 3; ++m) s[MID + m] = a[m] + 0.5 * s[AB + m];
      s[HALF] = 0.5 * std::sqrt(s[L2]);
      h = std::max(h, s[HALF]);
    }
  }

  // The candidate list of the cell holding p: its segments, their keys along the list's axis and
  // p's own coordinate on it; false outside the grid (farther than reach from every segment).
  struct Candidates {
    const int *list;
    const double *key;
    int len;
    double pa;
  };
  bool candidates_of(const double *p, Candidates &c) const {
    long cell = 0;
    for (int m = 0; m < 3; ++m) {
      const double u = (p[m] - lo_[m]) * inv_cell_;
      if (!(u >= 0.0 && u < dims_[m])) return false;
      cell = cell * dims_[m] + (long)u;
    }
    const int b = start_[cell];
    c.list = list_.data() + b;
    c.key = key_.data() + b;
    c.len = start_[cell + 1] - b;
    c.pa = p[axis_[cell]];
    return true;
  }

  void cell_coords(const double *p, int *ic) const {
    for (int m = 0; m < 3; ++m) ic[m] = std::min(dims_[m] - 1, std::max(0, (int)std::floor((p[m] - lo_[m]) / cell_)));
  }

  double reach_ = 0.0, cell_ = 1.0, inv_cell_ = 1.0, lo_[3] = {0, 0, 0};
  std::vector<double> seg_;        // per segment: SEG values (store_segments, store_bounds)
  std::vector<double> mid_built_;  // midpoints when binned (refresh() measures the drift from them)
  double h_built_ = 0.0;           // longest half length when binned
  int dims_[3] = {1, 1, 1};
  std::vector<int> home_;                 // per segment: the cell of its midpoint
  std::vector<int> start_, fill_, list_;  // compressed rows: candidates of cell c are list_[start_[c] .. start_[c+1])
  std::vector<int> axis_;                 // per cell: the axis its list is sorted along
  std::vector<double> key_;               // per list entry: the midpoint's coordinate along it when binned
  double move_ = 0.0, h_now_ = 0.0;       // largest midpoint displacement since binning; longest half length
};

}  // namespace jamrod

#endif
