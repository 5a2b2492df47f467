// Per-atom state of a fix, kept in a `fix property/atom` of its own: LIGGGHTS carries it with
// the atoms between ranks (exchange), sorts it with them, writes it into restart files and reads
// it back, and sends it to the ghosts when asked, so the fix holds no per-atom buffers itself.
//
// The state's fix is named "<owner ID>_<name>" (ID and property name alike), in group all. A fix
// creates it in post_create(): then the owner is in the fix list and LIGGGHTS restores the
// state's per-atom values from a restart file read before (the state fix's ID and style are
// what it matches). The owner reads the values through array() / vector() at each use: the
// arrays move when the atoms' arrays grow.
#ifndef JAMROD_PER_ATOM_STATE_H
#define JAMROD_PER_ATOM_STATE_H

#include <string>

#include "pointers.h"

namespace LAMMPS_NS {
class Fix;
class FixPropertyAtom;
}  // namespace LAMMPS_NS

namespace jamrod {

class PerAtomState : protected LAMMPS_NS::Pointers {
 public:
  // `values` per atom, each starting at initial[k] (an atom created later too); `restart`: into
  // restart files; `ghosts`: forward_comm() sends them to the ghost atoms.
  PerAtomState(LAMMPS_NS::LAMMPS *lmp, const char *name, int values, const double *initial, bool restart,
               bool ghosts);
  // The state fix of `owner` (created, or found when the owner is defined again): in post_create().
  void attach(LAMMPS_NS::Fix *owner);
  // Removes the state fix with its owner (`unfix`): from the owner's pre_delete(true).
  void detach();
  // The same for a fix's states a and b (b may be NULL); detach only when unfixflag.
  static void attach(LAMMPS_NS::Fix *owner, PerAtomState *a, PerAtomState *b) {
    a->attach(owner);
    if (b) b->attach(owner);
  }
  static void detach(bool unfixflag, PerAtomState *a, PerAtomState *b) {
    if (!unfixflag) return;
    a->detach();
    if (b) b->detach();
  }
  bool attached() const { return fix != NULL; }

  double **array() const;   // values >= 2: per atom, `values` doubles
  double *vector() const;   // values == 1
  void forward_comm();      // owned values to the ghosts (ghosts yes)
  const std::string &fix_id() const { return id; }

 private:
  std::string name, id;
  int nvalues;
  std::string initial_text[32];
  bool restart, ghosts;
  LAMMPS_NS::FixPropertyAtom *fix;
};

}  // namespace jamrod

#endif
