#include "monte_carlo_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "provenance.hpp"

namespace impactkit::analysis {

namespace {

using nlohmann::json;

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

json quantilesJson(const std::vector<double>& v) {
  if (v.empty()) return nullptr;
  json q;
  for (double p : {0.05, 0.25, 0.5, 0.75, 0.95}) q[fmt::format("{}", p)] = quantile(v, p);
  return q;
}

}  // namespace

MonteCarloOutcome writeStudyReport(const core::SystemDescription& base, const MonteCarloOptions& o,
                                   const FinishedTrials& done, const StudyRun& run_info) {
  // Everything in `results` follows from the sorted trials alone (the digests are ordered by
  // (kind, index); the histograms are sums of counts), never from timing or completion order.
  int n = 0, ok = 0, synced = 0, failed = 0;
  std::vector<double> sync_times, rates;
  double worst_increase = 0.0;
  const auto& hist = done.histograms();
  const auto& hist_count = done.histogramCounts();
  json pairs = {{"count", 0},
                {"ok", 0},
                {"worst_max_V_increase_relative", 0.0},
                {"max_V_end_over_V0", 0.0},
                {"synchronized", 0}};
  long inadmissible = 0;
  json errors = json::array();
  for (const auto& [key, d] : done.digests()) {
    if (key.first == 1) {
      pairs["count"] = pairs["count"].get<int>() + 1;
      if (!d.ok) continue;
      pairs["ok"] = pairs["ok"].get<int>() + 1;
      pairs["worst_max_V_increase_relative"] =
          std::max(pairs["worst_max_V_increase_relative"].get<double>(), d.max_increase);
      pairs["max_V_end_over_V0"] =
          std::max(pairs["max_V_end_over_V0"].get<double>(), d.V0 > 0 ? d.V_end / d.V0 : 0.0);
      if (!std::isnan(d.sync_time)) pairs["synchronized"] = pairs["synchronized"].get<int>() + 1;
      continue;
    }
    ++n;
    if (!d.ok) {
      ++failed;
      if (errors.size() < 5) errors.push_back({{"index", key.second}, {"message", d.message}});
      continue;
    }
    ++ok;
    inadmissible += d.inadmissible;
    worst_increase = std::max(worst_increase, d.max_increase);
    if (!std::isnan(d.sync_time)) {
      ++synced;
      sync_times.push_back(d.sync_time);
    }
    if (!std::isnan(d.rate)) rates.push_back(d.rate);
  }
  const auto [ci_lo, ci_hi] = wilsonInterval(synced, n);
  json results;
  results["trials"] = n;
  results["trials_ok"] = ok;
  results["trials_failed"] = failed;
  results["fraction_synchronized"] = n ? static_cast<double>(synced) / n : 0.0;
  results["fraction_synchronized_ci"] = {ci_lo, ci_hi};
  results["sync_tolerance"] = o.sync_tolerance;
  results["sync_time_quantiles"] = quantilesJson(sync_times);
  results["rate_quantiles"] = quantilesJson(rates);
  results["worst_max_V_increase"] = worst_increase;  // relative to each trial's V0
  results["pairs"] = pairs;
  results["inadmissible_impacts"] = inadmissible;
  results["first_errors"] = errors;
  results["control"] =
      o.control == NegativeControl::None
          ? "none"
          : (o.control == NegativeControl::NewtonSlave ? "newton-slave" : "hold-closed");
  results["seed"] = o.seed;
  results["t_end"] = o.t_end;
  // Envelope: quantiles of V/V0 from the histograms (bin centres, 0.05-decade resolution).
  json envelope = json::array();
  for (int k = 0; k < kEnvelopePoints; ++k) {
    if (hist_count[static_cast<std::size_t>(k)] == 0) continue;
    auto q = [&](double p) {
      const int target = static_cast<int>(std::ceil(p * hist_count[static_cast<std::size_t>(k)]));
      int acc = 0;
      for (std::size_t b = 0; b < hist[static_cast<std::size_t>(k)].size(); ++b) {
        acc += hist[static_cast<std::size_t>(k)][b];
        if (acc >= std::max(target, 1))
          return std::pow(10.0, kHistLo + (static_cast<double>(b) + 0.5) * kHistBin);
      }
      return std::pow(10.0, kHistHi);
    };
    envelope.push_back({o.t_end * k / (kEnvelopePoints - 1), q(0.05), q(0.5), q(0.95)});
  }
  results["V_envelope"] = envelope;

  const bool complete = n == o.trials && pairs["count"].get<int>() == o.pairs;
  json run;
  run["complete"] = complete;
  run["wall_time_s"] = run_info.wall_time_s;
  run["threads"] = run_info.threads;
  run["ranks"] = run_info.ranks;
  run["path"] = run_info.path;
  addProvenance(run, o.command_line);
  const json summary = {{"results", results}, {"run", run}};
  writeFileAtomically(o.out / "summary.json", summary.dump(2) + "\n");

  // Pictures: histogram of sync times, V envelope on a log axis.
  std::string hist_data, env_data;
  for (double t : sync_times) hist_data += fmt::format("{}\n", t);
  for (const auto& e : envelope)
    env_data += fmt::format("{} {} {} {}\n", e[0].get<double>(), e[1].get<double>(),
                            e[2].get<double>(), e[3].get<double>());
  writeFileAtomically(o.out / "sync_times.dat", hist_data);
  writeFileAtomically(o.out / "envelope.dat", env_data);
  const double bin = std::max(o.t_end / 50.0, 1e-9);
  // Titles carry the system's name (user text): single-quoted literals, noenhanced.
  const std::string sync_title = gnuplotString(
      fmt::format("{}: synchronisation times ({} of {} trials)", base.name, synced, n));
  const std::string env_title = gnuplotString(
      fmt::format("{}: V(t) / V(0) over {} trials, median and 5-95 % band", base.name, n));
  std::string script = "set encoding utf8\n";
  for (const char* term : {"pngcairo size 900,500", "svg size 900,500"}) {
    const std::string ext = std::string(term).rfind("png", 0) == 0 ? "png" : "svg";
    script += fmt::format("set terminal {}\n", term);
    script += fmt::format("set output 'sync_times.{}'\nset title {} noenhanced\n", ext, sync_title);
    script +=
        "set xlabel 't_{sync} [s]'\nset ylabel 'trials'\nset style fill solid 0.6\nunset "
        "logscale\n";
    // Every bar one bin wide (smooth freq alone draws a box as wide as the gap to its neighbour).
    script += fmt::format("bin = {}\nset boxwidth bin absolute\nset xrange [0:{}]\n", bin, o.t_end);
    script += sync_times.empty() ? "set label 1 'no trial synchronised' at graph 0.4, 0.5\nplot 0 "
                                   "notitle\nunset label 1\n"
                                 : "plot 'sync_times.dat' using (bin*floor($1/bin)+bin/2):(1.0) "
                                   "smooth freq with boxes notitle\n";
    script += fmt::format("set output 'envelope.{}'\nset title {} noenhanced\n", ext, env_title);
    script +=
        "set xlabel 't [s]'\nset ylabel 'V / V(0)'\nset logscale y\nset format y '10^{%L}'\nset "
        "autoscale\n";
    script += env_data.empty()
                  ? "plot 1 notitle\n"
                  : "plot 'envelope.dat' using 1:2:4 with filledcurves lc rgb '#b0c4de' title "
                    "'5-95 %', '' using 1:3 with lines lw 2 lc rgb '#00008b' title 'median'\n";
  }

  // report.md
  std::string md = "# Monte-Carlo study of attractive incremental stability\n\n";
  md += fmt::format("System `{}`, {} trials over {} s, seed {}, control `{}`. Command: `{}`\n\n",
                    base.name, n, o.t_end, o.seed, results["control"].get<std::string>(),
                    o.command_line);
  md += fmt::format(
      "- Synchronised (V <= {:g} V0 from some time to the end): **{} of {}** = {:.4f}, 95 % Wilson "
      "interval [{:.4f}, {:.4f}].\n",
      o.sync_tolerance, synced, n, results["fraction_synchronized"].get<double>(), ci_lo, ci_hi);
  auto qline = [&](const char* name, const std::vector<double>& v, const char* unit) {
    if (v.empty()) return fmt::format("- {}: none\n", name);
    return fmt::format(
        "- {} quantiles (5/25/50/75/95 %): {:.4g} / {:.4g} / {:.4g} / {:.4g} / {:.4g} {}\n", name,
        quantile(v, 0.05), quantile(v, 0.25), quantile(v, 0.5), quantile(v, 0.75),
        quantile(v, 0.95), unit);
  };
  md += qline("Sync time", sync_times, "s");
  md += qline("Decay rate of V (fit of log V over the second half)", rates, "1/s");
  md += fmt::format(
      "- Worst largest increase of V on the output grid, relative to V0: {:.3g} (Theorem 1: <= 0 "
      "up to integration error).\n",
      worst_increase);
  if (failed) md += fmt::format("- **{} trials failed**; first: {}\n", failed, errors.dump());
  if (o.pairs > 0) {
    md += fmt::format(
        "- Pairs of slaves under the same chi: {} (ok {}), synchronised {}, worst relative V "
        "increase {:.3g}, largest V_end/V0 {:.3g}.\n",
        pairs["count"].get<int>(), pairs["ok"].get<int>(), pairs["synchronized"].get<int>(),
        pairs["worst_max_V_increase_relative"].get<double>(),
        pairs["max_V_end_over_V0"].get<double>());
  }
  if (o.control == NegativeControl::NewtonSlave) {
    md += fmt::format(
        "- Negative control, Newton-law slave: {} inadmissible post-impact velocities (gamma+ < 0 "
        "on a closed contact) over all trials; "
        "Theorem 1 does not cover this slave.\n",
        inadmissible);
  } else if (o.control == NegativeControl::HoldClosed) {
    md += fmt::format(
        "- Negative control, chi breaking Assumption A1: contact {} held closed from t = {} s on. "
        "Theorem 1 does not apply; "
        "V can stall at a positive level (eq. 40: K c = W lambda).\n",
        o.hold_contact, o.hold_from);
  }
  md += "\n![sync times](sync_times.svg)\n\n![V envelope](envelope.svg)\n";
  if (!complete) md += "\n**Incomplete**: the run was interrupted; `--resume` completes it.\n";
  writeFileAtomically(o.out / "report.md", md);
  // The pictures last: a gnuplot failure (one line, GnuplotError) leaves every data file complete.
  if (o.figure) runGnuplot(o.out, "figures", script);

  MonteCarloOutcome outcome;
  outcome.trials_done = n;
  outcome.trials_failed = failed;
  outcome.complete = complete;
  outcome.fraction_synchronized = results["fraction_synchronized"];
  return outcome;
}

}  // namespace impactkit::analysis
