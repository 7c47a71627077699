#include "impactkit/proofs_checks/check_suite.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/proofs_checks/certification.hpp"
#include "impactkit/proofs_checks/corollary1_continuity.hpp"
#include "impactkit/proofs_checks/energy_identity.hpp"
#include "impactkit/proofs_checks/proposition2_bounds.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"
#include "impactkit/proofs_checks/theorem1_ais.hpp"
#include "impactkit/version.hpp"

namespace impactkit::proofs_checks {
namespace {

// Round-off allowance of the law checks (eq. 15 residual, Remark 2 energy gain), relative to T.
constexpr double kLawRoundOff = 1e-10;

CheckResult energyCheck(const core::LinearLagrangianSystem& s, const CheckSuiteOptions& o,
                        bool dissipativity) {
  const auto all = laws::ContactSet::all(s.contacts());
  const auto e = checkEnergyIdentity(s.delassus(), s.impactLaw(), all, o.samples, o.seed);
  CheckResult r;
  if (!dissipativity) {
    r.name = "energy_identity";
    r.claim = "eq. 15: the kinetic energy change of an impact equals gamma_bar^T Lambda";
    r.figures = {{"samples", e.samples},
                 {"max_relative_residual", e.max_relative_residual},
                 {"tolerance", kLawRoundOff}};
    r.status = e.max_relative_residual <= kLawRoundOff ? CheckStatus::Pass : CheckStatus::Fail;
    r.message = fmt::format(
        "{} sampled impacts on all contacts: largest |T+ - T- - gamma_bar^T Lambda| / T = {:.2e}",
        e.samples, e.max_relative_residual);
  } else {
    r.name = "dissipativity";
    r.claim = "Remark 2: for gamma- <= 0 the impact dissipates energy, T+ <= T-";
    r.figures = {{"samples", e.samples},
                 {"max_relative_energy_gain", e.max_relative_energy_gain_geometric},
                 {"tolerance", kLawRoundOff}};
    r.status = e.max_relative_energy_gain_geometric <= kLawRoundOff ? CheckStatus::Pass
                                                                    : CheckStatus::Fail;
    r.message = fmt::format("{} sampled impacts with gamma- <= 0: largest (T+ - T-) / T- = {:.2e}",
                            e.samples, e.max_relative_energy_gain_geometric);
  }
  return r;
}

CheckResult monotonicityCheck(const core::LinearLagrangianSystem& s, const CheckSuiteOptions& o,
                              bool& monotone_switched) {
  CheckResult r;
  r.name = "maximal_monotonicity";
  r.claim =
      "Definition 3, Proposition 1: the impact map is maximal monotone (L_S <= 1), on every closed "
      "set, for the "
      "switched (all gamma-) and geometric (gamma- <= 0) domains; sampled and exact verdicts agree";
  const auto subsets = CertificationProblem::allNonemptySubsets(s.contacts());
  bool pass = true;
  std::string msg;
  for (auto domain : {CertificationDomain::Switched, CertificationDomain::Geometric}) {
    const CertificationProblem problem(s.M(), s.W(), s.impactLaw(), domain, subsets);
    CertificationOptions co;
    co.sampled.samples = o.samples;
    co.sampled.seed = o.seed;
    const auto c = certify(problem, co);
    const std::string d = toString(domain);
    r.figures["L_S_" + d] = c.exact.L_S;
    r.figures["L_Z_" + d] = c.exact.L_Z;
    r.figures["sampled_max_ratio_S_" + d] = c.sampled.max_ratio_S;
    r.figures["agree_" + d] = c.agree ? 1.0 : 0.0;
    if (domain == CertificationDomain::Switched) monotone_switched = c.exact.monotone && c.agree;
    pass = pass && c.exact.monotone && c.agree;
    msg +=
        fmt::format("{}: L_S = {:.6f}, L_Z = {:.6f}, {}, methods {}; ", d, c.exact.L_S, c.exact.L_Z,
                    c.exact.monotone ? "monotone" : "NOT monotone", c.agree ? "agree" : "DISAGREE");
  }
  r.status = pass ? CheckStatus::Pass : CheckStatus::Fail;
  r.message = msg + fmt::format("{} closed sets each", subsets.size());
  return r;
}

CheckResult assumptionsCheck(const core::LinearLagrangianSystem& s, const CheckSuiteOptions& o,
                             bool a3) {
  CheckResult r;
  r.name = "assumptions";
  r.claim =
      "Theorem 1's assumptions: (A1) the master's chi is of class K^m (every contact opens again), "
      "(A2) bounded "
      "forcing, (A3) a maximal monotone impact map";
  if (!s.description().master) {
    r.status = CheckStatus::NotApplicable;
    r.message = "the system has no master initial state";
    return r;
  }
  const auto result = core::simulateMaster(s, *s.description().master, o.t_end);
  const auto& events = result.log.events();
  bool a1 = true;
  std::string per_contact;
  for (int i = 0; i < s.contacts(); ++i) {
    double longest_closed = 0.0, shortest_open = INFINITY, closed_since = -1.0, open_since = 0.0;
    long closures = 0;
    for (const auto& e : events) {
      if (e.contact != i) continue;
      if (e.kind == core::EventKind::Close) {
        shortest_open = std::min(shortest_open, e.t - open_since);
        closed_since = e.t;
        ++closures;
      } else if (e.kind == core::EventKind::Open && closed_since >= 0) {
        longest_closed = std::max(longest_closed, e.t - closed_since);
        closed_since = -1.0;
        open_since = e.t;
      }
    }
    // A contact still closed at the end counts as reopening only if that stretch is shorter than
    // a tenth of the horizon (the run may simply have ended inside a persistent-contact phase).
    const bool stuck_at_end = closed_since >= 0 && o.t_end - closed_since > 0.1 * o.t_end;
    if (closed_since >= 0) longest_closed = std::max(longest_closed, o.t_end - closed_since);
    a1 = a1 && !stuck_at_end;
    r.figures[fmt::format("contact{}_longest_closed", i)] = longest_closed;
    r.figures[fmt::format("contact{}_shortest_open_window", i)] =
        std::isfinite(shortest_open) ? shortest_open : o.t_end;
    r.figures[fmt::format("contact{}_closures", i)] = static_cast<double>(closures);
    per_contact +=
        fmt::format("{}contact {}: {} closures, longest closed {:.3g} s{}", i > 0 ? "; " : "", i,
                    closures, longest_closed, stuck_at_end ? " (still closed at the end)" : "");
  }
  const double f_max = s.forcing().bound();
  const bool a2 = std::isfinite(f_max);
  r.figures["A1"] = a1;
  r.figures["A2"] = a2;
  r.figures["A3"] = a3;
  r.figures["f_max"] = f_max;
  r.status = a1 && a2 && a3 ? CheckStatus::Pass : CheckStatus::Fail;
  r.message =
      fmt::format("(A1) {} over {} s ({}); (A2) {} with f_max = {:.4g}; (A3) {}. Theorem 1 {}.",
                  a1 ? "holds" : "fails", o.t_end, per_contact, a2 ? "holds" : "fails", f_max,
                  a3 ? "holds" : "fails", a1 && a2 && a3 ? "applies" : "does not apply");
  return r;
}

CheckResult observerCheck(const core::LinearLagrangianSystem& s, const CheckSuiteOptions& o) {
  CheckResult r;
  r.name = "observer";
  r.claim =
      "Section 7: the slave driven only by the master's collision times synchronises: V (eq. 47) "
      "non-increasing, V -> 0";
  if (!s.description().master || !s.description().slave) {
    r.status = CheckStatus::NotApplicable;
    r.message = "the system needs both a master and a slave initial state";
    return r;
  }
  analysis::RunRequest req;
  req.mode = analysis::RunMode::Observe;
  req.master = s.description().master;
  req.slave = s.description().slave;
  req.t_end = o.t_end;
  req.out_dir = o.out / "observer";
  req.system_label = s.name();
  req.stop = o.stop;
  const auto outcome = [&] {
    try {
      return analysis::runToDirectory(s, req);
    } catch (const analysis::RunInterrupted&) {
      throw StudyInterrupted("check: interrupted (observer run)");
    }
  }();
  const auto& sm = outcome.summary;
  // "Non-increasing" up to the integration error: 1e-6 V0 (the default tolerances' target).
  const double tol = 1e-6 * sm.V0;
  r.figures = {{"V0", sm.V0},
               {"V_end", sm.V_end},
               {"V_end_over_V0", sm.V0 > 0 ? sm.V_end / sm.V0 : 0.0},
               {"max_V_increase", sm.max_V_increase},
               {"increase_tolerance", tol},
               {"sync_time", sm.sync_time ? *sm.sync_time : -1.0}};
  const bool pass = sm.max_V_increase <= tol && sm.V_end < 1e-3 * sm.V0;
  r.status = pass ? CheckStatus::Pass : CheckStatus::Fail;
  r.message = fmt::format(
      "over {} s: V0 = {:.4g}, V_end / V0 = {:.3e}, largest increase of V {:.2e} (tolerance "
      "{:.1e}), sync time {}",
      o.t_end, sm.V0, sm.V0 > 0 ? sm.V_end / sm.V0 : 0.0, sm.max_V_increase, tol,
      sm.sync_time ? fmt::format("{:.4g} s", *sm.sync_time) : std::string("not reached"));
  return r;
}

}  // namespace

const std::vector<std::string>& checkNames() {
  static const std::vector<std::string> names = {
      "energy_identity", "dissipativity",         "maximal_monotonicity", "assumptions",
      "theorem1_ais",    "corollary1_continuity", "proposition2_bounds",  "observer"};
  return names;
}

std::vector<CheckResult> runCheckSuite(const core::LinearLagrangianSystem& s,
                                       const CheckSuiteOptions& o) {
  for (const auto& n : o.only) {
    if (std::find(checkNames().begin(), checkNames().end(), n) == checkNames().end()) {
      std::string known;
      for (const auto& k : checkNames()) {
        if (!known.empty()) known += ", ";
        known += k;
      }
      throw laws::InputError("check_suite.only",
                             "unknown check '" + n + "' (known: " + known + ")");
    }
  }
  auto wanted = [&](const std::string& n) {
    return o.only.empty() || std::find(o.only.begin(), o.only.end(), n) != o.only.end();
  };
  const auto total =
      static_cast<std::size_t>(std::count_if(checkNames().begin(), checkNames().end(), wanted));
  // One CheckResult per wanted name: out.size() is the number of checks done.
  std::vector<CheckResult> out;
  auto add = [&](CheckResult r) {
    out.push_back(std::move(r));
    if (o.on_progress) o.on_progress(out.size(), total);
    throwIfStopped(o.stop, "check");  // before the next check
  };
  if (o.on_progress) o.on_progress(0, total);
  throwIfStopped(o.stop, "check");
  if (wanted("energy_identity")) add(energyCheck(s, o, false));
  if (wanted("dissipativity")) add(energyCheck(s, o, true));
  bool a3 = false;
  if (wanted("maximal_monotonicity") || wanted("assumptions") || wanted("theorem1_ais")) {
    CheckResult mm = monotonicityCheck(s, o, a3);
    if (wanted("maximal_monotonicity")) add(std::move(mm));
  }
  if (wanted("assumptions")) add(assumptionsCheck(s, o, a3));
  if (wanted("theorem1_ais")) {
    Theorem1Options t;
    t.t_end = o.t_end;
    t.seed = o.seed;
    CheckResult r = checkTheorem1(s, t);
    // The check draws switching signals of class K^m (A1 by construction); A2 and A3 are the
    // system's. A theorem whose assumptions fail claims nothing: not applicable, never pass.
    const bool a2 = std::isfinite(s.forcing().bound());
    if (!a2 || !a3) {
      r.status = CheckStatus::NotApplicable;
      r.message = fmt::format(
          "Theorem 1 does not apply: assumption {} fails on this system{}. "
          "Measured anyway: {}",
          !a3 ? "(A3) (the impact law is not maximal monotone)" : "(A2) (unbounded forcing)",
          !a3 && !a2 ? " (and (A2))" : "", r.message);
    }
    add(std::move(r));
  }
  if (wanted("corollary1_continuity")) {
    Corollary1Options c;
    c.t_end = std::min(o.t_end, 50.0);
    c.seed = o.seed;
    add(checkCorollary1(s, c));
  }
  if (wanted("proposition2_bounds")) {
    Proposition2Options p;
    p.t_end = std::min(o.t_end, 100.0);
    p.seed = o.seed;
    add(checkProposition2(s, p));
  }
  if (wanted("observer")) add(observerCheck(s, o));
  return out;
}

void writeCheckReport(const core::LinearLagrangianSystem& s, const CheckSuiteOptions& o,
                      const std::vector<CheckResult>& results) {
  nlohmann::json j;
  j["system"] = s.name();
  j["version"] = kVersion;
  j["seed"] = o.seed;
  j["t_end"] = o.t_end;
  j["checks"] = nlohmann::json::array();
  std::string md = fmt::format(
      "# impactkit check: `{}`\n\nimpactkit {}, seed {}, horizon {} s. Each row is one claim of "
      "the paper "
      "checked numerically on this system (docs/theory.md links each to its code).\n\n"
      "| check | status | claim |\n|---|---|---|\n",
      s.name(), kVersion, o.seed, o.t_end);
  for (const auto& r : results) {
    nlohmann::json c;
    c["name"] = r.name;
    c["claim"] = r.claim;
    c["status"] = toString(r.status);
    c["figures"] = r.figures;
    c["message"] = r.message;
    j["checks"].push_back(c);
    md += fmt::format("| `{}` | **{}** | {} |\n", r.name, toString(r.status), r.claim);
  }
  md += "\n";
  for (const auto& r : results) {
    md += fmt::format("## {} — {}\n\n{}\n\n{}\n\n| figure | value |\n|---|---|\n", r.name,
                      toString(r.status), r.claim, r.message);
    for (const auto& [k, v] : r.figures) md += fmt::format("| {} | {:.6g} |\n", k, v);
    if (r.name == "observer" && r.status != CheckStatus::NotApplicable)
      md += "\n![observer](observer/figure.svg)\n";
    md += "\n";
  }
  analysis::writeFileAtomically(o.out / "report.json", j.dump(2) + "\n");
  analysis::writeFileAtomically(o.out / "report.md", md);
}

void checkCheckSuiteOptions(const core::LinearLagrangianSystem& system,
                            const CheckSuiteOptions& options, bool force) {
  if (!(options.t_end > 0) || !std::isfinite(options.t_end))
    throw laws::InputError("check_suite.t_end", "must be a positive number");
  if (options.samples < 1) throw laws::InputError("check_suite.samples", "must be >= 1");
  if (force) return;
  // The largest run of the suite is the observer (master and slave over t_end, trajectory.csv on
  // the default grid): analysis::RunLimits as simulate and observe apply them.
  try {
    analysis::checkRunLimits(
        analysis::estimateRun(system, options.t_end, core::SimulationOptions{}, true, true),
        core::SimulationOptions{});
  } catch (const analysis::RunTooLarge& e) {
    throw analysis::RunTooLarge("t_end", e.message() + " (the observer run of the suite)");
  }
}

std::vector<std::string> checkSuiteFiles() {
  return {"report.json", "report.md", "observer/"};
}

}  // namespace impactkit::proofs_checks
