// What the kernel test programs share: their output format, a seeded random source, small vector
// helpers and the triangle meshes they build (tests/test_skin_kernels.py runs them and reads the
// output).
//
// Output, one line per item:
//   check NAME ERROR TOLERANCE ok|FAIL   a measured error against its reference, and the bound
//                                        the program's comment justifies
//   value NAME NUMBER                    a measured number the docs quote (no bound)
// The program's exit status is the number of failed checks (capped at 100).
#ifndef JAMROD_TESTS_KERNEL_CHECK_H
#define JAMROD_TESTS_KERNEL_CHECK_H

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <utility>
#include <vector>

namespace kcheck {

static int failures = 0;

inline void check(const char *name, double error, double tolerance) {
  const bool ok = error <= tolerance;  // NaN fails
  if (!ok) ++failures;
  std::printf("check %s %.6e %.6e %s\n", name, error, tolerance, ok ? "ok" : "FAIL");
}

// The larger of a and b, NaN if either is (std::max(a, NaN) returns a: a NaN error would pass).
inline double worst(double a, double b) { return (a > b || a != a) ? a : b; }

// x if positive or NaN, else 0.
inline double positive_part(double x) { return x > 0.0 || x != x ? x : 0.0; }

inline void value(const char *name, double v) { std::printf("value %s %.10g\n", name, v); }

inline int exit_status() { return std::min(failures, 100); }

struct Random {
  std::mt19937_64 gen;
  std::uniform_real_distribution<double> uni;
  explicit Random(unsigned seed) : gen(seed), uni(-1.0, 1.0) {}
  double operator()() { return uni(gen); }  // uniform in [-1, 1)
  void vec(double *v, double scale) {
    for (int m = 0; m < 3; ++m) v[m] = scale * (*this)();
  }
};

inline double norm3(const double *a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

inline double dist3(const double *a, const double *b) {
  const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  return norm3(d);
}

// Rotation matrix about a unit axis (Rodrigues), and y = Q x + shift.
inline void rotation(const double *axis, double angle, double Q[3][3]) {
  const double n = norm3(axis);
  const double k[3] = {axis[0] / n, axis[1] / n, axis[2] / n};
  const double c = std::cos(angle), s = std::sin(angle);
  const double K[3][3] = {{0.0, -k[2], k[1]}, {k[2], 0.0, -k[0]}, {-k[1], k[0], 0.0}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double kk = 0.0;
      for (int m = 0; m < 3; ++m) kk += K[i][m] * K[m][j];
      Q[i][j] = (i == j ? 1.0 : 0.0) + s * K[i][j] + (1.0 - c) * kk;
    }
}

inline void apply(const double Q[3][3], const double *shift, const double *x, double *y) {
  for (int i = 0; i < 3; ++i) y[i] = Q[i][0] * x[0] + Q[i][1] * x[1] + Q[i][2] * x[2] + shift[i];
}

// A triangle mesh: node positions (3 per node) and triangles (3 node indices each, one orientation).
struct Mesh {
  std::vector<double> x;
  std::vector<int> tri;
  int nodes() const { return (int)x.size() / 3; }
  int triangles() const { return (int)tri.size() / 3; }
  const double *at(int i) const { return &x[3 * i]; }
};

// An interior edge a-b: triangle 1 = (a, b, c) runs a -> b, triangle 2 = (b, a, d) runs b -> a.
struct Hinge {
  int a, b, c, d;
};

// Every edge shared by two consistently oriented triangles; returns false if an edge is traversed
// twice in the same direction or shared by more than two triangles.
inline bool hinges_of(const Mesh &mesh, std::vector<Hinge> &out) {
  std::map<std::pair<int, int>, std::vector<std::pair<int, int> > > edges;  // (min, max) -> (triangle, slot)
  for (int t = 0; t < mesh.triangles(); ++t)
    for (int s = 0; s < 3; ++s) {
      const int i = mesh.tri[3 * t + s], j = mesh.tri[3 * t + (s + 1) % 3];
      edges[std::make_pair(std::min(i, j), std::max(i, j))].push_back(std::make_pair(t, s));
    }
  out.clear();
  for (std::map<std::pair<int, int>, std::vector<std::pair<int, int> > >::const_iterator it = edges.begin();
       it != edges.end(); ++it) {
    if (it->second.size() == 1) continue;
    if (it->second.size() > 2) return false;
    const int t1 = it->second[0].first, s1 = it->second[0].second;
    const int t2 = it->second[1].first, s2 = it->second[1].second;
    Hinge h;
    h.a = mesh.tri[3 * t1 + s1];
    h.b = mesh.tri[3 * t1 + (s1 + 1) % 3];
    h.c = mesh.tri[3 * t1 + (s1 + 2) % 3];
    if (mesh.tri[3 * t2 + s2] != h.b) return false;  // same direction: inconsistent orientation
    h.d = mesh.tri[3 * t2 + (s2 + 2) % 3];
    out.push_back(h);
  }
  return true;
}

// A flat sheet of staggered rows, the pattern of the bag's cylinder (jamrod/case/bag_mesh.py):
// nx nodes a apart in each of ny rows, rows dy apart, odd rows shifted by a/2; each band between
// rows is a strip of 2 (nx - 1) triangles, normals +z.
inline Mesh staggered_sheet(int nx, int ny, double a, double dy) {
  Mesh m;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.x.push_back(i * a + 0.5 * a * (j % 2));
      m.x.push_back(j * dy);
      m.x.push_back(0.0);
    }
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int p = j * nx + i, q = p + 1, u = p + nx, v = u + 1;
      const int even[6] = {p, q, u, q, v, u}, odd[6] = {p, v, u, p, q, v};
      const int *t = j % 2 == 0 ? even : odd;
      m.tri.insert(m.tri.end(), t, t + 6);
    }
  return m;
}

// A flat rectangle of nx x ny nodes (a apart along x, b along y), each cell split along the same
// diagonal, normals +z: straight edges whose nodes carry the boundary's tractions.
inline Mesh rect_sheet(int nx, int ny, double a, double b) {
  Mesh m;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      m.x.push_back(i * a);
      m.x.push_back(j * b);
      m.x.push_back(0.0);
    }
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int p = j * nx + i, q = p + 1, u = p + nx, v = u + 1;
      const int t[6] = {p, q, v, p, v, u};
      m.tri.insert(m.tri.end(), t, t + 6);
    }
  return m;
}

// The bag's pattern of cylinder (n nodes per ring, odd rings turned by half a step, bands of height
// h, the triangles of jamrod/case/bag_mesh.py), radius R, along x; outward normals.
inline Mesh bag_cylinder(int n, int rings, double R, double h) {
  Mesh m;
  for (int k = 0; k < rings; ++k)
    for (int j = 0; j < n; ++j) {
      const double a = 2.0 * 3.14159265358979323846 * (j + 0.5 * (k % 2)) / n;
      m.x.push_back(k * h);
      m.x.push_back(R * std::cos(a));
      m.x.push_back(R * std::sin(a));
    }
  for (int k = 0; k + 1 < rings; ++k)
    for (int j = 0; j < n; ++j) {
      const int jn = (j + 1) % n, lo = k * n, hi = (k + 1) * n;
      const int even[6] = {lo + j, lo + jn, hi + j, lo + jn, hi + jn, hi + j};
      const int odd[6] = {lo + j, lo + jn, hi + jn, lo + j, hi + jn, hi + j};
      m.tri.insert(m.tri.end(), k % 2 ? odd : even, (k % 2 ? odd : even) + 6);
    }
  for (int t = 0; t < m.triangles(); ++t) {
    const double *p = m.at(m.tri[3 * t]), *q = m.at(m.tri[3 * t + 1]), *r = m.at(m.tri[3 * t + 2]);
    double u[3], v[3], c[3];
    for (int m = 0; m < 3; ++m) {
      u[m] = q[m] - p[m];
      v[m] = r[m] - p[m];
    }
    c[0] = u[1] * v[2] - u[2] * v[1];
    c[1] = u[2] * v[0] - u[0] * v[2];
    c[2] = u[0] * v[1] - u[1] * v[0];
    if (c[1] * (p[1] + q[1] + r[1]) + c[2] * (p[2] + q[2] + r[2]) < 0.0) std::swap(m.tri[3 * t + 1], m.tri[3 * t + 2]);
  }
  return m;
}

// Reference lumped area of each node: a third of every adjacent triangle.
inline std::vector<double> lumped_areas(const Mesh &m) {
  std::vector<double> area(m.nodes(), 0.0);
  for (int t = 0; t < m.triangles(); ++t) {
    const double *p = m.at(m.tri[3 * t]), *q = m.at(m.tri[3 * t + 1]), *r = m.at(m.tri[3 * t + 2]);
    const double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    for (int s = 0; s < 3; ++s) area[m.tri[3 * t + s]] += norm3(c) / 6.0;
  }
  return area;
}

}  // namespace kcheck

#endif
