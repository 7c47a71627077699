#include "proofs_plugin.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>

#include "impactkit/core/io/io_error.hpp"

namespace impactkit::cli {

void* proofsPluginSymbol(const char* symbol) {
  static void* handle = nullptr;
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const auto path = (ec ? std::filesystem::path(".") : exe.parent_path()) / kProofsPluginName;
  if (handle == nullptr) {
    // Ipopt's LAPACK may be OpenBLAS, whose worker threads spin at load: the certification's
    // matrices are small, one thread is enough (a user's own setting wins).
    ::setenv("OPENBLAS_NUM_THREADS", "1", 0);
    setPhase("loading " + path.string());
    handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = ::dlerror();
      throw core::IoError("cannot load the certification plugin (certify and check need it): " +
                          std::string(why != nullptr ? why : path.string()));
    }
  }
  void* address = ::dlsym(handle, symbol);
  if (address == nullptr) {
    throw core::IoError("the certification plugin " + path.string() + " has no entry " + symbol +
                        " (an impactkit-certify.so of another version?)");
  }
  return address;
}

}  // namespace impactkit::cli
