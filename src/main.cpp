// build/liggghts-jamrod: Debian's LIGGGHTS 3.8.0 with the jamrod fix styles.
// Same command line as `liggghts` (-in, -var NAME VALUE, -log, -screen, ...).
// Exit code: 0 on success; LIGGGHTS errors (error->all/one) exit non-zero
// from inside the library.
#include <mpi.h>
#include <cstdio>

#include "lammps.h"
#include "input.h"
#include "register_styles.h"

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  {
    LAMMPS_NS::LAMMPS lmp(argc, argv, MPI_COMM_WORLD);
    jamrod::register_styles(&lmp);
    lmp.input->file();
  }
  MPI_Finalize();
  return 0;
}
