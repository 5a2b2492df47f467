// Per-atom state in a fix property/atom: see per_atom_state.h.
#include "per_atom_state.h"

#include <cstdio>
#include <vector>

#include "error.h"
#include "fix.h"
#include "fix_property_atom.h"
#include "modify.h"

namespace jamrod {

namespace {
const int MAX_VALUES = 32;
}

PerAtomState::PerAtomState(LAMMPS_NS::LAMMPS *lmp, const char *name_, int values, const double *initial,
                           bool restart_, bool ghosts_)
    : Pointers(lmp), name(name_), nvalues(values), restart(restart_), ghosts(ghosts_), fix(NULL) {
  if (values < 1 || values > MAX_VALUES) error->all(FLERR, "per-atom state: 1 to 32 values per atom");
  // %.17g: the initial values exactly, through force->numeric's text
  for (int k = 0; k < values; ++k) {
    char buf[40];
    snprintf(buf, sizeof(buf), "%.17g", initial[k]);
    initial_text[k] = buf;
  }
}

void PerAtomState::attach(LAMMPS_NS::Fix *owner) {
  id = std::string(owner->id) + "_" + name;
  const char *style = nvalues == 1 ? "scalar" : "vector";
  fix = static_cast<LAMMPS_NS::FixPropertyAtom *>(
      modify->find_fix_property(id.c_str(), "property/atom", style, 0, 0, owner->style, false));
  if (fix) return;
  std::vector<const char *> arg;
  arg.push_back(id.c_str());
  arg.push_back("all");
  arg.push_back("property/atom");
  arg.push_back(id.c_str());
  arg.push_back(style);
  arg.push_back(restart ? "yes" : "no");
  arg.push_back(ghosts ? "yes" : "no");
  arg.push_back("no");  // no reverse communication
  for (int k = 0; k < nvalues; ++k) arg.push_back(initial_text[k].c_str());
  fix = modify->add_fix_property_atom((int)arg.size(), const_cast<char **>(&arg[0]), owner->style);
  fix->set_internal();  // not an output of its own (dumps of property/atom fixes skip it)
}

void PerAtomState::detach() {
  if (fix && modify->find_fix(id.c_str()) >= 0) modify->delete_fix(id.c_str());
  fix = NULL;
}

double **PerAtomState::array() const { return fix->array_atom; }

double *PerAtomState::vector() const { return fix->vector_atom; }

void PerAtomState::forward_comm() { fix->do_forward_comm(); }

}  // namespace jamrod
