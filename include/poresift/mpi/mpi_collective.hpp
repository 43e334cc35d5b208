#pragma once
// MPI for the front ends (the CLI's `mpirun -np N poresift percolate|reproduce`): the session
// (MPI_Init_thread .. MPI_Finalize) and run::Collective on MPI_COMM_WORLD, which the library's runs
// take (percolation/run.hpp, reproduce/reproduce.hpp). Only this folder includes <mpi.h>; it is
// built when CMake finds MPI (PORESIFT_WITH_MPI), and without it the library and the CLI run in
// one process as before.
//
// Only the thread that made the session calls MPI (MPI_THREAD_FUNNELED): the runs' worker
// threads never do.
#include <memory>

#include "poresift/run/collective.hpp"

namespace poresift::mpi {

// Whether an MPI launcher started this process (mpirun/mpiexec of Open MPI or MPICH, Slurm's srun
// with PMI/PMIx): its environment says so. A process started alone does not initialise MPI, so
// that the CLI starts as fast as before and needs no launcher.
bool launched() noexcept;

class Session {
 public:
  // MPI_Init_thread with MPI_THREAD_FUNNELED. Throws std::runtime_error if MPI cannot start.
  Session(int& argc, char**& argv);
  ~Session();  // MPI_Finalize
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // MPI_COMM_WORLD as a run::Collective (shared: a run keeps it while it lives).
  std::shared_ptr<run::Collective> world() const;

  // Ends every rank now (MPI_Abort), for a rank that cannot go on while the others wait.
  [[noreturn]] static void abort(int exit_code);

 private:
  std::shared_ptr<run::Collective> world_;
};

}  // namespace poresift::mpi
