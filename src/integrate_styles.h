// Run styles (`run_style NAME`) of the plugin, added to LIGGGHTS 3.8 by name.
//
// LIGGGHTS 3.8 builds a run style in Update::new_integrate from a list of names compiled into
// libliggghts (style_integrate.h), with no map to add to (unlike the fix styles). The launcher
// defines that member function itself (integrate_styles.cpp): the library calls it through the
// dynamic linker's symbol table, so the launcher's definition is the one called (ELF symbol
// interposition, the executable's definitions come first). It builds the styles added here and
// hands every other name to the library's own definition.
#ifndef JAMROD_INTEGRATE_STYLES_H
#define JAMROD_INTEGRATE_STYLES_H

namespace LAMMPS_NS {
class Integrate;
class LAMMPS;
}  // namespace LAMMPS_NS

namespace jamrod {

typedef LAMMPS_NS::Integrate *(*IntegrateCreator)(LAMMPS_NS::LAMMPS *, int, char **);

// `run_style name ...` builds creator(lmp, narg, arg) with the arguments after the name.
void add_integrate_style(const char *name, IntegrateCreator creator);

}  // namespace jamrod

#endif
