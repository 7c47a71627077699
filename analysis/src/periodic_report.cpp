#include "impactkit/analysis/periodic_report.hpp"

#include <fmt/format.h>
#include <cmath>
#include <nlohmann/json.hpp>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "provenance.hpp"

namespace impactkit::analysis {

namespace {

nlohmann::json vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    a.push_back(std::isfinite(v(i)) ? nlohmann::json(v(i)) : nlohmann::json());
  return a;
}

const char* kindName(int kind) {
  return kind == 0 ? "grid" : kind == 1 ? "before" : "after";
}

}  // namespace

std::vector<std::string> periodicOutputFiles() {
  std::vector<std::string> files{"summary.json", "orbit.csv", "orbit_events.csv"};
  for (auto& f : figureFiles("orbit")) files.push_back(f);
  return files;
}

std::string orbitCsv(const core::LinearLagrangianSystem& system, const PeriodicOrbit& orbit) {
  const int f = system.dofs(), m = system.contacts();
  std::string out = "t,kind";
  for (int i = 1; i <= f; ++i) out += fmt::format(",q_{}", i);
  for (int i = 1; i <= f; ++i) out += fmt::format(",u_{}", i);
  for (int i = 1; i <= m; ++i) out += fmt::format(",g_{}", i);
  out += '\n';
  for (const auto& s : orbit.samples) {
    out += fmt::format("{:.17g},{}", s.t, kindName(s.kind));
    for (Eigen::Index i = 0; i < s.x.size(); ++i) out += fmt::format(",{:.17g}", s.x(i));
    for (Eigen::Index i = 0; i < s.g.size(); ++i) out += fmt::format(",{:.17g}", s.g(i));
    out += '\n';
  }
  return out;
}

int portraitCoordinate(const core::LinearLagrangianSystem& system) {
  if (system.contacts() == 0) return 0;
  Eigen::Index imax = 0;
  system.W().col(0).cwiseAbs().maxCoeff(&imax);
  return static_cast<int>(imax);
}

std::string periodicSummaryJson(const core::LinearLagrangianSystem& system,
                                const PeriodicOrbit& orbit, const PeriodicOrbitOptions& options,
                                const Eigen::VectorXd& guess, const std::string& guess_source,
                                const std::string& command_line) {
  const int f = system.dofs();
  nlohmann::json j;
  j["system"] = system.name();
  j["orbit"]["x0"] = vec(orbit.x0);
  j["orbit"]["q0"] = vec(orbit.x0.head(f));
  j["orbit"]["u0"] = vec(orbit.x0.tail(f));
  j["orbit"]["section"] = "t = 0 mod T (stroboscopic)";
  j["orbit"]["forcing_period"] = orbit.forcing_period;
  j["orbit"]["period_multiple"] = orbit.period_multiple;
  j["orbit"]["period"] = orbit.period;
  j["orbit"]["residual"] = orbit.residual;
  nlohmann::json ev = nlohmann::json::array();
  for (const auto& e : orbit.events)
    ev.push_back({{"t", e.t},
                  {"contact", e.contact},
                  {"kind", core::toString(e.kind)},
                  {"gamma_minus", e.gamma_minus},
                  {"gamma_plus", e.gamma_plus}});
  j["events"] = ev;
  nlohmann::json contacts = nlohmann::json::array();
  for (Eigen::Index i = 0; i < orbit.min_gap.size(); ++i) {
    const double flight = orbit.min_flight_gap(i);
    contacts.push_back(
        {{"contact", i},
         {"impacts", orbit.impacts_per_contact[static_cast<std::size_t>(i)]},
         {"min_gap", orbit.min_gap(i)},
         {"min_gap_t", orbit.min_gap_time(i)},
         {"min_flight_gap", std::isfinite(flight) ? nlohmann::json(flight) : nlohmann::json()}});
  }
  j["contacts"] = contacts;
  j["gap_scale"] = orbit.gap_scale;
  j["velocity_scale"] = orbit.velocity_scale;
  nlohmann::json mus = nlohmann::json::array();
  for (const auto& mu : orbit.multipliers)
    mus.push_back({{"re", mu.mu.real()},
                   {"im", mu.mu.imag()},
                   {"modulus", mu.modulus},
                   {"arg", mu.argument},
                   {"real", mu.real},
                   {"outside", mu.outside},
                   {"where", mu.where}});
  j["multipliers"] = mus;
  j["stability"] = orbit.stable ? "stable" : "unstable";
  nlohmann::json hist = nlohmann::json::array();
  for (const auto& h : orbit.history)
    hist.push_back({{"iteration", h.iteration},
                    {"residual", h.residual},
                    {"step", h.step},
                    {"lambda", h.lambda}});
  j["newton"]["history"] = hist;
  j["newton"]["iterations"] = orbit.history.empty() ? 0 : orbit.history.back().iteration;
  j["newton"]["guess"] = vec(guess);
  j["newton"]["guess_source"] = guess_source;
  j["newton"]["tolerance"] = options.tolerance;
  j["newton"]["globalisation"] = "backtracking line search on |F|^2 (Armijo)";
  j["options"] = {{"grazing_gap_tolerance", options.grazing_gap_tolerance},
                  {"grazing_velocity_tolerance", options.grazing_velocity_tolerance},
                  {"samples_per_period", options.samples_per_period},
                  {"max_iterations", options.max_iterations}};
  nlohmann::json run;
  addProvenance(run, command_line);
  j["run"] = run;
  return j.dump(2) + "\n";
}

std::string phasePortraitScript(const core::LinearLagrangianSystem& system,
                                const std::string& title) {
  const int f = system.dofs();
  const int i = portraitCoordinate(system);
  const int qcol = 3 + i, ucol = 3 + f + i;  // t,kind,q..,u..
  std::string s;
  s += "set datafile separator ','\n";
  s += "set key top right noenhanced\n";
  s += "set termoption noenhanced\n";
  s += fmt::format("set xlabel 'q_{0}'\nset ylabel 'u_{0}'\n", i + 1);
  s += "set title " + gnuplotString(title) + " noenhanced\n";
  s += "set grid\n";
  const std::string plot = fmt::format(
      "plot 'orbit.csv' skip 1 using (strcol(2) eq 'grid' ? ${0} : NaN):{1} with lines lw 2 "
      "lc rgb '#1f4e9c' title 'orbit (one period)', \\\n"
      "     'orbit.csv' skip 1 using (strcol(2) eq 'before' ? ${0} : NaN):{1} with points pt 7 "
      "ps 1.4 lc rgb '#c0392b' title 'before impact', \\\n"
      "     'orbit.csv' skip 1 using (strcol(2) eq 'after' ? ${0} : NaN):{1} with points pt 6 "
      "ps 1.6 lw 2 lc rgb '#27ae60' title 'after impact', \\\n"
      "     'orbit.csv' skip 1 every ::0::0 using {0}:{1} with points pt 5 ps 1.2 lc rgb "
      "'black' title 'x0 (t = 0)'\n",
      qcol, ucol);
  s += "set terminal pngcairo size 900,700\nset output 'orbit.png'\n" + plot;
  s += "set terminal svg size 900,700\nset output 'orbit.svg'\n" + plot;
  s += "unset output\n";
  return s;
}

void writePeriodicOutputs(const std::filesystem::path& dir,
                          const core::LinearLagrangianSystem& system, const PeriodicOrbit& orbit,
                          const PeriodicOrbitOptions& options, const Eigen::VectorXd& guess,
                          const std::string& guess_source, const std::string& command_line,
                          bool figure) {
  writeFileAtomically(dir / "orbit.csv", orbitCsv(system, orbit));
  std::string ev = "t,contact,kind,gamma_minus,gamma_plus\n";
  for (const auto& e : orbit.events)
    ev += fmt::format("{:.17g},{},{},{:.17g},{:.17g}\n", e.t, e.contact, core::toString(e.kind),
                      e.gamma_minus, e.gamma_plus);
  writeFileAtomically(dir / "orbit_events.csv", ev);
  writeFileAtomically(dir / "summary.json", periodicSummaryJson(system, orbit, options, guess,
                                                                guess_source, command_line));
  if (figure) {
    const std::string title =
        fmt::format("{}: period-{} orbit ({})", system.name(), orbit.period_multiple,
                    orbit.stable ? "stable" : "unstable");
    runGnuplot(dir, "orbit", phasePortraitScript(system, title));
  }
}

}  // namespace impactkit::analysis
