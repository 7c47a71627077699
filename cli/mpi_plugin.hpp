#pragma once
/// \file
/// \brief The MPI plugin impactkit-mpi.so: every call into OpenMPI lives in this shared object
/// beside the executable (cli/mpi_plugin/*.cpp), which the executable opens with dlopen only in
/// a process that an MPI launcher started (study_mpi.hpp, launchedByMpi). The executable
/// links no MPI library, so a process that is not a rank maps none of OpenMPI's ~10 libraries at
/// start-up (docs/benchmarks.md, "Start-up with MPI built in"). Not part of any library's API.
///
/// The plugin is opened with RTLD_NOW | RTLD_GLOBAL: OpenMPI dlopens its own components
/// (mca_*.so), which resolve libmpi's and libopen-pal's symbols from the global scope.

#include "impactkit/analysis/study_runner.hpp"

namespace impactkit::cli {

/// The plugin's file name, looked up in the directory of /proc/self/exe.
inline constexpr const char* kMpiPluginName = "impactkit-mpi.so";

/// "impactkit_mpi_open_v1": MPI_Init_thread (MPI_THREAD_FUNNELED: only the calling thread talks to
/// MPI) and the analysis::StudyDistributor over MPI_COMM_WORLD's ranks, owned by the caller until
/// it hands it to the close entry. Throws std::runtime_error if MPI cannot give that level.
/// The version suffix changes with this interface (a plugin of another version has no entry).
using MpiOpenEntry = analysis::StudyDistributor* (*)();
inline constexpr const char* kMpiOpenSymbol = "impactkit_mpi_open_v1";

/// "impactkit_mpi_close_v1": deletes the distributor and calls MPI_Finalize (collective: every
/// rank leaves through here, also on a failure the study has broadcast to every rank).
using MpiCloseEntry = void (*)(analysis::StudyDistributor*);
inline constexpr const char* kMpiCloseSymbol = "impactkit_mpi_close_v1";

}  // namespace impactkit::cli
