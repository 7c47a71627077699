// MpiSession (study_mpi.hpp): decides whether this process is an MPI rank and, if so, opens
// the MPI plugin (mpi_plugin.hpp). No MPI header or library here: the executable links none.

#include "study_mpi.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "cli_support.hpp"
#include "mpi_plugin.hpp"
#include "plugin_loader.hpp"

namespace impactkit::cli {

bool launchedByMpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr ||
         std::getenv("PMI_SIZE") != nullptr;
}

MpiSession::MpiSession() {
  if (!launchedByMpi()) return;
#if IMPACTKIT_WITH_MPI
  static void* handle = nullptr;
  const auto path = pluginPath(kMpiPluginName);
  if (handle == nullptr) {
    setPhase("loading " + path.string());
    // RTLD_GLOBAL: OpenMPI's own components (dlopened by MPI_Init) resolve libmpi's symbols.
    handle = openPlugin(path, RTLD_NOW | RTLD_GLOBAL,
                        "MPI plugin (a process started by mpirun needs it)");
  }
  const auto open =
      reinterpret_cast<MpiOpenEntry>(pluginSymbol(handle, kMpiOpenSymbol, path, "MPI plugin"));
  const auto close =
      reinterpret_cast<MpiCloseEntry>(pluginSymbol(handle, kMpiCloseSymbol, path, "MPI plugin"));
  distributor_ = open();
  close_ = close;
#else
  // Built without MPI but started by mpirun with several ranks: each process would run the whole
  // study into the same directory.
  const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (size == nullptr) size = std::getenv("PMI_SIZE");
  if (size != nullptr && std::string(size) != "1") {
    throw std::invalid_argument(
        "mpirun: this impactkit was built without MPI (configure with -DIMPACTKIT_WITH_MPI=ON)");
  }
#endif
}

MpiSession::~MpiSession() {
  if (distributor_ != nullptr && close_ != nullptr) close_(distributor_);
}

}  // namespace impactkit::cli
