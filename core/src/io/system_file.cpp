#include "impactkit/core/io/system_file.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <vector>

namespace impactkit::core {
namespace {

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& field,
                         const std::string& message) const {
    const auto mark = node.Mark();
    if (mark.line >= 0) {
      throw SystemFileError(fmt::format("{}:{}: {}: {}", source_, mark.line + 1, field, message));
    }
    throw SystemFileError(fmt::format("{}: {}: {}", source_, field, message));
  }

  void requireKeys(const YAML::Node& map, const std::string& where,
                   const std::set<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, where, "expected a mapping of keys");
    for (const auto& kv : map) {
      if (!kv.first.IsScalar() || kv.first.Scalar().empty() || kv.first.Scalar() == "null" ||
          kv.first.Scalar() == "~") {
        fail(kv.first, where.empty() ? "(top level)" : where,
             "empty, null or non-scalar key (malformed mapping?)");
      }
      const auto key = kv.first.as<std::string>();
      if (!allowed.contains(key)) {
        std::string list;
        for (const auto& a : allowed) {
          if (!list.empty()) list += ", ";
          list += a;
        }
        fail(kv.first, where.empty() ? key : where + "." + key,
             "unknown key (allowed: " + list + ")");
      }
    }
  }

  double number(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) fail(node, field, "expected a number");
    // Strict rule (docs/system-file.md): a number is a plain YAML/JSON scalar; a quoted "2" is a
    // string, and yaml-cpp would convert it silently. Plain scalars carry the tag "?".
    if (node.Tag() != "?") {
      fail(node, field,
           "'" + node.Scalar() + "' is quoted or tagged: numbers must be plain (unquoted) scalars");
    }
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      // yaml-cpp refuses a number outside the double range like a word: tell them apart.
      const std::string& text = node.Scalar();
      char* end = nullptr;
      errno = 0;
      const double parsed = std::strtod(text.c_str(), &end);
      if (!text.empty() && end == text.c_str() + text.size() && errno == ERANGE) {
        if (std::abs(parsed) > 1.0) {
          fail(node, field,
               fmt::format("'{}' overflows the double range (|x| <= {:.4g})", text,
                           std::numeric_limits<double>::max()));
        }
        fail(node, field,
             fmt::format("'{}' underflows the double range (nonzero |x| >= {:.4g})", text,
                         std::numeric_limits<double>::min()));
      }
      fail(node, field, "'" + text + "' is not a number");
    }
    if (!std::isfinite(v)) fail(node, field, "'" + node.Scalar() + "' is not finite");
    if (std::abs(v) < std::numeric_limits<double>::min()) {
      // 1e-400 converts to 0 (or a subnormal) without complaint: refuse what underflowed.
      errno = 0;
      (void)std::strtod(node.Scalar().c_str(), nullptr);
      if (errno == ERANGE) {
        fail(node, field,
             fmt::format("'{}' underflows the double range (nonzero |x| >= {:.4g})", node.Scalar(),
                         std::numeric_limits<double>::min()));
      }
    }
    return v;
  }

  /// Strict rule: true or false, plain (not "yes", "on", "True" or a quoted "true").
  bool boolean(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar() || node.Tag() != "?" ||
        (node.Scalar() != "true" && node.Scalar() != "false")) {
      fail(node, field,
           "expected true or false (plain, unquoted)" +
               (node.IsScalar() ? ", got '" + node.Scalar() + "'" : std::string()));
    }
    return node.Scalar() == "true";
  }

  /// yaml-cpp keeps the first of two equal keys and drops the other silently: refuse them, in
  /// every mapping of the document.
  void requireUniqueKeys(const YAML::Node& node) const {
    if (node.IsMap()) {
      std::map<std::string, int> seen;
      for (const auto& kv : node) {
        if (kv.first.IsScalar()) {
          const int line = kv.first.Mark().line + 1;
          const auto [it, inserted] = seen.emplace(kv.first.Scalar(), line);
          if (!inserted) {
            fail(kv.first, kv.first.Scalar(),
                 fmt::format("duplicate key (first at line {})", it->second));
          }
        }
        requireUniqueKeys(kv.second);
      }
    } else if (node.IsSequence()) {
      for (const auto& item : node) {
        if (!item.IsScalar()) requireUniqueKeys(item);
      }
    }
  }

  Eigen::VectorXd vector(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence()) fail(node, field, "expected a list of numbers");
    Eigen::VectorXd v(static_cast<Eigen::Index>(node.size()));
    for (std::size_t i = 0; i < node.size(); ++i) {
      v(static_cast<Eigen::Index>(i)) = number(node[i], fmt::format("{}[{}]", field, i));
    }
    return v;
  }

  Eigen::MatrixXd matrix(const YAML::Node& node, const std::string& field) const {
    if (!node.IsSequence() || node.size() == 0)
      fail(node, field, "expected a non-empty list of rows");
    const auto rows = static_cast<Eigen::Index>(node.size());
    Eigen::Index cols = -1;
    Eigen::MatrixXd A;
    for (std::size_t i = 0; i < node.size(); ++i) {
      const auto row = vector(node[i], fmt::format("{}[{}]", field, i));
      if (cols < 0) {
        cols = row.size();
        A.resize(rows, cols);
      } else if (row.size() != cols) {
        fail(node[i], fmt::format("{}[{}]", field, i),
             fmt::format("row has {} entries, row 0 has {}", row.size(), cols));
      }
      A.row(static_cast<Eigen::Index>(i)) = row.transpose();
    }
    return A;
  }

  Harmonic harmonic(const YAML::Node& node, const std::string& field) const {
    requireKeys(node, field, {"type", "amplitude", "omega", "phase"});
    if (!node["type"]) fail(node, field + ".type", "missing (expected 'harmonic')");
    if (node["type"].as<std::string>() != "harmonic") {
      fail(node["type"], field + ".type",
           "'" + node["type"].as<std::string>() +
               "' is not a known signal type (expected 'harmonic')");
    }
    if (!node["amplitude"]) fail(node, field + ".amplitude", "missing");
    Harmonic h;
    h.amplitude = vector(node["amplitude"], field + ".amplitude");
    h.omega = node["omega"] ? number(node["omega"], field + ".omega") : 0.0;
    h.phase = node["phase"] ? number(node["phase"], field + ".phase") : 0.0;
    return h;
  }

  HarmonicSignal signal(const YAML::Node& node, const std::string& field, int dimension) const {
    std::vector<Harmonic> terms;
    if (node.IsSequence()) {
      for (std::size_t k = 0; k < node.size(); ++k) {
        terms.push_back(harmonic(node[k], fmt::format("{}[{}]", field, k)));
      }
    } else {
      terms.push_back(harmonic(node, field));
    }
    for (std::size_t k = 0; k < terms.size(); ++k) {
      if (terms[k].amplitude.size() != dimension) {
        fail(node, field,
             fmt::format("amplitude has {} entries, expected {}", terms[k].amplitude.size(),
                         dimension));
      }
    }
    return HarmonicSignal(dimension, std::move(terms));
  }

  InitialState state(const YAML::Node& node, const std::string& field) const {
    requireKeys(node, field, {"q0", "u0"});
    if (!node["q0"]) fail(node, field + ".q0", "missing");
    if (!node["u0"]) fail(node, field + ".u0", "missing");
    return {vector(node["q0"], field + ".q0"), vector(node["u0"], field + ".u0")};
  }

  const YAML::Node required(const YAML::Node& root, const std::string& key) const {
    if (!root[key]) fail(root, key, "missing (required)");
    return root[key];
  }

 private:
  std::string source_;
};

}  // namespace

namespace {

SystemDescription parseChecked(const std::string& text, const std::string& source);

}  // namespace

SystemDescription parseSystemFile(const std::string& text, const std::string& source) {
  try {
    return parseChecked(text, source);
  } catch (const YAML::Exception& e) {
    // A value of the wrong YAML type where a scalar was expected (e.g. a list as a key or name).
    throw SystemFileError(
        fmt::format("{}:{}: unexpected value: {}", source, e.mark.line + 1, e.msg));
  } catch (const SystemFileError&) {
    throw;  // already names the source and line
  } catch (const std::invalid_argument& e) {
    throw SystemFileError(fmt::format("{}: {}", source, e.what()));
  }
}

namespace {

SystemDescription parseChecked(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw SystemFileError(
        fmt::format("{}:{}: malformed YAML/JSON: {}", source, e.mark.line + 1, e.msg));
  }
  const Reader r(source);
  if (!root.IsMap())
    throw SystemFileError(source + ": expected a mapping of keys at the top level");
  r.requireUniqueKeys(root);
  r.requireKeys(root, "",
                {"name", "M", "C", "K", "W", "g_r", "forcing", "gap_offset", "impact_law", "master",
                 "slave", "allow_undamped"});
  SystemDescription s;
  s.name = root["name"] ? root["name"].as<std::string>() : std::string("unnamed");
  s.M = r.matrix(r.required(root, "M"), "M");
  s.C = r.matrix(r.required(root, "C"), "C");
  s.K = r.matrix(r.required(root, "K"), "K");
  s.W = r.matrix(r.required(root, "W"), "W");
  const int f = static_cast<int>(s.M.rows());
  const int m = static_cast<int>(s.W.cols());
  s.g_r = root["g_r"] ? r.vector(root["g_r"], "g_r") : Eigen::VectorXd::Zero(m);
  s.forcing = root["forcing"] ? r.signal(root["forcing"], "forcing", f) : HarmonicSignal(f);
  s.gap_offset =
      root["gap_offset"] ? r.signal(root["gap_offset"], "gap_offset", m) : HarmonicSignal(m);
  const auto law = r.required(root, "impact_law");
  r.requireKeys(law, "impact_law", {"type", "restitution"});
  if (!law["type"]) r.fail(law, "impact_law.type", "missing (newton or poisson)");
  try {
    s.impact_law.kind = laws::impactLawKindFromString(law["type"].as<std::string>());
  } catch (const std::invalid_argument& e) {
    r.fail(law["type"], "impact_law.type", e.what());
  }
  s.impact_law.restitution = r.vector(r.required(law, "restitution"), "impact_law.restitution");
  if (root["master"]) s.master = r.state(root["master"], "master");
  if (root["slave"]) s.slave = r.state(root["slave"], "slave");
  if (root["allow_undamped"]) {
    s.allow_undamped = r.boolean(root["allow_undamped"], "allow_undamped");
  }
  return s;
}

}  // namespace

namespace {

// Shortest representation that reads back to the same double.
std::string formatNumber(double v) {
  return fmt::format("{}", v);
}

std::string formatVector(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (i) s += ", ";
    s += formatNumber(v(i));
  }
  return s + "]";
}

std::string formatMatrix(const Eigen::MatrixXd& A) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    if (i) s += ", ";
    s += formatVector(A.row(i).transpose());
  }
  return s + "]";
}

std::string formatSignal(const HarmonicSignal& signal) {
  std::string s = "[";
  for (std::size_t k = 0; k < signal.terms().size(); ++k) {
    const auto& h = signal.terms()[k];
    s += fmt::format("{}{{type: harmonic, amplitude: {}, omega: {}, phase: {}}}", k ? ", " : "",
                     formatVector(h.amplitude), formatNumber(h.omega), formatNumber(h.phase));
  }
  return s + "]";
}

}  // namespace

std::string formatSystemFile(const SystemDescription& d) {
  std::string s;
  s += fmt::format("name: {}\n", d.name);
  s += fmt::format("M: {}\nC: {}\nK: {}\nW: {}\ng_r: {}\n", formatMatrix(d.M), formatMatrix(d.C),
                   formatMatrix(d.K), formatMatrix(d.W), formatVector(d.g_r));
  if (!d.forcing.isZero()) s += "forcing: " + formatSignal(d.forcing) + "\n";
  if (!d.gap_offset.isZero()) s += "gap_offset: " + formatSignal(d.gap_offset) + "\n";
  s += fmt::format("impact_law: {{type: {}, restitution: {}}}\n", laws::toString(d.impact_law.kind),
                   formatVector(d.impact_law.restitution));
  if (d.master) {
    s += fmt::format("master: {{q0: {}, u0: {}}}\n", formatVector(d.master->q0),
                     formatVector(d.master->u0));
  }
  if (d.slave) {
    s += fmt::format("slave: {{q0: {}, u0: {}}}\n", formatVector(d.slave->q0),
                     formatVector(d.slave->u0));
  }
  if (d.allow_undamped) s += "allow_undamped: true\n";
  return s;
}

std::string readBoundedFile(const std::filesystem::path& path, std::uintmax_t max_bytes,
                            const std::string& what, const std::string& limit_name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw std::runtime_error(path.string() + ": cannot open " + what);
  if (fs::is_directory(st))
    throw std::runtime_error(path.string() + ": is a directory, not a regular file (" + what + ")");
  if (!fs::is_regular_file(st)) {
    throw std::runtime_error(path.string() + ": not a regular file (a device, FIFO or socket; " +
                             what + " is read from regular files only)");
  }
  const auto size = fs::file_size(path, ec);
  const auto refuse = [&](std::uintmax_t bytes) {
    throw std::runtime_error(fmt::format(
        "{}: {} bytes, above the limit of {} bytes ({:.3g} MiB, {}) for {}; refused before "
        "parsing",
        path.string(), bytes, max_bytes, static_cast<double>(max_bytes) / (1024.0 * 1024.0),
        limit_name, what));
  };
  if (!ec && size > max_bytes) refuse(size);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open " + what);
  // Read at most max_bytes + 1 bytes: a file that grows while it is read is refused too.
  std::string text;
  std::vector<char> buffer(1 << 16);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    text.append(buffer.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) refuse(text.size());
  }
  if (in.bad()) throw std::runtime_error(path.string() + ": read error");
  return text;
}

SystemDescription readSystemFile(const std::filesystem::path& path, std::uintmax_t max_bytes,
                                 const std::string& limit_name) {
  std::string text;
  try {
    text = readBoundedFile(path, max_bytes, "system file", limit_name);
  } catch (const std::runtime_error& e) {
    throw SystemFileError(e.what());
  }
  return parseSystemFile(text, path.string());
}

LinearLagrangianSystem loadSystemFile(const std::filesystem::path& path) {
  auto description = readSystemFile(path);
  try {
    return LinearLagrangianSystem(std::move(description));
  } catch (const ValidationError& e) {
    throw SystemFileError(path.string() + ": " + e.what());
  }
}

}  // namespace impactkit::core
