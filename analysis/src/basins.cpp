#include "impactkit/analysis/basins.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/analysis/study_runner.hpp"
#include "impactkit/analysis/system_parameter.hpp"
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

class Grid final : public StudyUnits {
 public:
  Grid(const core::SystemDescription& d, const BasinOptions& o) : desc_(d), o_(o), sys_(d) {}

  BasinOutcome run() {
    validate();
    StudyRunnerOptions r = studyRunnerOptions(o_);
    r.results = "cells.csv";
    r.header = header();
    r.fingerprint = fingerprintJson();
    r.files = basinFiles();
    r.out_field = "basins.out";
    r.exists_hint = " exists (use --resume to continue, or another directory)";
    StudyRunner runner(std::move(r));
    const StudyRunStats stats = runner.run(*this);
    const json end = runner.finish([&] {
      BasinOutcome result;
      result.cells_total = o_.nx * o_.ny;
      result.cells_done = static_cast<int>(done_.size());
      result.complete = result.cells_done == result.cells_total;
      result.interrupted = stats.interrupted;
      for (const auto& [c, cell] : done_)
        if (!cell.ok && !cell.infeasible)
          ++result.cells_failed;
        else if (cell.infeasible)
          ++result.cells_infeasible;
      if (result.complete) {
        classify();
        std::vector<std::string> lines;
        for (const auto& [c, cell] : done_) lines.push_back(lineOf(cell));
        runner.rewriteResults(lines);
        result.attractors = static_cast<int>(attractors_.size());
        result.cells_per_attractor.assign(attractors_.size() + 1, 0);
        for (const auto& [c, cell] : done_) {
          ++result
                .cells_per_attractor[cell.attractor >= 0 ? static_cast<std::size_t>(cell.attractor)
                                                         : attractors_.size()];
          result.cells.push_back(cell);
        }
      }
      writeSummary(result);
      if (result.complete && o_.figure) render(result);
      outcome_ = result;
      return json{{"cells_done", result.cells_done},
                  {"cells_total", result.cells_total},
                  {"cells_failed", result.cells_failed},
                  {"cells_infeasible", result.cells_infeasible},
                  {"complete", result.complete},
                  {"interrupted", result.interrupted},
                  {"attractors", result.attractors},
                  {"cells_per_attractor", result.cells_per_attractor}};
    });
    if (stats.root) return outcome_;
    // Another rank: the root's counts (the cells themselves stay with the root).
    BasinOutcome result;
    result.cells_done = end["cells_done"];
    result.cells_total = end["cells_total"];
    result.cells_failed = end["cells_failed"];
    result.cells_infeasible = end["cells_infeasible"];
    result.complete = end["complete"];
    result.interrupted = end["interrupted"];
    result.attractors = end["attractors"];
    result.cells_per_attractor = end["cells_per_attractor"].get<std::vector<int>>();
    return result;
  }

  // StudyUnits: a unit is one cell of the cells still to do; its record one line of cells.csv.
  bool resumeLine(const std::string& line, const std::string& /*where*/) override {
    auto cell = parseLine(line);
    if (!cell) return false;  // not a whole line of this grid: the cell reruns
    cell->message = cell->ok ? "" : "failed (earlier run)";
    const int c = cell->iy * o_.nx + cell->ix;
    finished_.insert(c);
    done_[c] = std::move(*cell);
    return true;
  }
  [[nodiscard]] std::string resumeState() const override {
    return json(std::vector<int>(finished_.begin(), finished_.end())).dump();
  }
  void adoptResumeState(const std::string& state) override {
    for (int c : json::parse(state)) finished_.insert(c);
  }
  std::size_t plan(int /*workers*/) override {
    for (int c = 0; c < o_.nx * o_.ny; ++c)
      if (!finished_.contains(c)) todo_.push_back(c);
    return todo_.size();
  }
  [[nodiscard]] std::size_t pendingRecords() const override { return todo_.size(); }
  bool run(std::size_t unit, const std::function<bool(StudyRecord)>& emit) override {
    BasinCell cell;
    try {
      cell = runCell(todo_[unit]);
    } catch (const SweepInterrupted&) {
      return false;
    }
    std::string line = lineOf(cell);
    (void)emit({std::move(line), "", std::move(cell)});
    return true;
  }
  bool accept(StudyRecord& record) override {
    std::optional<BasinCell> cell;
    if (auto* p = std::any_cast<BasinCell>(&record.payload)) {
      cell = std::move(*p);
    } else {
      cell = parseLine(record.line);
      if (!cell) throw laws::NumericalError("basins: a malformed cell from another rank");
    }
    const int c = cell->iy * o_.nx + cell->ix;
    if (done_.contains(c)) return false;
    done_[c] = std::move(*cell);
    return true;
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
    return s;
  }

  /// One line of cells.csv back as a cell; nullopt when it is not a whole line of this grid.
  [[nodiscard]] std::optional<BasinCell> parseLine(const std::string& line) const {
    const int f = desc_.dofs();
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    if (static_cast<int>(c.size()) != 7 + 2 * f) return std::nullopt;  // a torn line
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
      if (b.ix < 0 || b.ix >= o_.nx || b.iy < 0 || b.iy >= o_.ny) return std::nullopt;
      if (lineOf(b) != line) return std::nullopt;  // not a whole line of this grid
      return b;
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }

  json fingerprintJson() const {
    json f;
    f["system"] = desc_.name;
    f["system-content-hash"] = systemContentHash(desc_);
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
  std::map<int, BasinCell> done_;  // the root's finished cells
  std::set<int> finished_;         // the cells done before this run (every rank)
  std::vector<int> todo_;          // the cells still to do, in row-major order
  BasinOutcome outcome_;           // the root's
};

}  // namespace

std::vector<std::string> basinFiles() {
  std::vector<std::string> files{"study.json", "cells.csv", "summary.json", "basins.dat"};
  for (auto& f : figureFiles("basins")) files.push_back(f);
  return files;
}

std::vector<KnownOrbit> readKnownOrbits(const fs::path& path,
                                        const core::SystemDescription& system) {
  nlohmann::json j;
  {
    std::ifstream in(path);
    if (!in) throw laws::InputError("basins.orbits", path.string() + ": cannot be read");
    try {
      j = nlohmann::json::parse(in);
    } catch (const std::exception&) {
      throw laws::InputError("basins.orbits", path.string() + ": not a JSON file");
    }
  }
  if (j.is_object() && j.contains("orbit")) return {readKnownOrbit(path)};
  if (!j.is_object() || !j.contains("branches") || !j.contains("parameter") ||
      !j["parameter"].is_object() || !j["parameter"].contains("name") ||
      !j["parameter"]["name"].is_string())
    throw laws::InputError("basins.orbits",
                           path.string() +
                               ": not a summary.json of impactkit periodic (orbit) or of impactkit "
                               "continue (parameter, branches)");
  SystemParameter parameter;
  double value = 0.0;
  std::vector<OverlayPoint> points;
  const fs::path csv = path.parent_path() / "branches.csv";
  PeriodicOrbitOptions shooting;
  try {
    parameter = parseSystemParameter(j["parameter"]["name"].get<std::string>());
    checkSystemParameter(parameter, system);
    value = systemParameterValue(parameter, system);
    points = overlayBranches(csv, system, parameter, {}, shooting.map.tangent.simulation,
                             shooting.map.frequency_tolerance);
  } catch (const laws::InputError& e) {
    throw laws::InputError("basins.orbits", fmt::format("{}: {}", path.string(), e.message()));
  }
  const auto sys = systemAtParameter(parameter, system, value, true);
  std::map<int, std::vector<const OverlayPoint*>> branches;
  for (const auto& p : points) branches[p.branch].push_back(&p);
  std::vector<KnownOrbit> found;
  std::vector<std::vector<Eigen::VectorXd>> cycles;
  std::vector<std::string> notes;  // what each branch has at the value, for the refusal
  for (const auto& [b, pts] : branches) {
    const int k = pts.front()->period_multiple;
    double lo = pts.front()->parameter, hi = lo;
    std::vector<Eigen::VectorXd> guesses;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const OverlayPoint& a = *pts[i];
      lo = std::min(lo, a.parameter);
      hi = std::max(hi, a.parameter);
      if (a.parameter == value) guesses.push_back(a.section.front().x);
      if (i + 1 == pts.size()) continue;
      const OverlayPoint& c = *pts[i + 1];
      // A segment that crosses the value (its ends strictly on either side): the linear
      // interpolation between its ends is the guess.
      if ((a.parameter - value) * (c.parameter - value) < 0.0) {
        const double s = (value - a.parameter) / (c.parameter - a.parameter);
        guesses.push_back(a.section.front().x + s * (c.section.front().x - a.section.front().x));
      }
    }
    const std::string label = fmt::format("branch {} (period {})", b, k);
    if (guesses.empty()) {
      notes.push_back(fmt::format("{} covers [{}, {}]", label, lo, hi));
      continue;
    }
    for (const auto& guess : guesses) {
      PeriodicOrbitOptions po = shooting;
      po.map.period_multiple = k;
      PeriodicOrbit orbit;
      try {
        const StroboscopicMap map(sys, po.map);
        orbit = findPeriodicOrbit(map, guess, po);
      } catch (const laws::NumericalError& e) {
        notes.push_back(fmt::format("{}: shooting failed ({})", label, e.what()));
        continue;
      }
      if (!orbit.stable) {
        notes.push_back(
            fmt::format("{} is unstable there (|mu|max = {:.4g})", label,
                        orbit.multipliers.empty() ? 0.0 : orbit.multipliers[0].modulus));
        continue;
      }
      std::vector<Eigen::VectorXd> cycle{orbit.x0};
      if (k > 1)
        for (const auto& smp : runSection(sys, orbit.x0, 0, k - 1, {}, po.map.tangent.simulation,
                                          po.map.frequency_tolerance)
                                   .samples)
          cycle.push_back(smp.x);
      cycle = dedupe(cycle, kBasinTolerance);
      // The same cycle from another branch or segment (a period-doubled branch at its own
      // period-doubling point, a fold's two sides meeting) is kept once.
      if (std::any_of(cycles.begin(), cycles.end(),
                      [&](const auto& c) { return sameCycle(c, cycle, kBasinTolerance); }))
        continue;
      cycles.push_back(cycle);
      found.push_back({label, orbit.x0, k});
    }
  }
  if (found.empty()) {
    std::string why;
    for (const auto& n : notes) why += (why.empty() ? "" : "; ") + n;
    throw laws::InputError("basins.orbits",
                           fmt::format("{}: no stable orbit at {} = {} ({})", path.string(),
                                       parameter.name(), value, why.empty() ? "no branch" : why));
  }
  return found;
}

BasinOutcome runBasins(const core::SystemDescription& system, const BasinOptions& options) {
  Grid grid(system, options);
  return grid.run();
}

}  // namespace impactkit::analysis
