#include "plugin_loader.hpp"

#include <dlfcn.h>

#include "impactkit/core/io/io_error.hpp"

namespace impactkit::cli {

std::filesystem::path pluginPath(const char* file) {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return (ec ? std::filesystem::path(".") : exe.parent_path()) / file;
}

void* openPlugin(const std::filesystem::path& path, int flags, const std::string& what) {
  void* handle = ::dlopen(path.c_str(), flags);
  if (handle == nullptr) {
    const char* why = ::dlerror();
    throw core::IoError("cannot load the " + what + ": " +
                        std::string(why != nullptr ? why : path.string()));
  }
  return handle;
}

void* pluginSymbol(void* handle, const char* symbol, const std::filesystem::path& path,
                   const std::string& what) {
  void* address = ::dlsym(handle, symbol);
  if (address == nullptr) {
    const auto name = path.filename().string();
    throw core::IoError("the " + what + " " + path.string() + " has no entry " + symbol + " (an " +
                        name + " of another version?)");
  }
  return address;
}

}  // namespace impactkit::cli
