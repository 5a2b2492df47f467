// The materials of a granular contact between two groups of atoms, per pair of atom types, read
// from the `fix property/global` entries the pair style reads (one source of truth): what the
// contact laws of contact_laws.h take, for fix core/contact and the skin contact.
//
//   hooke/stiffness  kn, kt, gamman_abs, gammat_abs, coefficientFriction  (peratomtypepair)
//   hertz            youngsModulus, poissonsRatio (peratomtype); coefficientRestitution,
//                    coefficientFriction (peratomtypepair): Y*, G* (effective_youngs/_shear),
//                    beta (restitution_beta), mu
// Values a contact between the two groups can use must be physical; an error names the type,
// the property and the value.
#ifndef JAMROD_CONTACT_MATERIALS_H
#define JAMROD_CONTACT_MATERIALS_H

#include <string>
#include <vector>

#include "contact_laws.h"
#include "pointers.h"

namespace LAMMPS_NS {
class FixPropertyGlobal;
}

namespace jamrod {

enum ContactLawKind { LAW_HOOKE, LAW_HERTZ };

class PairMaterials : protected LAMMPS_NS::Pointers {
 public:
  PairMaterials(LAMMPS_NS::LAMMPS *lmp, const char *style);
  // first / second: per atom type (index 1..ntypes), nonzero when an atom of that body has it.
  void read(ContactLawKind law, const std::vector<int> &first, const std::vector<int> &second);
  const ContactMaterial &of(int ti, int tj) const { return table[ti * width + tj]; }
  const ContactMaterial *data() const { return table.data(); }
  int stride() const { return width; }  // table index of (ti, tj): ti * stride() + tj

 private:
  std::string style;
  int width;  // ntypes + 1
  std::vector<ContactMaterial> table;

  LAMMPS_NS::FixPropertyGlobal *find(const char *name, const char *kind, const char *law_name, const char *needed);
  std::vector<double> pair_property(const char *name, const char *law_name, const char *needed);
  std::vector<double> type_property(const char *name, const char *needed);
  void read_hooke();
  void read_hertz(const std::vector<int> &first, const std::vector<int> &second);
};

}  // namespace jamrod

#endif
