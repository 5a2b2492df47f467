// Checks of src/skin_law.h (docs/skin.md, "Membrane laws"); run by tests/test_skin_kernels.py.
// Usage: test_skin_law                 the checks
//        test_skin_law svk-file PATH   energy and forces of the St Venant-Kirchhoff skin of PATH
//                                      (the comparison with fix membrane/bag itself), PATH:
//   youngs E poisson NU thickness T
//   nodes N        then N lines "X Y Z x y z" (reference, current; m)
//   triangles M    then M lines "i j k" (0-based)
// References: the textbook F, E, S route of St Venant-Kirchhoff; central differences of the
// energy; rigid motions; the closed forms of incompressible neo-Hookean sheets and tubes; linear
// plane stress at small strain; the pressure equilibrium of a discrete tube.
#include <cstdlib>
#include <cstring>
#include <string>

#include "kernel_check.h"
#include "skin_law.h"

using namespace jamrod;
using kcheck::Mesh;

namespace {

const double PI = 3.14159265358979323846;
const double YOUNGS = 1.4e6, POISSON = 0.49, THICK = 3e-4;  // the bag's latex skin

// Law-agnostic: energy of a triangle list, forces (3 per node) zeroed then added.
template <class Form>
double mesh_energy(const std::vector<Form> &forms, const Mesh &cur, std::vector<double> &f,
                   double (*law)(const Form &, const double *, const double *, const double *, double *, double *,
                                 double *)) {
  f.assign(cur.x.size(), 0.0);
  double e = 0.0;
  for (int t = 0; t < cur.triangles(); ++t) {
    const int i = cur.tri[3 * t], j = cur.tri[3 * t + 1], k = cur.tri[3 * t + 2];
    e += law(forms[t], cur.at(i), cur.at(j), cur.at(k), &f[3 * i], &f[3 * j], &f[3 * k]);
  }
  return e;
}

std::vector<CstShape> shapes_of(const Mesh &ref) {
  std::vector<CstShape> s(ref.triangles());
  for (int t = 0; t < ref.triangles(); ++t)
    if (!cst_shape(ref.at(ref.tri[3 * t]), ref.at(ref.tri[3 * t + 1]), ref.at(ref.tri[3 * t + 2]), s[t])) {
      std::printf("error: triangle %d has no area\n", t);
      std::exit(101);
    }
  return s;
}

std::vector<SvkForm> svk_forms(const Mesh &ref, double youngs, double poisson, double thick) {
  double lam, mu;
  svk_plane_stress_lame(youngs, poisson, lam, mu);
  const std::vector<CstShape> s = shapes_of(ref);
  std::vector<SvkForm> f(s.size());
  for (size_t t = 0; t < s.size(); ++t) svk_form(s[t], lam, mu, thick, f[t]);
  return f;
}

std::vector<NeoHookeanForm> nh_forms(const Mesh &ref, double youngs, double thick) {
  const std::vector<CstShape> s = shapes_of(ref);
  std::vector<NeoHookeanForm> f(s.size());
  for (size_t t = 0; t < s.size(); ++t) neo_hookean_form(s[t], neo_hookean_shear_modulus(youngs), thick, f[t]);
  return f;
}

// A random 3-D triangle pair (a small non-planar patch) and a deformation of ~20 % of it.
Mesh random_patch(kcheck::Random &rnd, double size) {
  Mesh m;
  const double base[4][3] = {{0, 0, 0}, {1, 0, 0}, {0.3, 0.9, 0}, {1.2, 1.0, 0.4}};
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) m.x.push_back(size * (base[i][k] + 0.15 * rnd()));
  const int t[6] = {0, 1, 2, 1, 3, 2};
  m.tri.assign(t, t + 6);
  return m;
}

Mesh perturbed(const Mesh &m, kcheck::Random &rnd, double amount) {
  Mesh c = m;
  for (size_t k = 0; k < c.x.size(); ++k) c.x[k] += amount * rnd();
  return c;
}

// Independent St Venant-Kirchhoff (Bonet and Wood, ch. 6): reference in a plane basis of its own
// (from E2, not E1 as the kernel), F = Ds Dm^-1, E = (F^T F - I)/2, S = lam trE I + 2 mu E, P = F S;
// W = A0 t (lam (tr E)^2 / 2 + mu E:E), dW/dDs = A0 t P Dm^-T (columns: dW/dx2, dW/dx3).
double svk_textbook(const double *X1, const double *X2, const double *X3, const double *x1, const double *x2,
                    const double *x3, double lam, double mu, double t, double f[3][3]) {
  double E1[3], E2[3], n[3], b1[3], b2[3];
  sub3(X2, X1, E1);
  sub3(X3, X1, E2);
  cross3(E1, E2, n);
  const double twice_area = kcheck::norm3(n), l2 = kcheck::norm3(E2);
  for (int m = 0; m < 3; ++m) {
    b1[m] = E2[m] / l2;
    n[m] /= twice_area;
  }
  cross3(b1, n, b2);
  const double Dm[2][2] = {{dot3(E1, b1), dot3(E2, b1)}, {dot3(E1, b2), dot3(E2, b2)}};
  const double det = Dm[0][0] * Dm[1][1] - Dm[0][1] * Dm[1][0];
  const double Di[2][2] = {{Dm[1][1] / det, -Dm[0][1] / det}, {-Dm[1][0] / det, Dm[0][0] / det}};
  double e1[3], e2[3], F[3][2];
  sub3(x2, x1, e1);
  sub3(x3, x1, e2);
  for (int m = 0; m < 3; ++m)
    for (int j = 0; j < 2; ++j) F[m][j] = e1[m] * Di[0][j] + e2[m] * Di[1][j];
  double E[2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) E[i][j] = 0.5 * (F[0][i] * F[0][j] + F[1][i] * F[1][j] + F[2][i] * F[2][j] - (i == j));
  const double trE = E[0][0] + E[1][1];
  double S[2][2], EE = 0.0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      S[i][j] = lam * trE * (i == j) + 2.0 * mu * E[i][j];
      EE += E[i][j] * E[i][j];
    }
  const double vol = 0.5 * twice_area * t;
  for (int m = 0; m < 3; ++m) {
    double P[2];
    for (int j = 0; j < 2; ++j) P[j] = F[m][0] * S[0][j] + F[m][1] * S[1][j];
    for (int c = 0; c < 2; ++c) {  // column c of P Dm^-T: sum_j P_j Di[c][j]
      const double g = vol * (P[0] * Di[c][0] + P[1] * Di[c][1]);
      f[c + 1][m] = -g;
    }
    f[0][m] = -f[1][m] - f[2][m];
  }
  return vol * (0.5 * lam * trE * trE + mu * EE);
}

void check_svk_textbook(kcheck::Random &rnd) {
  double lam, mu, ew = 0.0, fw = 0.0;
  svk_plane_stress_lame(YOUNGS, POISSON, lam, mu);
  for (int trial = 0; trial < 20; ++trial) {
    const Mesh ref = random_patch(rnd, 1e-3);
    const Mesh cur = perturbed(ref, rnd, 2e-4);
    std::vector<double> f;
    const std::vector<SvkForm> forms = svk_forms(ref, YOUNGS, POISSON, THICK);
    for (int t = 0; t < ref.triangles(); ++t) {
      const int *v = &ref.tri[3 * t];
      double fk[3][3] = {{0}}, ft[3][3];
      const double e = svk_triangle(forms[t], cur.at(v[0]), cur.at(v[1]), cur.at(v[2]), fk[0], fk[1], fk[2]);
      const double w = svk_textbook(ref.at(v[0]), ref.at(v[1]), ref.at(v[2]), cur.at(v[0]), cur.at(v[1]),
                                    cur.at(v[2]), lam, mu, THICK, ft);
      ew = kcheck::worst(ew, std::fabs(e - w) / w);
      double scale = 0.0, diff = 0.0;
      for (int i = 0; i < 3; ++i) {
        scale = kcheck::worst(scale, kcheck::norm3(ft[i]));
        diff = kcheck::worst(diff, kcheck::dist3(fk[i], ft[i]));
      }
      fw = kcheck::worst(fw, diff / scale);
    }
  }
  // the Gram form and F S are the same algebra in another order: round-off, ~1e-15
  kcheck::check("svk_energy_textbook", ew, 1e-12);
  kcheck::check("svk_forces_textbook", fw, 1e-12);
}

// Central differences, step 1e-7 of the size: truncation 1e-14, round-off ~1e-16 W / h ~ 1e-9.
template <class Form>
double fd_error(const std::vector<Form> &forms, Mesh cur, double size,
                double (*law)(const Form &, const double *, const double *, const double *, double *, double *,
                              double *)) {
  std::vector<double> f, g;
  mesh_energy(forms, cur, f, law);
  const double h = 1e-7 * size;
  double err = 0.0, scale = 0.0;
  for (size_t k = 0; k < cur.x.size(); ++k) {
    const double keep = cur.x[k];
    cur.x[k] = keep + h;
    const double ep = mesh_energy(forms, cur, g, law);
    cur.x[k] = keep - h;
    const double em = mesh_energy(forms, cur, g, law);
    cur.x[k] = keep;
    err = kcheck::worst(err, std::fabs(f[k] + (ep - em) / (2.0 * h)));
    scale = kcheck::worst(scale, std::fabs(f[k]));
  }
  return err / scale;
}

void check_gradients(kcheck::Random &rnd) {
  double svk = 0.0, nh = 0.0;
  for (int trial = 0; trial < 10; ++trial) {
    const Mesh ref = random_patch(rnd, 1e-3);
    const Mesh cur = perturbed(ref, rnd, 2e-4);
    svk = kcheck::worst(svk, fd_error(svk_forms(ref, YOUNGS, POISSON, THICK), cur, 1e-3, svk_triangle));
    nh = kcheck::worst(nh, fd_error(nh_forms(ref, YOUNGS, THICK), cur, 1e-3, neo_hookean_triangle));
  }
  kcheck::check("svk_forces_fd", svk, 1e-6);
  kcheck::check("neo_hookean_forces_fd", nh, 1e-6);
}

// The reference stores nothing; so does the reference moved rigidly (turned by 2.3 rad, shifted):
// energy below 1e-24 of E t h^2 (Gram entries' round-off ~1e-16 squared) and forces below 1e-12
// of E t h; a deformed shape turned rigidly keeps its energy and turns its forces.
template <class Form>
void check_rigid_law(const char *name, const std::vector<Form> &forms, const Mesh &ref, const Mesh &cur,
                     double (*law)(const Form &, const double *, const double *, const double *, double *, double *,
                                   double *)) {
  const double axis[3] = {0.3, -0.5, 0.8}, shift[3] = {0.02, -0.01, 0.005}, zero[3] = {0, 0, 0};
  double Q[3][3];
  kcheck::rotation(axis, 2.3, Q);
  Mesh moved = ref, turned = cur;
  for (int i = 0; i < ref.nodes(); ++i) {
    kcheck::apply(Q, shift, ref.at(i), &moved.x[3 * i]);
    kcheck::apply(Q, shift, cur.at(i), &turned.x[3 * i]);
  }
  std::vector<double> f, ft;
  const double scale_e = YOUNGS * THICK * 1e-6, scale_f = YOUNGS * THICK * 1e-3;
  double e0 = std::fabs(mesh_energy(forms, ref, f, law)), fmax = 0.0;
  for (double v : f) fmax = kcheck::worst(fmax, std::fabs(v));
  const double e1 = std::fabs(mesh_energy(forms, moved, f, law));
  for (double v : f) fmax = kcheck::worst(fmax, std::fabs(v));
  const std::string n(name);
  kcheck::check((n + "_rigid_energy").c_str(), kcheck::worst(e0, e1) / scale_e, 1e-24);
  kcheck::check((n + "_rigid_force").c_str(), fmax / scale_f, 1e-12);
  const double ec = mesh_energy(forms, cur, f, law), et = mesh_energy(forms, turned, ft, law);
  double ferr = 0.0, fs = 0.0;
  for (int i = 0; i < cur.nodes(); ++i) {
    double qf[3];
    kcheck::apply(Q, zero, &f[3 * i], qf);
    ferr = kcheck::worst(ferr, kcheck::dist3(qf, &ft[3 * i]));
    fs = kcheck::worst(fs, kcheck::norm3(&f[3 * i]));
  }
  kcheck::check((n + "_rotated_energy").c_str(), std::fabs(et - ec) / ec, 1e-10);
  kcheck::check((n + "_rotated_forces").c_str(), ferr / fs, 1e-10);
}

void check_rigid(kcheck::Random &rnd) {
  const Mesh ref = random_patch(rnd, 1e-3);
  const Mesh cur = perturbed(ref, rnd, 2e-4);
  check_rigid_law("svk", svk_forms(ref, YOUNGS, POISSON, THICK), ref, cur, svk_triangle);
  check_rigid_law("neo_hookean", nh_forms(ref, YOUNGS, THICK), ref, cur, neo_hookean_triangle);
}

}  // namespace

#include "test_skin_law_closed_forms.h"

int main(int argc, char **argv) {
  if (argc == 3 && std::strcmp(argv[1], "svk-file") == 0) return svk_file(argv[2]);
  kcheck::Random rnd(977);
  check_svk_textbook(rnd);
  check_gradients(rnd);
  check_rigid(rnd);
  check_uniaxial();
  check_tube_stresses();
  check_discrete_tube();
  check_small_strain(rnd);
  return kcheck::exit_status();
}
