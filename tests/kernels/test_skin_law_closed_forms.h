// test_skin_law's checks against closed forms (included once, by test_skin_law.cpp): the
// neo-Hookean sheet in uniaxial stretch, the closed-ended neo-Hookean tube, the discrete tube's
// pressure equilibrium, the small-strain limit; and the svk-file mode.
#include <string>

namespace {

// Homogeneous stretch of a flat reference (xy plane): l1 along x, l2 along y, then the rotation Q and
// a shift (any rigid placement: the laws must not care).
Mesh stretched(const Mesh &flat, double l1, double l2, const double Q[3][3]) {
  Mesh m = flat;
  const double shift[3] = {0.011, -0.004, 0.023};
  for (int i = 0; i < flat.nodes(); ++i) {
    const double p[3] = {l1 * flat.x[3 * i], l2 * flat.x[3 * i + 1], 0.0};
    kcheck::apply(Q, shift, p, &m.x[3 * i]);
  }
  return m;
}

void placement(double Q[3][3]) {
  const double axis[3] = {0.2, 0.7, -0.4};
  kcheck::rotation(axis, 1.1, Q);
}

// Resultant of the internal forces on the nodes where the reference coordinate k (0: x, 1: y) is at
// its largest, along Q e_k: minus the load that holds that edge (N per edge).
double edge_load(const Mesh &flat, const std::vector<double> &f, int k, const double Q[3][3]) {
  double top = -1e300, load = 0.0;
  for (int i = 0; i < flat.nodes(); ++i) top = std::max(top, flat.x[3 * i + k]);
  for (int i = 0; i < flat.nodes(); ++i)
    if (flat.x[3 * i + k] > top - 1e-12 * std::fabs(top))
      for (int m = 0; m < 3; ++m) load -= f[3 * i + m] * Q[m][k];
  return load;
}

// The lateral stretch that unloads the free sides (bisection on the kernel's side load to 1e-15) and the
// end load per reference width of a sheet stretched by l along x.
template <class Form>
void uniaxial(const Mesh &flat, const std::vector<Form> &forms, double l,
              double (*law)(const Form &, const double *, const double *, const double *, double *, double *, double *),
              double &l2, double &per_width) {
  double Q[3][3];
  placement(Q);
  std::vector<double> f;
  double lo = 0.3, hi = 1.0;
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    mesh_energy(forms, stretched(flat, l, mid, Q), f, law);
    (edge_load(flat, f, 1, Q) > 0.0 ? hi : lo) = mid;
  }
  l2 = 0.5 * (lo + hi);
  mesh_energy(forms, stretched(flat, l, l2, Q), f, law);
  double top = 0.0;
  for (int i = 0; i < flat.nodes(); ++i) top = std::max(top, flat.x[3 * i + 1]);
  per_width = edge_load(flat, f, 0, Q) / top;
}

// svk_cauchy in uniaxial stretch (l, l2 the free lateral stretch): sigma_11 = l E E11 / (l2 l3) with
// E11 = (l^2 - 1)/2 and the thickness stretch l3 = sqrt(1 - 2 nu E11) = l2 (E33 = E22 = -nu E11);
// sigma_22 = 0 and nothing along the normal. Round-off: 1e-12 of sigma_11.
void check_svk_cauchy(const Mesh &flat, double l, double l2) {
  double Q[3][3], lam, mu;
  placement(Q);
  svk_plane_stress_lame(YOUNGS, POISSON, lam, mu);
  const Mesh cur = stretched(flat, l, l2, Q);
  const std::vector<CstShape> shapes = shapes_of(flat);
  double e1[3], e2[3], sigma[3][3], c[3] = {0, 0, 0};
  sub3(cur.at(cur.tri[1]), cur.at(cur.tri[0]), e1);
  sub3(cur.at(cur.tri[2]), cur.at(cur.tri[0]), e2);
  svk_cauchy(shapes[0], lam, mu, e1, e2, sigma);
  double n[3];
  cross3(e1, e2, n);
  const double ln = kcheck::norm3(n), axis[3][3] = {{Q[0][0], Q[1][0], Q[2][0]}, {Q[0][1], Q[1][1], Q[2][1]},
                                                    {n[0] / ln, n[1] / ln, n[2] / ln}};
  for (int k = 0; k < 3; ++k)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) c[k] += axis[k][a] * sigma[a][b] * axis[k][b];
  const double E11 = 0.5 * (l * l - 1.0), want = l * YOUNGS * E11 / (l2 * std::sqrt(1.0 - 2.0 * POISSON * E11));
  const double err = kcheck::worst(std::fabs(c[0] / want - 1.0), kcheck::worst(std::fabs(c[1]), std::fabs(c[2])) / want);
  kcheck::check("svk_cauchy_uniaxial", err, 1e-12);
}

// Uniaxial stretch to 1.5, the free sides unloaded. Neo-Hookean: lateral stretch l^(-1/2), end load per
// reference width mu t0 (l - 1/l^2), thickness t0 l^(-1/2). St Venant-Kirchhoff (plane stress, S22 = 0):
// E22 = -nu E11, so l2 = sqrt(1 - nu (l^2 - 1)) and the load t0 E l (l^2 - 1)/2. Constant-strain
// triangles carry a homogeneous deformation exactly, so the kernels meet the closed forms to round-off
// and the bisection's 1e-15: tolerance 1e-10 (inside the 1 % a convergence study would need). Also the
// two laws' loads at the device's largest stretch, 1.233 (Green strain 0.26).
void check_uniaxial() {
  const double l = 1.5, mu = neo_hookean_shear_modulus(YOUNGS);
  const Mesh flat = kcheck::rect_sheet(5, 4, 2e-3, 1.5e-3);
  const std::vector<NeoHookeanForm> nh = nh_forms(flat, YOUNGS, THICK);
  const std::vector<SvkForm> svk = svk_forms(flat, YOUNGS, POISSON, THICK);
  double l2, per_width, s2, s_width;
  uniaxial(flat, nh, l, neo_hookean_triangle, l2, per_width);
  uniaxial(flat, svk, l, svk_triangle, s2, s_width);
  kcheck::value("neo_hookean_uniaxial_load_per_width", per_width);
  kcheck::check("neo_hookean_uniaxial_lateral", std::fabs(l2 - 1.0 / std::sqrt(l)), 1e-10);
  kcheck::check("neo_hookean_uniaxial_load", std::fabs(per_width / (mu * THICK * (l - 1.0 / (l * l))) - 1.0), 1e-10);
  kcheck::check("svk_uniaxial_lateral", std::fabs(s2 - std::sqrt(1.0 - POISSON * (l * l - 1.0))), 1e-10);
  kcheck::check("svk_uniaxial_load", std::fabs(s_width / (THICK * YOUNGS * l * (l * l - 1.0) / 2.0) - 1.0), 1e-10);
  check_svk_cauchy(flat, l, s2);
  uniaxial(flat, nh, 1.233, neo_hookean_triangle, l2, per_width);
  uniaxial(flat, svk, 1.233, svk_triangle, s2, s_width);
  kcheck::value("svk_over_neo_hookean_uniaxial_1.233", s_width / per_width);
  double Q[3][3];
  placement(Q);
  const Mesh cur = stretched(flat, l, 1.0 / std::sqrt(l), Q);
  double e1[3], e2[3], g[3];
  sub3(cur.at(cur.tri[1]), cur.at(cur.tri[0]), e1);
  sub3(cur.at(cur.tri[2]), cur.at(cur.tri[0]), e2);
  gram_entries(e1, e2, g);
  kcheck::check("neo_hookean_thickness",
                std::fabs(neo_hookean_thickness(nh[0], THICK, g) / (THICK / std::sqrt(l)) - 1.0), 1e-12);
}

// Cauchy stresses of a neo-Hookean sheet stretched by (l1, l2), by virtual work from the kernel's
// forces: sigma_i = l_i (dW/dl_i) / V0, dW/dl_i = -sum_n f_n . Q e_i (X_n . e_i) (x linear in l_i).
void virtual_work_stresses(const Mesh &flat, const std::vector<NeoHookeanForm> &forms, double l1, double l2,
                           const double Q[3][3], double &s1, double &s2) {
  std::vector<double> f;
  mesh_energy(forms, stretched(flat, l1, l2, Q), f, neo_hookean_triangle);
  double d1 = 0.0, d2 = 0.0, v0 = 0.0;
  for (int i = 0; i < flat.nodes(); ++i)
    for (int m = 0; m < 3; ++m) {
      d1 -= f[3 * i + m] * Q[m][0] * flat.x[3 * i];
      d2 -= f[3 * i + m] * Q[m][1] * flat.x[3 * i + 1];
    }
  for (const NeoHookeanForm &fm : forms) v0 += 2.0 * fm.coef / neo_hookean_shear_modulus(YOUNGS);
  s1 = l1 * d1 / v0;
  s2 = l2 * d2 / v0;
}

// The closed-ended thin tube (radius R, wall t0) inflated to hoop stretch lt, its axial stretch lz free:
// equilibrium of a cut, sigma_t = p r / t and sigma_z = p r / (2 t), r = lt R, t = t0 / (lt lz), with
// sigma_i = mu (l_i^2 - 1/(lt lz)^2) gives lt^2 - 2 lz^2 + 1/(lt lz)^2 = 0 (decreasing in lz: bisection)
// and p = mu t0 / R (lt^2 - 1/(lt lz)^2) / (lt^2 lz).
void tube_closed_form(double lt, double &lz, double &p) {
  double lo = 0.5, hi = 3.0;
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi), j = lt * mid;
    (lt * lt - 2.0 * mid * mid + 1.0 / (j * j) > 0.0 ? lo : hi) = mid;
  }
  lz = 0.5 * (lo + hi);
  const double R = 0.01, mu = neo_hookean_shear_modulus(YOUNGS), j = lt * lz;
  p = mu * THICK / R * (lt * lt - 1.0 / (j * j)) / (lt * lt * lz);
}

// At the tube's deformation (hoop along x of a flat patch, axial along y): the Cauchy stresses of
// neo_hookean_cauchy and of virtual work against mu (l_i^2 - 1/(lt lz)^2); then the kernel's own axial
// stretch (bisection on sigma_t - 2 sigma_z) and pressure sigma_t t / r against the closed form.
// Homogeneous deformations are exact for the triangles: tolerance 1e-10.
void check_tube_stresses() {
  const double lt = 1.3, R = 0.01, mu = neo_hookean_shear_modulus(YOUNGS);
  double lz, p;
  tube_closed_form(lt, lz, p);
  kcheck::value("tube_axial_stretch", lz);
  kcheck::value("tube_pressure_Pa", p);
  const Mesh flat = kcheck::rect_sheet(4, 4, 1e-3, 1.2e-3);
  const std::vector<NeoHookeanForm> forms = nh_forms(flat, YOUNGS, THICK);
  double Q[3][3];
  placement(Q);
  const double j = lt * lz, st = mu * (lt * lt - 1.0 / (j * j)), sz = mu * (lz * lz - 1.0 / (j * j));
  double s1, s2;
  virtual_work_stresses(flat, forms, lt, lz, Q, s1, s2);
  kcheck::check("tube_stresses_virtual_work", kcheck::worst(std::fabs(s1 / st - 1.0), std::fabs(s2 / sz - 1.0)), 1e-10);
  const Mesh cur = stretched(flat, lt, lz, Q);
  double e1[3], e2[3], sigma[3][3], c1 = 0.0, c2 = 0.0;
  sub3(cur.at(cur.tri[1]), cur.at(cur.tri[0]), e1);
  sub3(cur.at(cur.tri[2]), cur.at(cur.tri[0]), e2);
  neo_hookean_cauchy(forms[0], mu, e1, e2, sigma);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      c1 += Q[a][0] * sigma[a][b] * Q[b][0];
      c2 += Q[a][1] * sigma[a][b] * Q[b][1];
    }
  kcheck::check("tube_stresses_cauchy", kcheck::worst(std::fabs(c1 / st - 1.0), std::fabs(c2 / sz - 1.0)), 1e-12);
  double lo = 0.5, hi = 3.0;
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    virtual_work_stresses(flat, forms, lt, mid, Q, s1, s2);
    (s1 - 2.0 * s2 > 0.0 ? lo : hi) = mid;
  }
  const double lz_kernel = 0.5 * (lo + hi);
  virtual_work_stresses(flat, forms, lt, lz_kernel, Q, s1, s2);
  const double p_kernel = s1 * (THICK / (lt * lz_kernel)) / (lt * R);
  kcheck::check("tube_axial_stretch_free", std::fabs(lz_kernel / lz - 1.0), 1e-10);
  kcheck::check("tube_pressure", std::fabs(p_kernel / p - 1.0), 1e-10);
}

// The discrete tube of the bag's mesh (63 nodes a ring at R = 10 mm, bands sqrt(3)/2 of the node
// spacing) scaled to the closed form's (lt, lz): the pressure that holds a middle node, -f . r / (A n / 3
// summed over its triangles) . r, and the end ring's axial load over the pressure on the polygon's
// area (a closed end), against the closed form. The polygon departs from the circle by ~(pi/n)^2 / 6
// = 4e-4 in hoop curvature: tolerance 1 %.
void check_discrete_tube() {
  const int n = 63, rings = 9;
  const double R = 0.01, spacing = 2.0 * R * std::sin(PI / n), h = spacing * std::sqrt(3.0) / 2.0, lt = 1.3;
  double lz, p;
  tube_closed_form(lt, lz, p);
  const Mesh ref = kcheck::bag_cylinder(n, rings, R, h);
  Mesh cur = ref;
  for (int i = 0; i < ref.nodes(); ++i) {
    cur.x[3 * i] *= lz;
    cur.x[3 * i + 1] *= lt;
    cur.x[3 * i + 2] *= lt;
  }
  std::vector<double> f, area_n(cur.x.size(), 0.0);
  mesh_energy(nh_forms(ref, YOUNGS, THICK), cur, f, neo_hookean_triangle);
  for (int t = 0; t < cur.triangles(); ++t) {
    const int *v = &cur.tri[3 * t];
    double u[3], w[3], c[3];
    sub3(cur.at(v[1]), cur.at(v[0]), u);
    sub3(cur.at(v[2]), cur.at(v[0]), w);
    cross3(u, w, c);  // 2 A n
    for (int s = 0; s < 3; ++s)
      for (int m = 0; m < 3; ++m) area_n[3 * v[s] + m] += c[m] / 6.0;
  }
  const int mid = (rings / 2) * n;
  const double *x = cur.at(mid);
  const double r = std::sqrt(x[1] * x[1] + x[2] * x[2]), rhat[3] = {0.0, x[1] / r, x[2] / r};
  const double p_node = -dot3(&f[3 * mid], rhat) / dot3(&area_n[3 * mid], rhat);
  double axial = 0.0;
  for (int j = 0; j < n; ++j) axial += f[3 * ((rings - 1) * n + j)];  // the end ring's nodes: x component
  const double polygon = 0.5 * n * r * r * std::sin(2.0 * PI / n);
  kcheck::value("discrete_tube_pressure_Pa", p_node);
  kcheck::check("discrete_tube_pressure", std::fabs(p_node / p - 1.0), 0.01);
  kcheck::check("discrete_tube_closed_end", std::fabs(-axial / (p * polygon) - 1.0), 0.01);
}

// Small strain: neo-Hookean with mu = E/3 is linear plane stress with nu = 1/2, as St Venant-Kirchhoff
// (itself linear elasticity at small strain) with E and nu = 1/2. A random deformation of strain size
// eps (after a rigid turn of 0.7 rad): the relative difference of energies and of forces is O(eps), so it
// must fall tenfold from eps = 1e-3 to 1e-4 (within 10 %); the two laws' tangent moduli part at first
// order in the strain with a coefficient of a few (3.3 measured for the forces): bound 10 eps.
void check_small_strain(kcheck::Random &rnd) {
  const Mesh ref = random_patch(rnd, 1e-3);
  const std::vector<NeoHookeanForm> nh = nh_forms(ref, YOUNGS, THICK);
  const std::vector<SvkForm> lin = svk_forms(ref, YOUNGS, 0.5, THICK);
  double G[3][3], Q[3][3];
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) G[i][k] = rnd();
  const double axis[3] = {1.0, 2.0, 0.5};
  kcheck::rotation(axis, 0.7, Q);
  double de[2], df[2];
  const double eps[2] = {1e-3, 1e-4};
  for (int s = 0; s < 2; ++s) {
    Mesh cur = ref;
    for (int i = 0; i < ref.nodes(); ++i) {
      double y[3];
      for (int a = 0; a < 3; ++a) y[a] = ref.x[3 * i + a] + eps[s] * (G[a][0] * ref.x[3 * i] + G[a][1] * ref.x[3 * i + 1] + G[a][2] * ref.x[3 * i + 2]);
      const double zero[3] = {0, 0, 0};
      kcheck::apply(Q, zero, y, &cur.x[3 * i]);
    }
    std::vector<double> fn, fl;
    const double wn = mesh_energy(nh, cur, fn, neo_hookean_triangle), wl = mesh_energy(lin, cur, fl, svk_triangle);
    double diff = 0.0, scale = 0.0;
    for (size_t k = 0; k < fn.size(); ++k) {
      diff = kcheck::worst(diff, std::fabs(fn[k] - fl[k]));
      scale = kcheck::worst(scale, std::fabs(fl[k]));
    }
    de[s] = std::fabs(wn / wl - 1.0);
    df[s] = diff / scale;
  }
  kcheck::value("small_strain_energy_difference_1e-4", de[1]);
  kcheck::value("small_strain_force_difference_1e-4", df[1]);
  kcheck::check("small_strain_energy_order", std::fabs(de[0] / de[1] / 10.0 - 1.0), 0.1);
  kcheck::check("small_strain_force_order", std::fabs(df[0] / df[1] / 10.0 - 1.0), 0.1);
  kcheck::check("small_strain_energy", de[1] / 1e-4, 10.0);
  kcheck::check("small_strain_force", df[1] / 1e-4, 10.0);
}

int svk_file(const char *path) {
  FILE *in = std::fopen(path, "r");
  double youngs, poisson, thick;
  int n = 0, t = 0;
  if (!in || std::fscanf(in, " youngs %lf poisson %lf thickness %lf nodes %d", &youngs, &poisson, &thick, &n) != 4) {
    std::printf("error: cannot read %s\n", path);
    return 101;
  }
  Mesh ref, cur;
  for (int i = 0; i < n; ++i) {
    double v[6];
    if (std::fscanf(in, "%lf %lf %lf %lf %lf %lf", v, v + 1, v + 2, v + 3, v + 4, v + 5) != 6) return 102;
    ref.x.insert(ref.x.end(), v, v + 3);
    cur.x.insert(cur.x.end(), v + 3, v + 6);
  }
  if (std::fscanf(in, " triangles %d", &t) != 1) return 103;
  for (int k = 0; k < 3 * t; ++k) {
    int v;
    if (std::fscanf(in, "%d", &v) != 1) return 104;
    ref.tri.push_back(v);
  }
  std::fclose(in);
  cur.tri = ref.tri;
  std::vector<double> f;
  const double e = mesh_energy(svk_forms(ref, youngs, poisson, thick), cur, f, svk_triangle);
  std::printf("energy %.17g\n", e);
  for (int i = 0; i < n; ++i) std::printf("force %d %.17g %.17g %.17g\n", i, f[3 * i], f[3 * i + 1], f[3 * i + 2]);
  return 0;
}

}  // namespace
