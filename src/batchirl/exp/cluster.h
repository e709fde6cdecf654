// Where a grid's cells run: one process (local), or one rank of an Open MPI job started by
// `mpirun -n K`. Only exp/mpi_runner.cc knows MPI; everything else sees this small interface, so
// the library builds the same with BATCHIRL_WITH_MPI off.
#pragma once

#include <memory>

namespace batchirl {

class Cluster {
 public:
  virtual ~Cluster() = default;
  virtual int rank() const = 0;  // 0 .. size()-1
  virtual int size() const = 0;
  virtual bool is_mpi() const = 0;
  // Blocks until every rank has reached it (a no-op locally).
  virtual void barrier() = 0;
  // Ends every rank at once with this exit code (after an error on one rank, so that the others
  // do not wait forever at a barrier). Locally it just exits.
  [[noreturn]] virtual void abort(int exit_code) = 0;
};

// True when this binary was built with BATCHIRL_WITH_MPI.
bool mpi_built();
// True when the process was started by an MPI launcher (Open MPI's / PMIx's rank variables).
bool launched_by_mpi();
// MPI (MPI_Init here, MPI_Finalize in the destructor) when built with it and started by mpirun;
// otherwise a single local process. At most one MPI cluster may exist per process.
std::unique_ptr<Cluster> make_cluster();
// Always the single local process.
std::unique_ptr<Cluster> make_local_cluster();

}  // namespace batchirl
