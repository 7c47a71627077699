#include "proofs_plugin.hpp"

#include <dlfcn.h>

#include <cstdlib>

#include "plugin_loader.hpp"

namespace impactkit::cli {

void* proofsPluginSymbol(const char* symbol) {
  static void* handle = nullptr;
  const auto path = pluginPath(kProofsPluginName);
  if (handle == nullptr) {
    // Ipopt's LAPACK may be OpenBLAS, whose worker threads spin at load: the certification's
    // matrices are small, one thread is enough (a user's own setting wins).
    ::setenv("OPENBLAS_NUM_THREADS", "1", 0);
    setPhase("loading " + path.string());
    handle =
        openPlugin(path, RTLD_NOW | RTLD_LOCAL, "certification plugin (certify and check need it)");
  }
  return pluginSymbol(handle, symbol, path, "certification plugin");
}

}  // namespace impactkit::cli
