#ifndef JAMROD_REGISTER_STYLES_H
#define JAMROD_REGISTER_STYLES_H

namespace LAMMPS_NS { class LAMMPS; }

namespace jamrod {
// Adds the project's fix styles (chain/kelvinvoigt, vacuum/contact) to the
// style map of a freshly created LAMMPS instance, before any input is read.
void register_styles(LAMMPS_NS::LAMMPS *lmp);
}

#endif
