#pragma once
/// \file
/// \brief MPI for `mpirun -n R impactkit montecarlo|robustness|bifurcation|basins ...`: an MPI
/// session and the analysis::StudyDistributor over its ranks (the one distributor of every
/// study, analysis/study_runner.hpp), from the plugin impactkit-mpi.so (mpi_plugin.hpp).
///
/// MPI is initialised only when this process was started by an MPI launcher (launchedByMpi: the
/// environment variables that OpenMPI's mpirun, PMIx and PMI launchers set): a plain
/// study command runs exactly as without MPI, without the ~1 s of an MPI singleton
/// start-up, and without loading the plugin or any MPI library. Every study command opens one
/// session first (montecarlo, robustness, bifurcation, basins). Without IMPACTKIT_WITH_MPI at
/// build time the session is always empty (and several ranks are refused).

#include <memory>

#include "impactkit/analysis/study_runner.hpp"

namespace impactkit::cli {

/// This process is an MPI rank: OMPI_COMM_WORLD_SIZE (OpenMPI's mpirun), PMIX_RANK (PMIx
/// launchers, srun --mpi=pmix) or PMI_SIZE (PMI-1/2 launchers: MPICH's hydra, srun) is set.
[[nodiscard]] bool launchedByMpi();

class MpiSession {
 public:
  /// When launched by MPI: loads impactkit-mpi.so beside the executable (RTLD_NOW |
  /// RTLD_GLOBAL) and initialises MPI through it (MPI_THREAD_FUNNELED). Nothing otherwise.
  /// Throws core::IoError (exit 4, one line, before any MPI call) when the plugin is missing,
  /// not loadable or of another version; std::runtime_error if MPI cannot give that level.
  MpiSession();
  /// MPI_Finalize through the plugin (collective: every rank leaves through here, also on a
  /// failure that the study has broadcast to every rank). The plugin stays loaded.
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  /// The ranks of MPI_COMM_WORLD, or nullptr without MPI (this process alone).
  [[nodiscard]] analysis::StudyDistributor* distributor() const { return distributor_; }
  /// This process's rank (0 without MPI): only rank 0 prints the summary line.
  [[nodiscard]] int rank() const { return distributor_ != nullptr ? distributor_->rank() : 0; }

 private:
  analysis::StudyDistributor* distributor_ = nullptr;  // owned by the plugin's close entry
  void (*close_)(analysis::StudyDistributor*) = nullptr;
};

}  // namespace impactkit::cli
