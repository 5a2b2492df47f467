// Contact materials per pair of atom types: see contact_materials.h.
#include "contact_materials.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "error.h"
#include "fix_property_global.h"
#include "force.h"
#include "modify.h"

namespace jamrod {

namespace {
const char *HOOKE_NEEDS = "kn, kt, gamman_abs, gammat_abs, coefficientFriction";
const char *HERTZ_NEEDS = "youngsModulus, poissonsRatio, coefficientRestitution, coefficientFriction";
}  // namespace

PairMaterials::PairMaterials(LAMMPS_NS::LAMMPS *lmp, const char *style_) : Pointers(lmp), style(style_), width(1) {}

// The fix property/global holding `name` as `kind` (peratomtypepair: at least ntypes x ntypes
// values; peratomtype: ntypes); `needed` lists what the law reads.
LAMMPS_NS::FixPropertyGlobal *PairMaterials::find(const char *name, const char *kind, const char *law_name,
                                                  const char *needed) {
  char msg[640];
  const int nt = atom->ntypes;
  LAMMPS_NS::FixPropertyGlobal *prop = static_cast<LAMMPS_NS::FixPropertyGlobal *>(
      modify->find_fix_property(name, "property/global", kind, 0, 0, style.c_str(), false));
  if (!prop) {
    snprintf(msg, sizeof(msg), "%s: no 'fix property/global %s %s' found (law %s reads %s)", style.c_str(), name,
             kind, law_name, needed);
    error->all(FLERR, msg);
  }
  const bool pairs = strcmp(kind, "peratomtypepair") == 0;
  if (pairs && (prop->size_array_rows < nt || prop->size_array_cols < nt)) {
    snprintf(msg, sizeof(msg), "%s: property %s has %d x %d values, %d atom types need %d x %d", style.c_str(), name,
             prop->size_array_rows, prop->size_array_cols, nt, nt, nt);
    error->all(FLERR, msg);
  }
  if (!pairs && prop->size_vector < nt) {
    snprintf(msg, sizeof(msg), "%s: property %s has %d values, %d atom types need %d", style.c_str(), name,
             prop->size_vector, nt, nt);
    error->all(FLERR, msg);
  }
  return prop;
}

// A peratomtypepair property, per (i, j) at i * width + j.
std::vector<double> PairMaterials::pair_property(const char *name, const char *law_name, const char *needed) {
  LAMMPS_NS::FixPropertyGlobal *prop = find(name, "peratomtypepair", law_name, needed);
  std::vector<double> values(width * width, 0.0);
  for (int i = 1; i < width; ++i)
    for (int j = 1; j < width; ++j) values[i * width + j] = prop->compute_array(i - 1, j - 1);
  return values;
}

// A peratomtype property, per type at its index.
std::vector<double> PairMaterials::type_property(const char *name, const char *needed) {
  LAMMPS_NS::FixPropertyGlobal *prop = find(name, "peratomtype", "hertz", needed);
  std::vector<double> values(width, 0.0);
  for (int i = 1; i < width; ++i) values[i] = prop->compute_vector(i - 1);
  return values;
}

void PairMaterials::read(ContactLawKind law, const std::vector<int> &first, const std::vector<int> &second) {
  width = atom->ntypes + 1;
  const ContactMaterial none = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  table.assign(width * width, none);
  if (law == LAW_HOOKE) read_hooke();
  else read_hertz(first, second);
}

// Stiffnesses are in pressure units in LIGGGHTS: divided by nktv2p, as the pair converts them.
void PairMaterials::read_hooke() {
  const std::vector<double> kn = pair_property("kn", "hooke/stiffness", HOOKE_NEEDS);
  const std::vector<double> kt = pair_property("kt", "hooke/stiffness", HOOKE_NEEDS);
  const std::vector<double> gn = pair_property("gamman_abs", "hooke/stiffness", HOOKE_NEEDS);
  const std::vector<double> gt = pair_property("gammat_abs", "hooke/stiffness", HOOKE_NEEDS);
  const std::vector<double> mu = pair_property("coefficientFriction", "hooke/stiffness", HOOKE_NEEDS);
  for (int k = 0; k < width * width; ++k) {
    ContactMaterial &m = table[k];
    m.kn = kn[k] / force->nktv2p;
    m.kt = kt[k] / force->nktv2p;
    m.gn = gn[k];
    m.gt = gt[k];
    m.mu = mu[k];
  }
}

void PairMaterials::read_hertz(const std::vector<int> &first, const std::vector<int> &second) {
  char msg[640];
  const int nt = width - 1;
  const std::vector<double> rest = pair_property("coefficientRestitution", "hertz", HERTZ_NEEDS);
  const std::vector<double> mu = pair_property("coefficientFriction", "hertz", HERTZ_NEEDS);
  const std::vector<double> Y = type_property("youngsModulus", HERTZ_NEEDS);
  const std::vector<double> nu = type_property("poissonsRatio", HERTZ_NEEDS);
  for (int t = 1; t <= nt; ++t) {
    if (!first[t] && !second[t]) continue;
    if (!(Y[t] > 0.0) || !(nu[t] > -1.0 && nu[t] < 0.5 + 1e-12)) {
      snprintf(msg, sizeof(msg), "%s: atom type %d has youngsModulus %g Pa and poissonsRatio %g: need Y > 0, "
               "-1 < nu <= 0.5", style.c_str(), t, Y[t], nu[t]);
      error->all(FLERR, msg);
    }
  }
  for (int i = 1; i <= nt; ++i)
    for (int j = 1; j <= nt; ++j) {
      const int k = i * width + j;
      if (first[i] && second[j] && (!(rest[k] > 0.0 && rest[k] <= 1.0) || !(mu[k] >= 0.0))) {
        snprintf(msg, sizeof(msg), "%s: types %d-%d have coefficientRestitution %g and coefficientFriction %g: "
                 "need 0 < e <= 1, mu >= 0", style.c_str(), i, j, rest[k], mu[k]);
        error->all(FLERR, msg);
      }
      ContactMaterial &m = table[k];
      m.mu = mu[k];
      if (Y[i] > 0.0 && Y[j] > 0.0) {
        m.Y = effective_youngs(Y[i], nu[i], Y[j], nu[j]) / force->nktv2p;
        m.G = effective_shear(Y[i], nu[i], Y[j], nu[j]) / force->nktv2p;
      }
      m.beta = restitution_beta(rest[k]);
    }
}

}  // namespace jamrod
