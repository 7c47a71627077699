#include "impactkit/analysis/continuation_report.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "provenance.hpp"

namespace impactkit::analysis {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

nlohmann::json vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    a.push_back(std::isfinite(v(i)) ? nlohmann::json(v(i)) : nlohmann::json());
  return a;
}

nlohmann::json finite(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

nlohmann::json pointJson(const ContinuationPoint& p) {
  nlohmann::json mus = nlohmann::json::array();
  for (const auto& mu : p.multipliers)
    mus.push_back(
        {{"re", mu.mu.real()}, {"im", mu.mu.imag()}, {"modulus", mu.modulus}, {"where", mu.where}});
  return {{"type", eventLabel(p.event)},
          {"branch", p.branch},
          {"point", p.index},
          {"parameter", p.parameter},
          {"period_multiple", p.period_multiple},
          {"x", vec(p.x)},
          {"norm", p.norm},
          {"stable", p.stable},
          {"multipliers", mus},
          {"impacts", p.impacts},
          {"grazing_measure", finite(p.grazing_measure)},
          {"arclength", p.arclength},
          {"detail", p.detail}};
}

// A label (about 2 characters at font 10, above its point) takes about this fraction of the
// 1100 x 700 figure's plot area (the key below it) in x and in y; two labels closer than that
// in both overlap.
constexpr double kLabelWidth = 0.04, kLabelHeight = 0.045;

// Which special points get a label: greedily, in the order found, each one whose position (in
// fractions of the data's range, which is gnuplot's autoscaled plot area up to its rounding)
// is at least a label's size from every label placed before it.
std::vector<bool> separatedLabels(const ContinuationResult& r,
                                  const std::vector<ContinuationPoint>& specials) {
  double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf;
  for (const auto& b : r.branches)
    for (const auto& p : b.points) {
      x0 = std::min(x0, p.parameter);
      x1 = std::max(x1, p.parameter);
      y0 = std::min(y0, p.norm);
      y1 = std::max(y1, p.norm);
    }
  const double sx = x1 > x0 ? x1 - x0 : 1.0, sy = y1 > y0 ? y1 - y0 : 1.0;
  std::vector<bool> out(specials.size(), false);
  std::vector<std::pair<double, double>> placed;
  for (std::size_t i = 0; i < specials.size(); ++i) {
    const double x = (specials[i].parameter - x0) / sx, y = (specials[i].norm - y0) / sy;
    const bool clear = std::none_of(placed.begin(), placed.end(), [&](const auto& q) {
      return std::abs(q.first - x) < kLabelWidth && std::abs(q.second - y) < kLabelHeight;
    });
    if (clear) {
      placed.emplace_back(x, y);
      out[i] = true;
    }
  }
  return out;
}

}  // namespace

std::vector<std::string> continuationOutputFiles() {
  std::vector<std::string> files{"summary.json", "branches.csv"};
  for (auto& f : figureFiles("branches")) files.push_back(f);
  return files;
}

std::string branchesCsvHeader(int n) {
  std::string s = "branch,point,parameter,period_multiple,norm,stable";
  for (int i = 0; i < n; ++i) s += fmt::format(",x_{}", i);
  for (int i = 0; i < n; ++i) s += fmt::format(",mu_{0}_re,mu_{0}_im", i);
  return s + ",event\n";
}

std::string branchesCsvRow(const ContinuationPoint& p) {
  std::string s = fmt::format("{},{},{:.17g},{},{:.17g},{}", p.branch, p.index, p.parameter,
                              p.period_multiple, p.norm, p.stable ? 1 : 0);
  for (Eigen::Index i = 0; i < p.x.size(); ++i) s += fmt::format(",{:.17g}", p.x(i));
  for (const auto& mu : p.multipliers)
    s += fmt::format(",{:.17g},{:.17g}", mu.mu.real(), mu.mu.imag());
  return s + "," + eventLabel(p.event) + "\n";
}

std::string continuationSummaryJson(const std::string& system_name, const ContinuationOptions& o,
                                    const ContinuationResult& r, const std::string& command_line) {
  nlohmann::json j;
  j["system"] = system_name;
  j["parameter"] = {
      {"name", o.parameter.name()}, {"unit", o.parameter.unit()}, {"from", o.from}, {"to", o.to}};
  j["interrupted"] = r.interrupted;
  nlohmann::json special = nlohmann::json::array();
  for (const auto& p : r.specialPoints()) special.push_back(pointJson(p));
  j["special_points"] = special;
  nlohmann::json branches = nlohmann::json::array();
  for (const auto& b : r.branches) {
    nlohmann::json e{
        {"branch", b.id},
        {"period_multiple", b.period_multiple},
        {"parent", b.parent < 0 ? nlohmann::json() : nlohmann::json(b.parent)},
        {"parent_point", b.parent_point < 0 ? nlohmann::json() : nlohmann::json(b.parent_point)},
        {"points", b.points.size()},
        {"stop_reason", b.stop_reason}};
    if (!b.points.empty()) {
      e["first"] = pointJson(b.points.front());
      e["last"] = pointJson(b.points.back());
    }
    branches.push_back(e);
  }
  j["branches"] = branches;
  j["options"] = {{"period_multiple", o.orbit.map.period_multiple},
                  {"initial_step", o.initial_step},
                  {"min_step", o.min_step},
                  {"max_step", o.max_step},
                  {"growth", o.growth},
                  {"shrink", o.shrink},
                  {"fast_iterations", o.fast_iterations},
                  {"max_corrector_iterations", o.max_corrector_iterations},
                  {"corrector_tolerance", o.corrector_tolerance},
                  {"min_tangent_cosine", o.min_tangent_cosine},
                  {"parameter_step", o.parameter_step},
                  {"location_tolerance", o.location_tolerance},
                  {"grazing_measure_stop", o.grazing_measure_stop},
                  {"max_points", o.max_points},
                  {"switch_branches", o.switch_branches},
                  {"switch_eps", o.switch_eps},
                  {"max_period_multiple", o.max_period_multiple},
                  {"max_branches", o.max_branches},
                  {"samples_per_period", o.orbit.samples_per_period}};
  j["norm"] = "RMS of |x(t)|_2 over the orbit's period";
  nlohmann::json run;
  addProvenance(run, command_line);
  j["run"] = run;
  return j.dump(2) + "\n";
}

std::string continuationFigureScript(const ContinuationResult& r,
                                     const std::string& parameter_label, const std::string& title) {
  static const char* colours[] = {"#1f4e9c", "#c0392b", "#27ae60", "#8e44ad",
                                  "#d35400", "#16a085", "#7f8c8d", "#2c3e50"};
  std::string data, plot;
  int block = 0;
  std::map<int, bool> keyed;  // period multiple -> has a key entry
  for (const auto& b : r.branches) {
    // Segment (k, k + 1) takes the stability of its end that is not a bifurcation point (a
    // located PD / LP / NS point has |mu| = 1 up to the location tolerance); consecutive
    // segments of one stability make one curve.
    auto special = [](const ContinuationPoint& p) {
      return p.event == ContinuationEvent::PeriodDoubling || p.event == ContinuationEvent::Fold ||
             p.event == ContinuationEvent::NeimarkSacker;
    };
    auto segmentStable = [&](std::size_t k) {
      return special(b.points[k]) ? b.points[k + 1].stable : b.points[k].stable;
    };
    std::size_t i = 0;
    while (i + 1 < b.points.size()) {
      const bool stable = segmentStable(i);
      std::size_t j = i + 1;  // the curve runs over the points i..j
      while (j + 1 < b.points.size() && segmentStable(j) == stable) ++j;
      data += fmt::format("$b{} << EOD\n", block);
      for (std::size_t k = i; k <= j; ++k)
        data += fmt::format("{:.12g} {:.12g}\n", b.points[k].parameter, b.points[k].norm);
      data += "EOD\n";
      const int log2k = static_cast<int>(std::lround(std::log2(b.period_multiple)));
      const char* colour = colours[static_cast<std::size_t>(log2k) % 8];
      std::string key = "notitle";
      if (!keyed[b.period_multiple] && stable) {
        key = fmt::format("title 'period {}'", b.period_multiple);
        keyed[b.period_multiple] = true;
      }
      plot +=
          fmt::format("{}$b{} using 1:2 with lines lw 2 dt {} lc rgb '{}' {}",
                      plot.empty() ? "plot " : ", \\\n     ", block, stable ? 1 : 2, colour, key);
      ++block;
      i = j;
    }
  }
  // Every special point is drawn; only those far enough from every label already placed are
  // labelled (in the order found, so the first doublings of a cascade keep theirs), the rest are
  // counted in the key: where a cascade accumulates the labels would overlap.
  const auto specials = r.specialPoints();
  const auto labelled = separatedLabels(r, specials);
  std::size_t unlabelled = 0;
  data += "$special << EOD\n";
  for (const auto& p : specials) data += fmt::format("{:.12g} {:.12g}\n", p.parameter, p.norm);
  data += "EOD\n$labels << EOD\n";
  for (std::size_t i = 0; i < specials.size(); ++i) {
    if (labelled[i])
      data += fmt::format("{:.12g} {:.12g} {}\n", specials[i].parameter, specials[i].norm,
                          eventLabel(specials[i].event));
    else
      ++unlabelled;
  }
  data += "EOD\n";
  if (!specials.empty()) {
    const std::string key =
        unlabelled == 0 ? std::string("special points")
                        : fmt::format("special points ({} unlabelled: too close)", unlabelled);
    plot += (plot.empty() ? "plot " : std::string(", \\\n     ")) +
            "$special using 1:2 with points pt 7 ps 1.3 lc rgb 'black' title " +
            gnuplotString(key) +
            ", \\\n     $labels using 1:2:3 with labels offset 0,1.1 font ',10' notitle";
  }
  if (plot.empty()) plot = "plot NaN notitle";
  plot += "\n";
  std::string s = data;
  s += "set key below horizontal noenhanced\n";
  s += "set termoption noenhanced\n";
  s += "set xlabel " + gnuplotString(parameter_label) + "\n";
  s += "set ylabel 'orbit norm (RMS of |x(t)|)'\n";
  s += "set title " + gnuplotString(title) + " noenhanced\n";
  s += "set grid\n";
  s += "set terminal pngcairo size 1100,700\nset output 'branches.png'\n" + plot;
  s += "set terminal svg size 1100,700\nset output 'branches.svg'\n" + plot;
  s += "unset output\n";
  return s;
}

}  // namespace impactkit::analysis
