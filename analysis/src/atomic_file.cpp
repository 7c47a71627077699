#include "impactkit/analysis/atomic_file.hpp"

#include <unistd.h>

#include <fstream>
#include <string>
#include <system_error>

namespace impactkit::analysis {

using core::IoError;

void writeFileAtomically(const std::filesystem::path& path, std::string_view content) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  if (ec) throw IoError(path.parent_path().string() + ": cannot create directory: " + ec.message());
  const fs::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(tmp.string() + ": cannot open for writing");
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    out.close();
    if (!out) {
      fs::remove(tmp, ec);
      throw IoError(tmp.string() + ": write failed");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw IoError(path.string() + ": cannot rename temporary file: " + ec.message());
  }
}

void prepareOutputDirectory(const std::filesystem::path& dir,
                            const std::vector<std::string>& files) {
  namespace fs = std::filesystem;
  if (dir.empty()) throw IoError("output directory: empty path");
  std::error_code ec;
  const auto status = fs::status(dir, ec);
  if (fs::exists(status) && !fs::is_directory(status))
    throw IoError(dir.string() + ": exists and is not a directory");
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create directory: " + ec.message());
  if (!fs::is_directory(dir, ec))
    throw IoError(dir.string() + ": cannot create directory: not a directory");
  for (const auto& name : files) {
    const bool subdir = !name.empty() && name.back() == '/';
    const fs::path p = dir / (subdir ? name.substr(0, name.size() - 1) : name);
    if (!fs::exists(fs::symlink_status(p, ec))) continue;
    if (subdir && fs::is_directory(fs::symlink_status(p, ec))) {
      fs::remove_all(p, ec);
    } else {
      fs::remove(p, ec);
    }
    if (ec)
      throw IoError(p.string() + ": cannot remove the file of an earlier run: " + ec.message());
  }
}

std::vector<std::string> figureFiles(const std::string& name) {
  return {name + ".gp",  name + ".log",     name + ".png",
          name + ".svg", name + ".png.tmp", name + ".svg.tmp"};
}

}  // namespace impactkit::analysis
