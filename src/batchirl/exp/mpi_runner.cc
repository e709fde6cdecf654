// The only file that includes mpi.h. Without BATCHIRL_WITH_MPI every process is a local cluster
// of size 1.
#include <cstdlib>

#include "batchirl/core/error.h"
#include "batchirl/exp/cluster.h"

#ifdef BATCHIRL_WITH_MPI
// The C API only: without these mpi.h pulls in the deprecated C++ bindings (libmpi_cxx).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace batchirl {
namespace {

class LocalCluster final : public Cluster {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  bool is_mpi() const override { return false; }
  void barrier() override {}
  [[noreturn]] void abort(int exit_code) override { std::exit(exit_code); }
};

#ifdef BATCHIRL_WITH_MPI
class MpiCluster final : public Cluster {
 public:
  MpiCluster() {
    int initialized = 0;
    MPI_Initialized(&initialized);
    require(!initialized, "mpi: MPI is already initialised in this process");
    require(MPI_Init(nullptr, nullptr) == MPI_SUCCESS, "mpi: MPI_Init failed");
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiCluster() override { MPI_Finalize(); }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  bool is_mpi() const override { return true; }
  void barrier() override {
    require(MPI_Barrier(MPI_COMM_WORLD) == MPI_SUCCESS, "mpi: MPI_Barrier failed");
  }
  [[noreturn]] void abort(int exit_code) override {
    MPI_Abort(MPI_COMM_WORLD, exit_code);
    std::exit(exit_code);  // MPI_Abort does not return; this keeps [[noreturn]] honest
  }

 private:
  int rank_ = 0, size_ = 1;
};
#endif

}  // namespace

bool mpi_built() {
#ifdef BATCHIRL_WITH_MPI
  return true;
#else
  return false;
#endif
}

bool launched_by_mpi() {
  // Open MPI's mpirun sets OMPI_COMM_WORLD_SIZE; PMIx-based launchers set PMIX_RANK, and
  // MPICH-style ones PMI_SIZE. Without one of them MPI_Init would start a singleton, which is
  // slow and pointless for a local run.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"}) {
    if (std::getenv(name) != nullptr) return true;
  }
  return false;
}

std::unique_ptr<Cluster> make_local_cluster() { return std::make_unique<LocalCluster>(); }

std::unique_ptr<Cluster> make_cluster() {
#ifdef BATCHIRL_WITH_MPI
  if (launched_by_mpi()) return std::make_unique<MpiCluster>();
#endif
  return make_local_cluster();
}

}  // namespace batchirl
