#pragma once
/// \file
/// \brief MPI for `mpirun -n R impactkit montecarlo ...`: an MPI session and the
/// analysis::TrialDistributor over its ranks (the only place the toolkit touches MPI).
///
/// MPI is initialised only when this process was started by an MPI launcher (OpenMPI's mpirun
/// sets OMPI_COMM_WORLD_SIZE, PMIx launchers PMIX_RANK): a plain `impactkit montecarlo` runs
/// exactly as without MPI, without the ~1 s of an MPI singleton start-up. Without
/// IMPACTKIT_WITH_MPI at build time the session is always empty.

#include <memory>

#include "impactkit/analysis/monte_carlo.hpp"

namespace impactkit::cli {

class MpiSession {
 public:
  /// MPI_Init_thread (MPI_THREAD_FUNNELED: only the calling thread talks to MPI) when launched
  /// by mpirun; nothing otherwise. Throws std::runtime_error if MPI cannot give that level.
  MpiSession();
  /// MPI_Finalize (collective: every rank leaves through here, also on a failure that the study
  /// has broadcast to every rank).
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  /// The ranks of MPI_COMM_WORLD, or nullptr without MPI (this process alone).
  [[nodiscard]] analysis::TrialDistributor* distributor() const { return distributor_.get(); }
  /// This process's rank (0 without MPI): only rank 0 prints the summary line.
  [[nodiscard]] int rank() const { return distributor_ ? distributor_->rank() : 0; }

 private:
  std::unique_ptr<analysis::TrialDistributor> distributor_;
};

}  // namespace impactkit::cli
