#pragma once
// Plugins of the executable (cli/proofs_plugin.hpp, cli/mpi_plugin.hpp): shared objects beside
// the executable, opened with dlopen only by the subcommands that need them, so that every other
// process maps none of their libraries (docs/benchmarks.md, "Start-up"). Not part of any
// library's public API.

#include <filesystem>
#include <string>

namespace impactkit::cli {

/// `file` in the directory of the running executable (/proc/self/exe; "." if unreadable).
[[nodiscard]] std::filesystem::path pluginPath(const char* file);

/// dlopen(path, flags) (RTLD_NOW | ...). Throws core::IoError (exit 4, one line)
/// "cannot load the <what>: <dlerror>" when the file is missing or cannot be loaded.
[[nodiscard]] void* openPlugin(const std::filesystem::path& path, int flags,
                               const std::string& what);

/// dlsym(handle, symbol). Throws core::IoError "the <what> <path> has no entry <symbol> (...)".
[[nodiscard]] void* pluginSymbol(void* handle, const char* symbol,
                                 const std::filesystem::path& path, const std::string& what);

}  // namespace impactkit::cli
