// test_skin_contact's checks of the one-contact rule on fine meshes and curved walls, and of the
// force spreading's balances (included once, by test_skin_contact.cpp).
#include <algorithm>

namespace {

// A 1 mm bead pressed 0.2 mm into a sheet of 0.2 mm facets: it reaches some 30 facets, takes one
// contact whose overlap is the plane's exact r + t/2 - height; the choice is the same, bit for bit,
// whatever the candidates' order.
void check_one_contact(kcheck::Random &rnd) {
  const double a = 2e-4;
  Surface s(kcheck::staggered_sheet(30, 30, a, a * std::sqrt(3.0) / 2.0));
  const double height = BEAD + HALF_T - 2e-4, p[3] = {14.3 * a, 12.1 * a, height};
  int facet;
  const SkinContact sc = s.contact(p, BEAD, facet);
  int reached = 0;
  for (int t = 0; t < s.mesh.triangles(); ++t) {
    ClosestPoint cp;
    const int *v = &s.mesh.tri[3 * t];
    closest_point_on_triangle(p, s.mesh.at(v[0]), s.mesh.at(v[1]), s.mesh.at(v[2]), cp);
    reached += std::sqrt(cp.dist2) < BEAD + HALF_T;
  }
  kcheck::value("contact_facets_reached", reached);
  kcheck::check("contact_spans_many_facets", reached >= 20 ? 0.0 : 1.0, 0.0);
  kcheck::check("contact_one_overlap_exact", std::fabs(sc.overlap - (BEAD + HALF_T - height)) / BEAD, 1e-12);
  // the candidates shuffled, and with ties: a point over an edge, exactly between two facets
  std::vector<int> order(s.mesh.triangles());
  for (size_t k = 0; k < order.size(); ++k) order[k] = (int)k;
  double bits = 0.0;
  const double *u = s.mesh.at(12 * 30 + 14), *w = s.mesh.at(12 * 30 + 15);
  const double over_edge[3] = {0.5 * (u[0] + w[0]), 0.5 * (u[1] + w[1]), height};
  const double *probes[2] = {p, over_edge};
  for (int pr = 0; pr < 2; ++pr)
    for (int trial = 0; trial < 5; ++trial) {
      std::shuffle(order.begin(), order.end(), rnd.gen);
      std::vector<int> idx, key;
      for (int k : order) {
        idx.insert(idx.end(), &s.mesh.tri[3 * k], &s.mesh.tri[3 * k] + 3);
        key.push_back(k);
      }
      ClosestPoint a1, a2;
      const int k1 = nearest_facet(probes[pr], &s.x[0], &s.mesh.tri[0], &s.key[0], s.mesh.triangles(), a1);
      const int k2 = nearest_facet(probes[pr], &s.x[0], &idx[0], &key[0], (int)key.size(), a2);
      bits += (key[k2] != s.key[k1]) + (std::memcmp(a1.q, a2.q, sizeof(a1.q)) != 0) +
              (std::memcmp(a1.w, a2.w, sizeof(a1.w)) != 0);
    }
  kcheck::check("contact_order_independent", bits, 0.0);
}

// Largest minus smallest overlap of a bead moved around the inside of a wall at a constant distance
// rho from the axis, the wall a mesh of n nodes a ring (samples: ns angles over one angular step,
// nx axial positions over two bands, in the mesh's middle).
double wall_roughness(const Surface &s, int n, double h, double rho, int ns, int nx, int rings) {
  double lo = 1e300, hi = -1e300;
  for (int ix = 0; ix <= nx; ++ix)
    for (int k = 0; k <= ns; ++k) {
      const double phi = 2.0 * PI * k / (n * (double)ns), x = (rings / 2 - 1) * h + 2.0 * h * ix / std::max(nx, 1);
      const double p[3] = {x, rho * std::cos(phi), rho * std::sin(phi)};
      int facet;
      const SkinContact sc = s.contact(p, BEAD, facet);
      lo = std::min(lo, sc.overlap);
      hi = kcheck::worst(hi, sc.overlap);
    }
  return hi - lo;
}

// A prism of n flat facets inscribed in the circle R (nodes on it): a bead inside at rho meets the
// facet nearest in angle at distance R cos(pi/n) - rho cos(psi), so its overlap varies by exactly
// rho (1 - cos(pi/n)) = rho pi^2 / (2 n^2) (1 + O(n^-2)): the wall's roughness, converging as h^2.
// Sampled at psi = 0 and pi/n exactly: tolerance 1e-9 (round-off of the centimetre coordinates).
void check_polygon_roughness() {
  const double R = 0.01, rho = R - BEAD - HALF_T + 5e-5;
  double err = 0.0, prev = 0.0;
  const int ns[3] = {32, 64, 128};
  for (int q = 0; q < 3; ++q) {
    const int n = ns[q];
    Mesh m;
    const double h = 2.0 * R * std::sin(PI / n);
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < n; ++j) {
        m.x.push_back(k * h);
        m.x.push_back(R * std::cos(2.0 * PI * j / n + PI / n));  // a facet's middle at angle 0
        m.x.push_back(R * std::sin(2.0 * PI * j / n + PI / n));
      }
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < n; ++j) {
        const int a = k * n + j, b = k * n + (j + 1) % n, c = a + n, d = b + n;
        const int t[6] = {a, b, d, a, d, c};
        m.tri.insert(m.tri.end(), t, t + 6);
      }
    const Surface s(m);
    const double r = wall_roughness(s, n, h, rho, 2, 0, 4);
    err = kcheck::worst(err, std::fabs(r / (rho * (1.0 - std::cos(PI / n))) - 1.0));
    if (q > 0) kcheck::value(n == 64 ? "contact_prism_roughness_ratio_32_64" : "contact_prism_roughness_ratio_64_128", prev / r);
    prev = r;
  }
  kcheck::check("contact_prism_roughness", err, 1e-9);
}

// The bag's own wall (its staggered rings, 63 nodes at R = 10 mm, node spacing 1 mm) and the same
// with the spacing halved: the roughness is measured on a fine grid, and falls fourfold (h^2) when
// the spacing halves, within 10 % (the grid's sampling of the extremes).
void check_bag_roughness() {
  const double R = 0.01, rho = R - BEAD - HALF_T + 5e-5;
  double r[2];
  for (int q = 0; q < 2; ++q) {
    const int n = 63 * (q + 1), rings = 8 * (q + 1);
    const double h = 2.0 * R * std::sin(PI / n) * std::sqrt(3.0) / 2.0;
    const Surface s(kcheck::bag_cylinder(n, rings, R, h));
    r[q] = wall_roughness(s, n, h, rho, 24, 24, rings);
  }
  kcheck::value("contact_bag_wall_roughness_m", r[0]);
  kcheck::value("contact_bag_wall_roughness_half_spacing_m", r[1]);
  kcheck::check("contact_bag_roughness_order", std::fabs(r[0] / r[1] / 4.0 - 1.0), 0.1);
}

// A random facet and bead (its nearest point on the face, an edge or a vertex), a random force on
// the bead, random velocities and spin: force and moment (about an origin 3 cm away) balance, and
// the contact forces' power F . v_b + T . omega + sum f_i . v_i equals F . v_rel (round-off: 1e-12).
struct Scene {
  double x[3][3], c[3], vb[3], omega[3], v[3][3], F[3];
};

Scene random_scene(kcheck::Random &rnd) {
  Scene s;
  const double origin[3] = {0.03, -0.02, 0.01};
  for (int i = 0; i < 3; ++i) {
    rnd.vec(s.x[i], A);
    for (int m = 0; m < 3; ++m) s.x[i][m] += origin[m];
    rnd.vec(s.v[i], 0.1);
  }
  rnd.vec(s.c, 1.5 * A);
  for (int m = 0; m < 3; ++m) s.c[m] += origin[m];
  rnd.vec(s.vb, 0.1);
  rnd.vec(s.omega, 100.0);
  rnd.vec(s.F, 0.05);
  return s;
}

void check_balance(kcheck::Random &rnd) {
  double ferr = 0.0, merr = 0.0, perr = 0.0, mass_err = 0.0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Scene s = random_scene(rnd);
    ClosestPoint cp;
    closest_point_on_triangle(s.c, s.x[0], s.x[1], s.x[2], cp);
    SkinContact sc;
    skin_contact(s.c, BEAD, HALF_T, s.x[0], s.x[1], s.x[2], cp, sc);
    skin_contact_velocity(sc, s.vb, s.omega, s.v[0], s.v[1], s.v[2]);
    double T[3] = {0, 0, 0}, f[3][3] = {{0}};
    spread_skin_reaction(sc, s.F, T, f[0], f[1], f[2]);
    double sumf[3], mom[3], cr[3];
    cross3(s.c, s.F, mom);
    double power = dot3(s.F, s.vb) + dot3(T, s.omega), scale_p = kcheck::norm3(s.F) * 0.1;
    for (int m = 0; m < 3; ++m) {
      sumf[m] = s.F[m] + f[0][m] + f[1][m] + f[2][m];
      mom[m] += T[m];
    }
    for (int i = 0; i < 3; ++i) {
      cross3(s.x[i], f[i], cr);
      for (int m = 0; m < 3; ++m) mom[m] += cr[m];
      power += dot3(f[i], s.v[i]);
    }
    const double fs = kcheck::norm3(s.F), lever = kcheck::norm3(s.c);
    ferr = kcheck::worst(ferr, kcheck::norm3(sumf) / fs);
    merr = kcheck::worst(merr, kcheck::norm3(mom) / (fs * lever));
    perr = kcheck::worst(perr, std::fabs(power - dot3(s.F, sc.v_rel)) / (scale_p + fs * 100.0 * A));
    // the effective mass: the relative acceleration of the bead and the skin's point q under the
    // pair of forces, F on the bead and the spread reaction on nodes of masses 1, 2, 3 x 1e-5 kg
    const double mb = 4e-6, m[3] = {1e-5, 2e-5, 3e-5};
    double arel[3];
    for (int k = 0; k < 3; ++k)
      arel[k] = s.F[k] / mb - (sc.weight[0] * f[0][k] / m[0] + sc.weight[1] * f[1][k] / m[1] + sc.weight[2] * f[2][k] / m[2]);
    const double mstar = skin_contact_mass(sc, mb, m[0], m[1], m[2]);
    mass_err = kcheck::worst(mass_err, std::fabs(mstar * kcheck::norm3(arel) / fs - 1.0));
  }
  kcheck::check("contact_force_balance", ferr, 1e-12);
  kcheck::check("contact_moment_balance", merr, 1e-12);
  kcheck::check("contact_power", perr, 1e-12);
  kcheck::check("contact_effective_mass", mass_err, 1e-12);
}

// The normal relative velocity is minus the overlap's rate: delta(t) with every point moved by its
// velocity (the bead's spin does not change delta), central difference over +-1e-9 s (moves of
// 1e-10 m on a 1e-3 m scene: truncation 1e-14, round-off 1e-16 delta / dt): tolerance 1e-6.
void check_rates(kcheck::Random &rnd) {
  double err = 0.0;
  int features[7] = {0};
  for (int trial = 0; trial < 300; ++trial) {
    const Scene s = random_scene(rnd);
    const double dt = 1e-9;
    double deltas[2];
    SkinContact sc;
    for (int sgn = 0; sgn < 2; ++sgn) {
      const double t = sgn ? -dt : dt;
      double x[3][3], c[3];
      for (int m = 0; m < 3; ++m) {
        c[m] = s.c[m] + t * s.vb[m];
        for (int i = 0; i < 3; ++i) x[i][m] = s.x[i][m] + t * s.v[i][m];
      }
      ClosestPoint cp;
      closest_point_on_triangle(c, x[0], x[1], x[2], cp);
      SkinContact st;
      skin_contact(c, BEAD, HALF_T, x[0], x[1], x[2], cp, st);
      deltas[sgn] = st.overlap;
    }
    ClosestPoint cp;
    closest_point_on_triangle(s.c, s.x[0], s.x[1], s.x[2], cp);
    skin_contact(s.c, BEAD, HALF_T, s.x[0], s.x[1], s.x[2], cp, sc);
    skin_contact_velocity(sc, s.vb, s.omega, s.v[0], s.v[1], s.v[2]);
    features[sc.feature] += 1;
    const double rate = (deltas[0] - deltas[1]) / (2.0 * dt);
    err = kcheck::worst(err, std::fabs(rate + dot3(sc.normal, sc.v_rel)) / 0.3);
  }
  kcheck::check("contact_normal_rate", err, 1e-6);
  int face = features[FACET_FACE] > 0, edge = features[FACET_EDGE_AB] + features[FACET_EDGE_BC] + features[FACET_EDGE_CA] > 0;
  int vertex = features[FACET_VERTEX_A] + features[FACET_VERTEX_B] + features[FACET_VERTEX_C] > 0;
  kcheck::check("contact_rates_every_kind", 3 - face - edge - vertex, 0.0);
}

}  // namespace
