#pragma once
/// \file
/// \brief What the studies' translation units share (python/src/studies*.cpp): the result type,
/// a study's directory (the user's, or a temporary one), JSON files as Python objects.

#include <pybind11/pybind11.h>

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "arrays.hpp"

namespace impactkit::python {

/// What a study returns: a plain attribute holder (py::dynamic_attr), bound in studies.cpp.
struct StudyResult {};

/// A study's directory: the user's `out`, or a fresh temporary one removed when the object goes
/// (whatever the call ends with).
class StudyDirectory {
 public:
  explicit StudyDirectory(const std::string& out);
  StudyDirectory(const StudyDirectory&) = delete;
  StudyDirectory& operator=(const StudyDirectory&) = delete;
  ~StudyDirectory();
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] bool temporary() const { return temporary_; }

 private:
  std::filesystem::path path_;
  bool temporary_ = false;
};

/// A StudyResult with `summary` (the study's summary.json or report.json) and `out` (None for a
/// temporary directory).
[[nodiscard]] pybind11::object studyResult(const StudyDirectory& dir,
                                           const nlohmann::json& summary);

/// A JSON file (summary.json, report.json) as parsed JSON; core::IoError when unreadable.
[[nodiscard]] nlohmann::json readJsonFile(const std::filesystem::path& file);

/// A CSV file with a header (running.csv, sweep.csv, ...) as a numpy structured array
/// (numpy.genfromtxt: one named field per column); None when the file is absent.
[[nodiscard]] pybind11::object csvArray(const std::filesystem::path& file);

/// JSON objects (the lines of trials.jsonl, a summary's list of levels) as columns: {key: numpy
/// array}, one array per key of the first object (numbers -> float64 or int64, a null among
/// numbers -> NaN, booleans -> bool, strings -> str, nested lists -> an n-d array when regular,
/// objects -> an object array of dicts).
[[nodiscard]] pybind11::dict jsonColumns(const std::vector<nlohmann::json>& lines);
/// The lines of a JSON-lines file as jsonColumns, the lines sorted by the integer keys
/// `order_keys` (lexicographically: a trial's index, or (study, trial)).
[[nodiscard]] pybind11::dict jsonLinesColumns(const std::filesystem::path& file,
                                              const std::vector<std::string>& order_keys);

/// A seed keyword: a non-negative integer below 2^64 (the CLI's --seed); `fallback` if absent.
[[nodiscard]] std::uint64_t seedKeyword(KeywordOptions& o, const std::string& name,
                                        std::uint64_t fallback);
/// The out keyword: a directory path, or "" when absent or None (InputError for "").
[[nodiscard]] std::string outKeyword(KeywordOptions& o);
/// The progress keyword: None or a callable progress(done, total) (InputError otherwise).
[[nodiscard]] pybind11::object progressKeyword(KeywordOptions& o);

/// A list of strings (a repeatable CLI option: --vary, --orbits); one string is a list of one;
/// empty when absent.
[[nodiscard]] std::vector<std::string> textList(KeywordOptions& o, const std::string& name);
/// Uniform offsets: a sequence of (lo, hi) pairs or an n x 2 array (the CLI's --slave-box
/// lo:hi,...); empty when absent. InputError naming `name` for another shape.
[[nodiscard]] std::vector<std::pair<double, double>> boxKeyword(KeywordOptions& o,
                                                                const std::string& name);

/// impactkit.certify and impactkit.check (studies_proofs.cpp: the checks library).
void bindProofStudies(pybind11::module_& m);
/// impactkit.bifurcation, impactkit.basins and impactkit.robustness (studies_sweeps.cpp).
void bindSweepStudies(pybind11::module_& m);

}  // namespace impactkit::python
