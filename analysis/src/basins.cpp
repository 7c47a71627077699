#include "impactkit/analysis/basins.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/core/io/system_file.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/errors.hpp"
#include "provenance.hpp"
#include "trial_store.hpp"

namespace impactkit::analysis {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

KnownOrbit readKnownOrbit(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw laws::InputError("basins.orbits", path.string() + ": cannot be read");
  try {
    const auto j = nlohmann::json::parse(in);
    KnownOrbit o;
    o.name = path.parent_path().filename().string();
    if (o.name.empty()) o.name = path.filename().string();
    const std::vector<double> x = j.at("orbit").at("x0");
    o.x0 = Eigen::Map<const Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
    o.period_multiple = j.at("orbit").at("period_multiple");
    if (o.period_multiple < 1) throw std::invalid_argument("period_multiple");
    return o;
  } catch (const std::exception&) {
    throw laws::InputError("basins.orbits", path.string() +
                                                ": not a summary.json of impactkit periodic "
                                                "(orbit.x0, orbit.period_multiple)");
  }
}

namespace {

std::string exact(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  return fmt::format("{}", v);
}

bool close(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double tol) {
  return (a - b).lpNorm<Eigen::Infinity>() <= tol * std::max(1.0, b.lpNorm<Eigen::Infinity>());
}

/// Each point of `a` within tol of a point of `b` and vice versa.
bool sameCycle(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b,
               double tol) {
  auto covered = [tol](const std::vector<Eigen::VectorXd>& p,
                       const std::vector<Eigen::VectorXd>& q) {
    return std::all_of(p.begin(), p.end(), [&](const Eigen::VectorXd& x) {
      return std::any_of(q.begin(), q.end(),
                         [&](const Eigen::VectorXd& y) { return close(x, y, tol); });
    });
  };
  return covered(a, b) && covered(b, a);
}

Eigen::VectorXd representative(const std::vector<Eigen::VectorXd>& cycle) {
  const auto it = std::min_element(cycle.begin(), cycle.end(), [](const auto& a, const auto& b) {
    return std::lexicographical_compare(a.data(), a.data() + a.size(), b.data(),
                                        b.data() + b.size());
  });
  return *it;
}

/// The orbit's distinct section points (a period-1 orbit given as k = 2 has one).
std::vector<Eigen::VectorXd> dedupe(const std::vector<Eigen::VectorXd>& points, double tol) {
  std::vector<Eigen::VectorXd> out;
  for (const auto& p : points)
    if (std::none_of(out.begin(), out.end(), [&](const auto& q) { return close(p, q, tol); }))
      out.push_back(p);
  return out;
}

class Grid {
 public:
  Grid(const core::SystemDescription& d, const BasinOptions& o) : desc_(d), o_(o), sys_(d) {}

  BasinOutcome run() {
    validate();
    const fs::path cells_path = o_.out / "cells.csv", study_path = o_.out / "study.json";
    if (!o_.resume && fs::exists(cells_path))
      throw laws::InputError("basins.out", cells_path.string() +
                                               " exists (use --resume to continue, or another "
                                               "directory)");
    const json fingerprint = fingerprintJson();
    if (o_.resume && (fs::exists(cells_path) || fs::exists(study_path)))
      checkFingerprint(fingerprint, o_.out, study_path, cells_path);
    std::vector<std::string> files = basinFiles();
    if (o_.resume)
      std::erase_if(files,
                    [](const std::string& f) { return f == "cells.csv" || f == "study.json"; });
    prepareOutputDirectory(o_.out, files);
    if (!fs::exists(study_path)) writeFileAtomically(study_path, fingerprint.dump(2) + "\n");
    if (o_.resume) readCells(cells_path);
    if (!fs::exists(cells_path)) writeFileAtomically(cells_path, header());
    std::vector<int> todo;
    for (int c = 0; c < o_.nx * o_.ny; ++c)
      if (!done_.contains(c)) todo.push_back(c);
    std::ofstream out(cells_path, std::ios::app);
    if (!out) throw core::IoError(cells_path.string() + ": cannot open for appending");
    std::mutex mutex;
    std::size_t next = 0, written = 0;
    std::exception_ptr failure;
    bool interrupted = false;
    if (o_.on_progress && !todo.empty()) o_.on_progress(0, todo.size());
    auto worker = [&] {
      for (;;) {
        int c;
        {
          const std::lock_guard<std::mutex> lock(mutex);
          if (next >= todo.size() || failure || interrupted) return;
          if (o_.stop && o_.stop->load()) {
            interrupted = true;
            return;
          }
          c = todo[next++];
        }
        BasinCell cell;
        try {
          cell = runCell(c);
        } catch (const SweepInterrupted&) {
          const std::lock_guard<std::mutex> lock(mutex);
          interrupted = true;
          return;
        } catch (...) {
          const std::lock_guard<std::mutex> lock(mutex);
          failure = std::current_exception();
          return;
        }
        const std::string line = lineOf(cell);
        const std::lock_guard<std::mutex> lock(mutex);
        out << line << std::flush;
        if (!out) {
          failure = std::make_exception_ptr(core::IoError(cells_path.string() + ": cannot append"));
          return;
        }
        done_[c] = std::move(cell);
        ++written;
        if (o_.on_progress) o_.on_progress(written, todo.size());
      }
    };
    const int hw = o_.threads > 0 ? o_.threads : std::max(1, maxMonteCarloThreads() / 4);
    const int threads = std::min<int>(hw, std::max<int>(1, static_cast<int>(todo.size())));
    if (!todo.empty()) {
      if (threads <= 1) {
        worker();
      } else {
        std::vector<std::thread> pool;
        for (int k = 0; k < threads; ++k) pool.emplace_back(worker);
        for (auto& t : pool) t.join();
      }
    }
    out.close();
    if (failure) std::rethrow_exception(failure);
    BasinOutcome result;
    result.cells_total = o_.nx * o_.ny;
    result.cells_done = static_cast<int>(done_.size());
    result.complete = result.cells_done == result.cells_total;
    result.interrupted = interrupted;
    for (const auto& [c, cell] : done_)
      if (!cell.ok && !cell.infeasible)
        ++result.cells_failed;
      else if (cell.infeasible)
        ++result.cells_infeasible;
    if (result.complete) {
      classify();
      std::string text = header();
      for (const auto& [c, cell] : done_) text += lineOf(cell);
      writeFileAtomically(cells_path, text);
      result.attractors = static_cast<int>(attractors_.size());
      result.cells_per_attractor.assign(attractors_.size() + 1, 0);
      for (const auto& [c, cell] : done_) {
        ++result.cells_per_attractor[cell.attractor >= 0 ? static_cast<std::size_t>(cell.attractor)
                                                         : attractors_.size()];
        result.cells.push_back(cell);
      }
    }
    writeSummary(result);
    if (result.complete && o_.figure) render(result);
    return result;
  }

 private:
  struct Attractor {
    std::string name;
    int period = 0;
    Eigen::VectorXd representative;
    std::vector<Eigen::VectorXd> cycle;
  };

  void validate() {
    auto bad = [](const std::string& m, const std::string& msg) {
      return laws::InputError("basins." + m, msg);
    };
    const int f = desc_.dofs();
    auto coord = [&](const std::string& text, const std::string& field) {
      const auto c = parseSectionCoordinate(text, f, {}, "basins." + field);
      if (c.kind == SectionCoordinate::Phase)
        throw bad(field, "phase is not a coordinate of the initial state (q<i> or u<i>)");
      return c.kind == SectionCoordinate::Q ? c.index : f + c.index;
    };
    xi_ = coord(o_.x_coordinate, "x_coordinate");
    yi_ = coord(o_.y_coordinate, "y_coordinate");
    if (xi_ == yi_) throw bad("y_coordinate", "the same coordinate as the x axis");
    if (!(std::isfinite(o_.x_lo) && std::isfinite(o_.x_hi) && o_.x_lo < o_.x_hi))
      throw bad("x_range", "must be finite a,b with a < b");
    if (!(std::isfinite(o_.y_lo) && std::isfinite(o_.y_hi) && o_.y_lo < o_.y_hi))
      throw bad("y_range", "must be finite c,d with c < d");
    if (o_.nx < 1 || o_.ny < 1 || static_cast<long>(o_.nx) * o_.ny > 4000000)
      throw bad("resolution", "must be NX,NY >= 1 with NX NY <= 4e6");
    if (o_.transient_periods < 0 || o_.transient_periods > 100000000)
      throw bad("transient_periods", "must be in 0..1e8");
    if (o_.max_period < 1 || o_.max_period > 64) throw bad("max_period", "must be in 1..64");
    if (!(o_.tolerance > 0.0 && o_.tolerance < 1.0)) throw bad("tolerance", "must be in (0, 1)");
    if (o_.threads < 0 || o_.threads > maxMonteCarloThreads())
      throw bad("threads", fmt::format("must be 0 or 1..{}", maxMonteCarloThreads()));
    if (!desc_.master) throw bad("system", "the system has no master initial state");
    if (o_.out.empty()) throw bad("out", "no output directory");
    period_ = 2.0 * std::acos(-1.0) / forcingFrequency(sys_, o_.frequency_tolerance);
    for (const auto& orbit : o_.orbits) {
      if (orbit.x0.size() != 2 * f)
        throw bad("orbits", fmt::format("{}: x0 has {} entries, the state has {}", orbit.name,
                                        orbit.x0.size(), 2 * f));
      Attractor a;
      a.name = orbit.name;
      std::vector<Eigen::VectorXd> pts{orbit.x0};
      if (orbit.period_multiple > 1) {
        const auto run = runSection(sys_, orbit.x0, 0, orbit.period_multiple - 1, {}, o_.simulation,
                                    o_.frequency_tolerance);
        for (const auto& s : run.samples) pts.push_back(s.x);
      }
      a.cycle = dedupe(pts, o_.tolerance);
      a.period = static_cast<int>(a.cycle.size());
      a.representative = representative(a.cycle);
      attractors_.push_back(std::move(a));
    }
  }

  [[nodiscard]] double gridValue(int i, int n, double lo, double hi) const {
    return n == 1 ? 0.5 * (lo + hi) : lo + (hi - lo) * static_cast<double>(i) / (n - 1);
  }

  BasinCell runCell(int c) const {
    BasinCell cell;
    cell.ix = c % o_.nx;
    cell.iy = c / o_.nx;
    cell.x = gridValue(cell.ix, o_.nx, o_.x_lo, o_.x_hi);
    cell.y = gridValue(cell.iy, o_.ny, o_.y_lo, o_.y_hi);
    const int f = desc_.dofs();
    Eigen::VectorXd x0(2 * f);
    x0 << desc_.master->q0, desc_.master->u0;
    x0(xi_) = cell.x;
    x0(yi_) = cell.y;
    const int K = o_.max_period;
    if (sys_.gap(x0.head(f), 0.0).minCoeff() < -o_.simulation.gap_tolerance) {
      // An initial state with a penetrating contact (g < 0) is not a state of the system.
      cell.ok = false;
      cell.infeasible = true;
      cell.message = "the initial state penetrates a contact (g < 0)";
      cell.representative = Eigen::VectorXd::Constant(2 * f, NAN);
      return cell;
    }
    try {
      const auto run = runSection(sys_, x0, o_.transient_periods, o_.transient_periods + 2 * K, {},
                                  o_.simulation, o_.frequency_tolerance, o_.stop);
      std::vector<Eigen::VectorXd> xs;
      for (const auto& s : run.samples) xs.push_back(s.x);
      cell.ok = true;
      for (int k = 1; k <= K && cell.period == 0; ++k) {
        bool periodic = static_cast<int>(xs.size()) >= 2 * K;
        for (int n = 0; periodic && n + k < static_cast<int>(xs.size()); ++n)
          periodic = close(xs[static_cast<std::size_t>(n + k)], xs[static_cast<std::size_t>(n)],
                           o_.tolerance);
        if (periodic) cell.period = k;
      }
      if (cell.period > 0) {
        const std::vector<Eigen::VectorXd> cycle(xs.begin(), xs.begin() + cell.period);
        cell.representative = representative(cycle);
        if (!o_.orbits.empty())
          for (std::size_t a = 0; a < attractors_.size() && cell.attractor < 0; ++a)
            if (sameCycle(cycle, attractors_[a].cycle, o_.tolerance))
              cell.attractor = static_cast<int>(a);
      } else {
        cell.representative = xs.empty() ? run.x_end : xs.back();
      }
    } catch (const SweepInterrupted&) {
      throw;
    } catch (const std::exception& e) {
      cell.ok = false;
      cell.message = e.what();
      cell.representative = Eigen::VectorXd::Constant(2 * f, NAN);
    }
    return cell;
  }

  void classify() {
    if (!o_.orbits.empty()) return;  // classified as they ran
    for (auto& [c, cell] : done_) {
      cell.attractor = -1;
      if (!cell.ok || cell.period == 0) continue;
      for (std::size_t a = 0; a < attractors_.size(); ++a)
        if (attractors_[a].period == cell.period &&
            close(cell.representative, attractors_[a].representative, o_.tolerance)) {
          cell.attractor = static_cast<int>(a);
          break;
        }
      if (cell.attractor < 0) {
        Attractor a;
        a.name = fmt::format("period-{} #{}", cell.period, attractors_.size());
        a.period = cell.period;
        a.representative = cell.representative;
        attractors_.push_back(std::move(a));
        cell.attractor = static_cast<int>(attractors_.size()) - 1;
      }
    }
  }

  [[nodiscard]] std::string header() const {
    std::string h = "ix,iy,x,y,status,period,attractor";
    for (int i = 0; i < 2 * desc_.dofs(); ++i) h += fmt::format(",r_{}", i);
    return h + "\n";
  }

  [[nodiscard]] std::string lineOf(const BasinCell& c) const {
    std::string s = fmt::format("{},{},{},{},{},{},{}", c.ix, c.iy, exact(c.x), exact(c.y),
                                c.ok           ? "ok"
                                : c.infeasible ? "infeasible"
                                               : "failed",
                                c.period, c.attractor >= 0 ? std::to_string(c.attractor) : "other");
    for (Eigen::Index i = 0; i < c.representative.size(); ++i)
      s += fmt::format(",{}", exact(c.representative(i)));
    return s + "\n";
  }

  void readCells(const fs::path& path) {
    std::ifstream in(path);
    if (!in) return;
    std::string line;
    std::getline(in, line);
    std::string kept = header();
    const int f = desc_.dofs();
    while (std::getline(in, line)) {
      std::vector<std::string> c;
      std::stringstream ss(line);
      for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
      if (static_cast<int>(c.size()) != 7 + 2 * f) continue;  // a torn line: the cell reruns
      try {
        BasinCell b;
        b.ix = std::stoi(c[0]);
        b.iy = std::stoi(c[1]);
        b.x = gridValue(b.ix, o_.nx, o_.x_lo, o_.x_hi);
        b.y = gridValue(b.iy, o_.ny, o_.y_lo, o_.y_hi);
        b.ok = c[4] == "ok";
        b.infeasible = c[4] == "infeasible";
        b.period = std::stoi(c[5]);
        b.attractor = c[6] == "other" ? -1 : std::stoi(c[6]);
        b.representative.resize(2 * f);
        for (int i = 0; i < 2 * f; ++i)
          b.representative(i) = std::stod(c[7 + static_cast<std::size_t>(i)]);
        if (b.ix < 0 || b.ix >= o_.nx || b.iy < 0 || b.iy >= o_.ny) continue;
        if (lineOf(b) != line + "\n") continue;  // not a whole line of this grid
        if (!b.ok) b.message = "failed (earlier run)";
        done_[b.iy * o_.nx + b.ix] = b;
        kept += line + "\n";
      } catch (const std::exception&) {
        continue;
      }
    }
    in.close();
    writeFileAtomically(path, kept);
  }

  json fingerprintJson() const {
    json f;
    const std::string text = core::formatSystemFile(desc_);
    std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a 64, as montecarlo's study.json
    for (unsigned char c : text) {
      h ^= c;
      h *= 0x100000001b3ULL;
    }
    f["system"] = desc_.name;
    f["system-content-hash"] = fmt::format("fnv1a64:{:016x}", h);
    f["x-coordinate"] = o_.x_coordinate;
    f["y-coordinate"] = o_.y_coordinate;
    f["x-range"] = {o_.x_lo, o_.x_hi};
    f["y-range"] = {o_.y_lo, o_.y_hi};
    f["resolution"] = {o_.nx, o_.ny};
    f["transient-periods"] = o_.transient_periods;
    f["max-period"] = o_.max_period;
    f["tolerance"] = o_.tolerance;
    json orbits = json::array();
    for (const auto& o : o_.orbits) {
      std::vector<double> x(o.x0.data(), o.x0.data() + o.x0.size());
      orbits.push_back({{"name", o.name}, {"x0", x}, {"period_multiple", o.period_multiple}});
    }
    f["orbits"] = orbits;
    f["integrator"] = core::toString(o_.simulation.integrator.kind);
    return f;
  }

  void writeSummary(const BasinOutcome& r) const {
    json s;
    s["status"] = r.complete ? "complete" : r.interrupted ? "interrupted" : "incomplete";
    s["study"] = fingerprintJson();
    s["cells_total"] = r.cells_total;
    s["cells_done"] = r.cells_done;
    s["cells_failed"] = r.cells_failed;
    s["cells_infeasible"] = r.cells_infeasible;
    s["forcing_period"] = period_;
    json a = json::array();
    for (std::size_t k = 0; k < attractors_.size(); ++k) {
      const auto& at = attractors_[k];
      std::vector<double> x(at.representative.data(),
                            at.representative.data() + at.representative.size());
      a.push_back({{"id", k},
                   {"name", at.name},
                   {"period", at.period},
                   {"representative", x},
                   {"cells", r.complete ? r.cells_per_attractor[k] : 0}});
    }
    s["attractors"] = a;
    s["other_cells"] = r.complete ? r.cells_per_attractor.back() : 0;
    nlohmann::json run;
    addProvenance(run, o_.command_line);
    s["run"] = json::parse(run.dump());
    writeFileAtomically(o_.out / "summary.json", s.dump(2) + "\n");
  }

  void render(const BasinOutcome& r) const {
    static const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                     "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"};
    constexpr int kColourCount = 10;
    auto rgb = [&](int id) {
      if (id < 0) return std::string("220 220 220");
      const std::string h = kColours[id % kColourCount];
      return fmt::format("{} {} {}", std::stoi(h.substr(1, 2), nullptr, 16),
                         std::stoi(h.substr(3, 2), nullptr, 16),
                         std::stoi(h.substr(5, 2), nullptr, 16));
    };
    std::string dat;
    int last_iy = 0;
    for (const auto& c : r.cells) {
      if (c.iy != last_iy) dat += "\n";
      last_iy = c.iy;
      dat += fmt::format("{} {} {}\n", exact(c.x), exact(c.y), rgb(c.attractor));
    }
    writeFileAtomically(o_.out / "basins.dat", dat);
    std::string s = "set termoption noenhanced\n";
    s += "set title " +
         gnuplotString(fmt::format("{}: basins after {} forcing periods ({} x {} cells)",
                                   desc_.name, o_.transient_periods, o_.nx, o_.ny)) +
         " noenhanced\n";
    s += "set xlabel " + gnuplotString(o_.x_coordinate + "(0)") + " noenhanced\n";
    s += "set ylabel " + gnuplotString(o_.y_coordinate + "(0)") + " noenhanced\n";
    const double dx = o_.nx > 1 ? (o_.x_hi - o_.x_lo) / (o_.nx - 1) : (o_.x_hi - o_.x_lo);
    const double dy = o_.ny > 1 ? (o_.y_hi - o_.y_lo) / (o_.ny - 1) : (o_.y_hi - o_.y_lo);
    s += fmt::format("set xrange [{}:{}]\nset yrange [{}:{}]\n", exact(o_.x_lo - dx / 2),
                     exact(o_.x_hi + dx / 2), exact(o_.y_lo - dy / 2), exact(o_.y_hi + dy / 2));
    s += "set key outside right top\nset style fill solid 1.0\n";
    std::string plot = "plot 'basins.dat' using 1:2:3:4:5 with rgbimage notitle";
    for (std::size_t k = 0; k < attractors_.size() && k < 20; ++k)
      plot +=
          fmt::format(", keyentry with boxes fc rgb '{}' title {}", kColours[k % kColourCount],
                      gnuplotString(fmt::format("{} (period {}, {} cells)", attractors_[k].name,
                                                attractors_[k].period, r.cells_per_attractor[k])) +
                          " noenhanced");
    plot +=
        fmt::format(", keyentry with boxes fc rgb '#dcdcdc' title {}",
                    gnuplotString(fmt::format("other ({} cells)", r.cells_per_attractor.back())) +
                        " noenhanced");
    plot += "\n";
    s += "set terminal pngcairo size 1000,700\nset output 'basins.png'\n" + plot;
    s += "set terminal svg size 1000,700\nset output 'basins.svg'\n" + plot;
    runGnuplot(o_.out, "basins", s);
  }

  const core::SystemDescription& desc_;
  const BasinOptions& o_;
  core::LinearLagrangianSystem sys_;
  int xi_ = 0, yi_ = 1;
  double period_ = 0.0;
  std::vector<Attractor> attractors_;
  std::map<int, BasinCell> done_;
};

}  // namespace

std::vector<std::string> basinFiles() {
  std::vector<std::string> files{"study.json", "cells.csv", "summary.json", "basins.dat"};
  for (auto& f : figureFiles("basins")) files.push_back(f);
  return files;
}

BasinOutcome runBasins(const core::SystemDescription& system, const BasinOptions& options) {
  Grid grid(system, options);
  return grid.run();
}

}  // namespace impactkit::analysis
