// Checks of src/shell_hinge.h (docs/skin.md, "Bending: dihedral hinges"); run by
// tests/test_skin_kernels.py. Usage: test_shell_hinge [STRIP_FILE]
//
// STRIP_FILE (written by the pytest from jamrod/case/bag_mesh.py): the bag's cylinder unrolled flat,
//   radius R
//   nodes N          then N lines "x s" (axial position, arc length R phi; m)
//   triangles M      then M lines "i j k" (0-based, the seam's triangles left out)
// References: central differences of the energy; the dihedral angle of a hinge built at a known
// angle; rigid motions; the plate's D kappa^2 / 2 per unit area of a cylinder; the analytic fastest
// mode of the equilateral lattice (docs/skin.md).
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <string>

#include "kernel_check.h"
#include "shell_hinge.h"

using namespace jamrod;
using kcheck::Mesh;
using kcheck::Hinge;

namespace {

const double PI = 3.14159265358979323846;

// Energy and forces of one hinge at positions p (4 x 3).
double hinge_energy(const HingeRest &rest, const double p[4][3], double f[4][3]) {
  for (int i = 0; i < 4; ++i)
    for (int m = 0; m < 3; ++m) f[i][m] = 0.0;
  return hinge_bending(rest, p[0], p[1], p[2], p[3], f[0], f[1], f[2], f[3]);
}

// Largest |force - central difference| over the largest force; step h = 1e-7 of the hinge's size:
// truncation (h/size)^2 ~ 1e-14, round-off of the energy ~1e-16 E / h ~ 1e-9 of a force.
double fd_error(const HingeRest &rest, double p[4][3], double size) {
  double f[4][3], fp[4][3], fmax = 0.0, err = 0.0;
  hinge_energy(rest, p, f);
  const double h = 1e-7 * size;
  for (int i = 0; i < 4; ++i)
    for (int m = 0; m < 3; ++m) {
      const double keep = p[i][m];
      p[i][m] = keep + h;
      const double ep = hinge_energy(rest, p, fp);
      p[i][m] = keep - h;
      const double em = hinge_energy(rest, p, fp);
      p[i][m] = keep;
      err = kcheck::worst(err, std::fabs(f[i][m] + (ep - em) / (2.0 * h)));
      fmax = kcheck::worst(fmax, std::fabs(f[i][m]));
    }
  return err / fmax;
}

// Net force over the largest force and net moment about the origin over (largest force x size).
void balance_errors(const double p[4][3], const double f[4][3], double size, double &ferr, double &merr) {
  double F[3] = {0, 0, 0}, M[3] = {0, 0, 0}, fmax = 0.0;
  for (int i = 0; i < 4; ++i) {
    double c[3];
    cross3(p[i], f[i], c);
    for (int m = 0; m < 3; ++m) {
      F[m] += f[i][m];
      M[m] += c[m];
    }
    fmax = kcheck::worst(fmax, kcheck::norm3(f[i]));
  }
  ferr = kcheck::norm3(F) / fmax;
  merr = kcheck::norm3(M) / (fmax * size);
}

void random_hinge(kcheck::Random &rnd, double p[4][3]) {
  const double base[4][3] = {{0, 0, 0}, {1e-3, 0, 0}, {0.4e-3, 0.9e-3, 0}, {0.6e-3, -0.8e-3, 0.3e-3}};
  for (int i = 0; i < 4; ++i)
    for (int m = 0; m < 3; ++m) p[i][m] = base[i][m] + 0.25e-3 * rnd();
}

// Forces against the energy's differences, force and moment balance, on random hinges bent from
// random (non-flat) references, on a hinge near a full fold (theta close to +-pi, across the
// wrap) and on one at a right-angle rest (the skin's rim on a cap).
void check_gradient(kcheck::Random &rnd) {
  const double D = 1e-4;
  double fd = 0.0, fbal = 0.0, mbal = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    double ref[4][3], cur[4][3], f[4][3];
    random_hinge(rnd, ref);
    random_hinge(rnd, cur);
    HingeRest rest;
    if (!hinge_rest(ref[0], ref[1], ref[2], ref[3], D, rest)) continue;
    fd = kcheck::worst(fd, fd_error(rest, cur, 1e-3));
    hinge_energy(rest, cur, f);
    double a, b;
    balance_errors(cur, f, 1e-3, a, b);
    fbal = kcheck::worst(fbal, a);
    mbal = kcheck::worst(mbal, b);
  }
  // rest 3.0 rad, current -3.0 rad: wrap(theta - theta0) = 0.283 rad, not -6.0
  const double fold_ref[4][3] = {{0, 0, 0}, {1e-3, 0, 0}, {0.3e-3, 1e-3, 0},
                                 {0.6e-3, -std::cos(3.0) * 1e-3, -std::sin(3.0) * 1e-3}};
  double fold_cur[4][3] = {{0, 0, 0}, {1e-3, 0, 0}, {0.3e-3, 1e-3, 0},
                           {0.6e-3, -std::cos(3.0) * 1e-3, std::sin(3.0) * 1e-3}};
  HingeRest rest;
  hinge_rest(fold_ref[0], fold_ref[1], fold_ref[2], fold_ref[3], D, rest);
  const double th = dihedral_angle(fold_cur[0], fold_cur[1], fold_cur[2], fold_cur[3]);
  kcheck::check("hinge_fold_wraps", std::fabs(wrap_angle(th - rest.theta0) - (2.0 * PI - 6.0)), 1e-12);
  fd = kcheck::worst(fd, fd_error(rest, fold_cur, 1e-3));
  double rim[4][3] = {{0, 0, 0}, {1e-3, 0, 0}, {0.5e-3, 0.9e-3, 0}, {0.5e-3, 0, -0.9e-3}};
  hinge_rest(rim[0], rim[1], rim[2], rim[3], D, rest);
  kcheck::check("hinge_right_angle_rest", std::fabs(rest.theta0 - 0.5 * PI), 1e-14);
  rim[3][1] = -0.2e-3;
  fd = kcheck::worst(fd, fd_error(rest, rim, 1e-3));
  kcheck::check("hinge_forces_fd", fd, 1e-6);
  kcheck::check("hinge_force_balance", fbal, 1e-12);
  kcheck::check("hinge_moment_balance", mbal, 1e-12);
}

// A hinge built at a known angle beta: edge along x, triangle 1 in the xy plane, wing d turned by
// beta about the edge (convex toward +z for beta > 0). atan2 keeps full precision at every angle
// (an acos of the normals' cosine loses half the digits near 0 and pi): tolerance 1e-14 rad.
void check_angle() {
  const double betas[] = {-PI + 1e-9, -3.0, -2.0, -1.0, -0.3, -1e-7, 0.0, 1e-7, 0.3, 1.0, 2.0, 3.0, PI - 1e-9, PI};
  double err = 0.0;
  for (double beta : betas) {
    const double a[3] = {0, 0, 0}, b[3] = {2e-3, 0, 0}, c[3] = {0.7e-3, 1e-3, 0};
    const double d[3] = {1.1e-3, -std::cos(beta) * 1.3e-3, -std::sin(beta) * 1.3e-3};
    err = kcheck::worst(err, std::fabs(wrap_angle(dihedral_angle(a, b, c, d) - beta)));
  }
  kcheck::check("hinge_angle_exact", err, 1e-14);
}

// A bent hinge moved rigidly (turned by 2.3 rad, shifted) from its reference: no energy, no force;
// and a deformed hinge turned rigidly: the same energy, forces turned with it. Round-off of the
// rotated coordinates ~1e-16 of the size: angle error below 1e-12 rad.
void check_rigid(kcheck::Random &rnd) {
  const double D = 1e-4, axis[3] = {0.3, -0.5, 0.8}, shift[3] = {0.02, -0.01, 0.005};
  double Q[3][3];
  kcheck::rotation(axis, 2.3, Q);
  double ref[4][3], moved[4][3], cur[4][3], turned[4][3], f[4][3], ft[4][3];
  random_hinge(rnd, ref);
  random_hinge(rnd, cur);
  for (int i = 0; i < 4; ++i) {
    kcheck::apply(Q, shift, ref[i], moved[i]);
    kcheck::apply(Q, shift, cur[i], turned[i]);
  }
  HingeRest rest;
  hinge_rest(ref[0], ref[1], ref[2], ref[3], D, rest);
  const double e_rigid = hinge_energy(rest, moved, f);
  double fmax = 0.0;
  for (int i = 0; i < 4; ++i) fmax = kcheck::worst(fmax, kcheck::norm3(f[i]));
  kcheck::check("hinge_rigid_energy", e_rigid / (0.5 * rest.stiffness), 1e-24);  // (dtheta)^2 < 1e-24
  kcheck::check("hinge_rigid_force", fmax / (rest.stiffness / 1e-3), 1e-12);   // k dtheta |g|, |g| ~ 1/size
  const double e_cur = hinge_energy(rest, cur, f);
  // the reference turned with the shape: a rigid motion of everything changes nothing
  HingeRest rest_turned;
  hinge_rest(moved[0], moved[1], moved[2], moved[3], D, rest_turned);
  const double e_turned = hinge_energy(rest_turned, turned, ft);
  double ferr = 0.0, fscale = 0.0;
  for (int i = 0; i < 4; ++i) {
    const double zero[3] = {0, 0, 0};
    double qf[3];
    kcheck::apply(Q, zero, f[i], qf);
    ferr = kcheck::worst(ferr, kcheck::dist3(qf, ft[i]));
    fscale = kcheck::worst(fscale, kcheck::norm3(f[i]));
  }
  kcheck::check("hinge_rotated_energy", std::fabs(e_turned - e_cur) / e_cur, 1e-10);
  kcheck::check("hinge_rotated_forces", ferr / fscale, 1e-10);
}

// Hinge energy of a mesh: per node, half of each incident hinge's energy; averaged over the nodes
// away from the boundary (every incident edge a hinge) per their lumped reference area. For a
// uniformly bent mesh each family of hinges carries the same energy, so this is the energy per
// unit area of the infinite mesh, free of the missing hinges at the boundary.
struct MeshHinges {
  std::vector<Hinge> hinges;
  std::vector<HingeRest> rest;
  std::vector<char> interior;
  std::vector<double> area;
};

MeshHinges mesh_hinges(const Mesh &ref, double D) {
  MeshHinges mh;
  if (!kcheck::hinges_of(ref, mh.hinges)) {
    std::printf("error: inconsistent mesh orientation\n");
    std::exit(101);
  }
  // a node of n triangles has 2 n (triangle, edge) slots; it is interior when its n edges are all
  // hinges, each hinge counting for the two slots of its two triangles
  std::vector<int> hinge_slots(ref.nodes(), 0), all_slots(ref.nodes(), 0);
  for (int t = 0; t < ref.triangles(); ++t)
    for (int s = 0; s < 3; ++s) all_slots[ref.tri[3 * t + s]] += 2;
  for (const Hinge &h : mh.hinges) {
    HingeRest r;
    hinge_rest(ref.at(h.a), ref.at(h.b), ref.at(h.c), ref.at(h.d), D, r);
    mh.rest.push_back(r);
    hinge_slots[h.a] += 2;
    hinge_slots[h.b] += 2;
  }
  mh.interior.assign(ref.nodes(), 0);
  for (int i = 0; i < ref.nodes(); ++i) mh.interior[i] = all_slots[i] > 0 && hinge_slots[i] == all_slots[i];
  mh.area = kcheck::lumped_areas(ref);
  return mh;
}

double energy_density(const MeshHinges &mh, const Mesh &cur) {
  std::vector<double> node_energy(cur.nodes(), 0.0);
  for (size_t k = 0; k < mh.hinges.size(); ++k) {
    const Hinge &h = mh.hinges[k];
    double f[4][3] = {{0}};
    const double e = hinge_bending(mh.rest[k], cur.at(h.a), cur.at(h.b), cur.at(h.c), cur.at(h.d), f[0], f[1], f[2], f[3]);
    node_energy[h.a] += 0.5 * e;
    node_energy[h.b] += 0.5 * e;
  }
  double e = 0.0, a = 0.0;
  for (int i = 0; i < cur.nodes(); ++i)
    if (mh.interior[i]) {
      e += node_energy[i];
      a += mh.area[i];
    }
  return e / a;
}

// The flat mesh wrapped isometrically onto a cylinder of curvature kappa whose curvature direction
// makes angle psi with x (its generators along the other in-plane direction), z = (cos(u kappa) - 1)/kappa.
Mesh bent(const Mesh &flat, double kappa, double psi, const double *origin) {
  Mesh m = flat;
  const double c = std::cos(psi), s = std::sin(psi);
  for (int i = 0; i < flat.nodes(); ++i) {
    const double x = flat.x[3 * i] - origin[0], y = flat.x[3 * i + 1] - origin[1];
    const double u = c * x + s * y, v = -s * x + c * y;
    const double uu = std::sin(kappa * u) / kappa, z = (std::cos(kappa * u) - 1.0) / kappa;
    m.x[3 * i] = origin[0] + c * uu - s * v;
    m.x[3 * i + 1] = origin[1] + s * uu + c * v;
    m.x[3 * i + 2] = z;
  }
  return m;
}

// Equilateral sheet bent to a cylinder in six directions: D kappa^2 / 2 per unit area. The hinge
// angle of the bent mesh matches the arc to O((kappa a)^2) = 1e-4 at kappa a = 0.01: tolerance 1e-4.
void check_equilateral_cylinder() {
  const double a = 1e-3, D = 2.5e-6, kappa = 10.0;
  const Mesh flat = kcheck::staggered_sheet(30, 30, a, a * std::sqrt(3.0) / 2.0);
  const MeshHinges mh = mesh_hinges(flat, D);
  const double origin[3] = {15 * a, 13 * a, 0};
  double err = 0.0;
  const double psis[] = {0.0, 30.0, 45.0, 60.0, 90.0, 137.0};
  for (double deg : psis) {
    const double w = energy_density(mh, bent(flat, kappa, deg * PI / 180.0, origin));
    err = kcheck::worst(err, std::fabs(w / (0.5 * D * kappa * kappa) - 1.0));
  }
  kcheck::check("hinge_equilateral_cylinder", err, 1e-4);
}

// The sheet on the quadric z = (k1 x^2 + k2 y^2)/2: sphere (k1 = k2) and saddle (k1 = -k2). The
// hinge model's energy is D/2 ((k1 + k2)^2 - 2 (1 - nu_h) k1 k2) with nu_h = -1/3 on the
// equilateral lattice whatever the material's nu (docs/skin.md): the value, to O((k a)^2) + the
// quadric's own departure from an isometric bending over the 3 a sampled ((3 k a)^2 = 8e-5), 1e-3.
void check_gaussian_term() {
  const double a = 1e-3, D = 2.5e-6, k = 3.0;
  const Mesh flat = kcheck::staggered_sheet(30, 30, a, a * std::sqrt(3.0) / 2.0);
  const MeshHinges mh = mesh_hinges(flat, D);
  const double signs[2] = {1.0, -1.0};
  const char *names[2] = {"hinge_nu_sphere", "hinge_nu_saddle"};
  for (int s = 0; s < 2; ++s) {
    Mesh m = flat;
    const double k1 = k, k2 = signs[s] * k;
    for (int i = 0; i < m.nodes(); ++i) {
      const double x = m.x[3 * i] - 15 * a, y = m.x[3 * i + 1] - 13 * a;
      m.x[3 * i + 2] = 0.5 * (k1 * x * x + k2 * y * y);
    }
    // the energy density near the centre: the nodes within 3 a of it
    MeshHinges local = mh;
    for (int i = 0; i < m.nodes(); ++i) {
      const double x = m.x[3 * i] - 15 * a, y = m.x[3 * i + 1] - 13 * a;
      local.interior[i] = local.interior[i] && x * x + y * y < 9 * a * a;
    }
    const double w = energy_density(local, m);
    const double nu = (w / (0.5 * D) - (k1 + k2) * (k1 + k2)) / (2.0 * k1 * k2) + 1.0;
    kcheck::value(names[s], nu);
    kcheck::check(names[s], std::fabs(nu + 1.0 / 3.0), 1e-3);
  }
}

}  // namespace

namespace {

Mesh read_strip(const char *path, double &radius) {
  Mesh m;
  FILE *f = std::fopen(path, "r");
  int n = 0, t = 0;
  char word[32];
  if (!f || std::fscanf(f, "%31s %lf", word, &radius) != 2 || std::strcmp(word, "radius") ||
      std::fscanf(f, "%31s %d", word, &n) != 2 || std::strcmp(word, "nodes")) {
    std::printf("error: cannot read the strip file %s\n", path);
    std::exit(102);
  }
  for (int i = 0; i < n; ++i) {
    double x, s;
    if (std::fscanf(f, "%lf %lf", &x, &s) != 2) std::exit(103);
    m.x.push_back(x);
    m.x.push_back(s);
    m.x.push_back(0.0);
  }
  if (std::fscanf(f, "%31s %d", word, &t) != 2 || std::strcmp(word, "triangles")) std::exit(104);
  for (int k = 0; k < 3 * t; ++k) {
    int v;
    if (std::fscanf(f, "%d", &v) != 1) std::exit(105);
    m.tri.push_back(v);
  }
  std::fclose(f);
  // one orientation: normals +z in the flat strip
  for (int k = 0; k < t; ++k) {
    const double *p = m.at(m.tri[3 * k]), *q = m.at(m.tri[3 * k + 1]), *r = m.at(m.tri[3 * k + 2]);
    if ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]) < 0.0) std::swap(m.tri[3 * k + 1], m.tri[3 * k + 2]);
  }
  return m;
}

// The bag's cylinder mesh unrolled: bent around its axis (the hoop direction, s), along its axis
// (x) and obliquely, each to D kappa^2 / 2 within 2 % (the bag's triangles are isoceles, within
// 0.4-0.7 % of equilateral: docs/skin.md gives the measured spread). Then the strip in its own
// curved shape (radius R, rest angles from it) bent further to 1/R + dkappa: D dkappa^2 / 2.
void check_bag_strip(const char *path) {
  double R = 0.0;
  const Mesh flat = read_strip(path, R);
  const double D = 2.5e-6;
  const MeshHinges mh = mesh_hinges(flat, D);
  double lo = 1e300, hi = 0.0, xmid = 0.0, smid = 0.0;
  for (int i = 0; i < flat.nodes(); ++i) {
    xmid += flat.x[3 * i] / flat.nodes();
    smid += flat.x[3 * i + 1] / flat.nodes();
  }
  const double origin[3] = {xmid, smid, 0.0};
  const double psis[] = {90.0, 0.0, 45.0, 30.0, 60.0};  // 90: the hoop (s) direction; 0: axial
  const char *names[] = {"hoop", "axial", "oblique45", "oblique30", "oblique60"};
  for (int k = 0; k < 5; ++k) {
    const double ratio = energy_density(mh, bent(flat, 1.0 / R, psis[k] * PI / 180.0, origin)) / (0.5 * D / (R * R));
    kcheck::value((std::string("hinge_bag_strip_") + names[k]).c_str(), ratio);
    lo = std::min(lo, ratio);
    hi = kcheck::worst(hi, ratio);
  }
  kcheck::check("hinge_bag_strip_cylinder", kcheck::worst(1.0 - lo, hi - 1.0), 0.02);
  // curved reference: the bag's own shape (hoop curvature 1/R), bent to 1/R +- 20 %
  const Mesh curved = bent(flat, 1.0 / R, 0.5 * PI, origin);
  const MeshHinges mc = mesh_hinges(curved, D);
  double err = 0.0;
  const double dks[] = {0.2 / R, -0.2 / R};
  for (double dk : dks) {
    const double ratio = energy_density(mc, bent(flat, 1.0 / R + dk, 0.5 * PI, origin)) / (0.5 * D * dk * dk);
    kcheck::value(dk > 0 ? "hinge_bag_curved_tighter" : "hinge_bag_curved_looser", ratio);
    err = kcheck::worst(err, std::fabs(ratio - 1.0));
  }
  kcheck::check("hinge_bag_curved_reference", err, 0.02);
}

// The periodic equilateral lattice (node (i, j) at i a1 + j a2, a1 = a (1, 0), a2 = a (1/2, sqrt 3/2),
// 12 x 12, a multiple of 3 so the K point fits): the out-of-plane stiffness K = -df_z/dz from the
// kernel's forces by central differences (exact to (eps/a)^2 = 1e-12, the forces being odd in z),
// its largest eigenvalue by power iteration, against 24 sqrt(3) D / a^2 (docs/skin.md, "Time step").
void check_fastest_mode() {
  const int n = 12, N = n * n;
  const double a = 1e-3, D = 2.5e-6, eps = 1e-6 * a;
  struct Periodic {
    int idx[4];
    double p[4][3];
  };
  std::vector<Periodic> hs;
  auto node = [&](int i, int j, double *p) {
    p[0] = a * (i + 0.5 * j);
    p[1] = a * 0.5 * std::sqrt(3.0) * j;
    p[2] = 0.0;
    return ((i % n + n) % n) + n * ((j % n + n) % n);
  };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int fam[3][8] = {{i, j, i + 1, j, i, j + 1, i + 1, j - 1},
                             {i, j, i, j + 1, i - 1, j + 1, i + 1, j},
                             {i + 1, j, i, j + 1, i, j, i + 1, j + 1}};
      for (int f = 0; f < 3; ++f) {
        Periodic h;
        for (int v = 0; v < 4; ++v) h.idx[v] = node(fam[f][2 * v], fam[f][2 * v + 1], h.p[v]);
        hs.push_back(h);
      }
    }
  HingeRest rest;
  hinge_rest(hs[0].p[0], hs[0].p[1], hs[0].p[2], hs[0].p[3], D, rest);
  std::vector<double> K(N * N, 0.0);
  for (int col = 0; col < N; ++col)
    for (const Periodic &h : hs) {
      double fz[2][4];
      for (int s = 0; s < 2; ++s) {
        double p[4][3], f[4][3] = {{0}};
        std::memcpy(p, h.p, sizeof(p));
        for (int v = 0; v < 4; ++v) p[v][2] = h.idx[v] == col ? (s ? -eps : eps) : 0.0;
        hinge_bending(rest, p[0], p[1], p[2], p[3], f[0], f[1], f[2], f[3]);
        for (int v = 0; v < 4; ++v) fz[s][v] = f[v][2];
      }
      for (int v = 0; v < 4; ++v) K[h.idx[v] * N + col] -= (fz[0][v] - fz[1][v]) / (2.0 * eps);
    }
  std::vector<double> x(N), y(N);
  kcheck::Random rnd(5);
  for (int i = 0; i < N; ++i) x[i] = rnd();
  double lambda = 0.0;
  for (int it = 0; it < 4000; ++it) {
    double xx = 0.0, xy = 0.0;
    for (int i = 0; i < N; ++i) {
      y[i] = 0.0;
      for (int j = 0; j < N; ++j) y[i] += K[i * N + j] * x[j];
      xx += x[i] * x[i];
      xy += x[i] * y[i];
    }
    lambda = xy / xx;
    const double ny = std::sqrt(std::inner_product(y.begin(), y.end(), y.begin(), 0.0));
    for (int i = 0; i < N; ++i) x[i] = y[i] / ny;
  }
  const double want = 24.0 * std::sqrt(3.0) * D / (a * a);
  kcheck::value("hinge_lattice_lambda_max_a2_over_D", lambda * a * a / D);
  kcheck::check("hinge_fastest_mode", std::fabs(lambda / want - 1.0), 1e-9);
}

}  // namespace

int main(int argc, char **argv) {
  kcheck::Random rnd(20240531);
  check_angle();
  check_gradient(rnd);
  check_rigid(rnd);
  check_equilateral_cylinder();
  check_gaussian_term();
  check_fastest_mode();
  if (argc > 1) check_bag_strip(argv[1]);
  return kcheck::exit_status();
}
