#include "impactkit/proofs_checks/certification_report.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/json_values.hpp"
#include "impactkit/version.hpp"

namespace impactkit::proofs_checks {
namespace {

using analysis::matrixJson;
using analysis::vectorJson;

std::string fmtVec(const Eigen::VectorXd& v) {
  std::string s = "(";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += fmt::format("{}{:.10g}", i ? ", " : "", v(i));
  return s + ")";
}

std::string fmtMat(const Eigen::MatrixXd& A) {
  std::string s = "```\n";
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    for (Eigen::Index j = 0; j < A.cols(); ++j) s += fmt::format("{:>16.10g}", A(i, j));
    s += '\n';
  }
  return s + "```\n";
}

nlohmann::json pairJson(const MonotonicityPair& p) {
  return {{"closed", p.closed.indices()},
          {"gamma1_minus", vectorJson(p.gamma1_minus)},
          {"gamma2_minus", vectorJson(p.gamma2_minus)},
          {"gamma1_plus", vectorJson(p.gamma1_plus)},
          {"gamma2_plus", vectorJson(p.gamma2_plus)},
          {"Lambda1", vectorJson(p.Lambda1)},
          {"Lambda2", vectorJson(p.Lambda2)},
          {"product", p.product},
          {"normalised_product", p.normalised_product},
          {"ratio", p.ratio}};
}

void check(const CertificationReport& r) {
  if (r.problem == nullptr || r.certification == nullptr) {
    throw std::invalid_argument("certification report: problem and certification are required");
  }
}

}  // namespace

std::string verdictString(const Certification& c) {
  return c.exact.monotone ? "monotone" : "not_monotone";
}

std::string certificationReportJson(const CertificationReport& r) {
  check(r);
  const auto& p = *r.problem;
  const auto& c = *r.certification;
  const auto& e = c.exact;
  nlohmann::json j;
  j["software"] = "impactkit";
  j["version"] = kVersion;
  j["system"] = r.system_name;
  j["verdict"] = verdictString(c);
  j["L_S"] = e.L_S;
  j["L_Z"] = e.L_Z;
  j["L_Z_predicted"] = e.L_Z_predicted;
  j["proposition1_holds"] = e.proposition1_holds;
  j["worst_piece"] = e.pieces[static_cast<std::size_t>(e.worst_S)].label;
  j["worst_piece_interior_point"] =
      vectorJson(e.pieces[static_cast<std::size_t>(e.worst_S)].interior_point);
  j["worst_piece_Z"] = e.pieces[static_cast<std::size_t>(e.worst_Z)].label;
  j["pieces_full_dimensional"] = e.pieces.size();
  j["pieces_enumerated"] = e.pieces_enumerated;
  j["sampled_max_ratio_S"] = c.sampled.max_ratio_S;
  j["sampled_max_ratio_Z"] = c.sampled.max_ratio_Z;
  j["sampled_max_monotonicity"] = c.sampled.max_monotonicity;
  j["sampled_monotone"] = c.sampled_monotone;
  j["sampling_missed_violation"] = c.sampling_missed_violation;
  j["sampled_worst_pair"] = pairJson(c.sampled.worst_monotonicity);
  if (e.counterexample) {
    auto ce = pairJson(*e.counterexample);
    j["counterexample"] = ce;
  } else {
    j["counterexample"] = nullptr;
  }
  if (r.margin != nullptr) {
    const auto& m = *r.margin;
    j["margin"] = {{"direction", m.direction},
                   {"found", m.found},
                   {"distance", m.found ? nlohmann::json(m.distance) : nlohmann::json(nullptr)},
                   {"restitution", m.found ? vectorJson(m.restitution) : nlohmann::json(nullptr)},
                   {"L_S_at_restitution",
                    m.found ? nlohmann::json(m.L_S_at_restitution) : nlohmann::json(nullptr)},
                   {"piece", m.piece},
                   {"ipopt_solves", m.ipopt_solves},
                   {"ipopt_infeasible", m.ipopt_infeasible},
                   {"pieces_pruned", m.pieces_pruned},
                   {"ipopt_failures", m.ipopt_failures},
                   {"local", true}};
  } else {
    j["margin"] = nullptr;
  }
  if (r.sweep != nullptr) {
    j["sweep"] = {{"resolution", r.sweep->resolution},
                  {"monotone_points", r.sweep->monotone_points},
                  {"csv", "sweep.csv"},
                  {"png", "sweep.png"},
                  {"svg", "sweep.svg"}};
  } else {
    j["sweep"] = nullptr;
  }
  j["samples"] = c.sampled.samples;
  j["seed"] = c.sampled.seed;
  j["domain"] = toString(p.domain());
  j["law"] = laws::toString(p.law().kind);
  j["restitution"] = vectorJson(p.law().restitution);
  nlohmann::json sets = nlohmann::json::array();
  for (const auto& J : p.closedSets()) sets.push_back(J.indices());
  j["closed_sets"] = sets;
  j["dofs"] = p.dofs();
  j["contacts"] = p.contacts();
  j["G"] = matrixJson(p.G());
  j["normalised_coupling"] = p.normalisedCoupling();
  nlohmann::json checks = nlohmann::json::array();
  for (const auto& k : c.checks) {
    checks.push_back({{"name", k.name}, {"passed", k.passed}, {"detail", k.detail}});
  }
  j["checks"] = checks;
  j["agree"] = c.agree;
  return j.dump(2) + "\n";
}

std::string certificationReportMarkdown(const CertificationReport& r) {
  check(r);
  const auto& p = *r.problem;
  const auto& c = *r.certification;
  const auto& e = c.exact;
  const auto& worst = e.pieces[static_cast<std::size_t>(e.worst_S)];
  std::ostringstream o;
  o << "# Certification of maximal monotonicity: " << r.system_name << "\n\n";
  o << fmt::format("**Verdict: {}** (L_S = {:.12g}; monotone iff L_S <= 1 + {:g}).\n\n",
                   e.monotone ? "maximal monotone" : "NOT monotone", e.L_S,
                   ExactCertificateOptions{}.monotonicity_tolerance);
  if (c.agree) {
    o << "The exact certificate, the sampled checks and Proposition 1 **agree**.\n\n";
  } else {
    o << "> **DISAGREEMENT between the methods.** This is either a bug in impactkit or a "
         "counterexample to the paper; both are worth knowing. See *Agreement* below.\n\n";
  }
  o << "## System\n\n";
  o << fmt::format(
      "f = {} generalized coordinates, m = {} contacts. Delassus matrix "
      "G = W^T M^-1 W (eq. 19):\n\n",
      p.dofs(), p.contacts());
  o << fmtMat(p.G());
  if (p.dofs() <= 12) {
    o << "\nGeneralized force directions W (f x m) and mass matrix M:\n\n"
      << fmtMat(p.W()) << "\n"
      << fmtMat(p.M());
  }
  o << fmt::format("\nLargest normalised coupling max |G_ij| / sqrt(G_ii G_jj) = {:.6g}.\n\n",
                   p.normalisedCoupling());
  o << "## Law and domain\n\n";
  o << fmt::format("- law: generalized {} (eq. {})\n", laws::toString(p.law().kind),
                   p.law().kind == laws::ImpactLawKind::Newton ? "12" : "13-14");
  o << "- restitution eps = " << fmtVec(p.law().restitution) << "\n";
  o << "- domain: " << toString(p.domain())
    << (p.domain() == CertificationDomain::Switched
            ? " (gamma- anywhere in R^m: switched kinematic constraints, eq. 23)\n"
            : " (gamma-_i <= 0 on the closed contacts: geometric constraints)\n");
  o << "- closed sets:";
  for (const auto& J : p.closedSets()) o << ' ' << J.toString();
  o << "\n\n";
  o << "## Methods\n\n| method | figure | value |\n|---|---|---|\n";
  o << fmt::format(
      "| exact certificate | L_S = max over full-dimensional pieces of \\|S_P\\|_(G^-1) "
      "| {:.12g} |\n",
      e.L_S);
  o << fmt::format("| exact certificate | L_Z = max of \\|Z_P\\|_M | {:.12g} |\n", e.L_Z);
  o << fmt::format("| Proposition 1 | predicted L_Z = {} | {:.12g} |\n",
                   p.dofs() > p.contacts() ? "max(1, L_S) (f > m)" : "L_S (f = m)",
                   e.L_Z_predicted);
  o << fmt::format(
      "| sampled ({} pairs, seed {}) | max \\|dS\\| / \\|dgamma-\\| (G^-1) | {:.12g} |\n",
      c.sampled.samples, c.sampled.seed, c.sampled.max_ratio_S);
  o << fmt::format("| sampled | max \\|dZ\\| / \\|du-\\| (M) | {:.12g} |\n", c.sampled.max_ratio_Z);
  o << fmt::format(
      "| sampled | max (dLambda)^T (dgamma_bar) / \\|dgamma-\\|^2 (eq. 23, <= 0) | "
      "{:.12g} |\n\n",
      c.sampled.max_monotonicity);
  o << fmt::format(
      "{} of {} examined pieces are full-dimensional in the domain. The worst piece "
      "is {} with |S_P| = {:.12g}; an interior point is gamma- = {} (inscribed "
      "radius {:.3g}).\n\n",
      e.pieces.size(), e.pieces_enumerated, worst.label, worst.norm_S, fmtVec(worst.interior_point),
      worst.depth);
  o << "S_P on the worst piece:\n\n" << fmtMat(worst.S) << "\n";
  o << "## Agreement\n\n";
  for (const auto& k : c.checks) {
    o << "- " << (k.passed ? "[ok] " : "[FAILED] ") << k.name << ": " << k.detail << "\n";
  }
  if (c.sampling_missed_violation) {
    o << "\n**Warning:** the sampled pairs found no violation although the exact certificate "
         "does (and the impact law confirms its counterexample below): the violating piece or "
         "its expanding directions are thin. Sampling can only prove non-monotonicity; raise "
         "--samples to see the violation sampled too.\n";
  }
  o << "\n## Counterexample\n\n";
  if (e.counterexample) {
    const auto& ce = *e.counterexample;
    const Eigen::VectorXd dL = ce.Lambda1 - ce.Lambda2;
    const Eigen::VectorXd db =
        0.5 * (ce.gamma1_plus + ce.gamma1_minus - ce.gamma2_plus - ce.gamma2_minus);
    o << "Two impacts on the closed set " << ce.closed.toString()
      << " inside the worst piece, recomputed with the impact law itself:\n\n";
    o << "| | impact 1 | impact 2 |\n|---|---|---|\n";
    o << "| gamma- | " << fmtVec(ce.gamma1_minus) << " | " << fmtVec(ce.gamma2_minus) << " |\n";
    o << "| gamma+ | " << fmtVec(ce.gamma1_plus) << " | " << fmtVec(ce.gamma2_plus) << " |\n";
    o << "| Lambda | " << fmtVec(ce.Lambda1) << " | " << fmtVec(ce.Lambda2) << " |\n\n";
    o << "Monotonicity product (eq. 23, must be <= 0):\n\n(Lambda1 - Lambda2)^T (gamma_bar1 - "
         "gamma_bar2) = ";
    for (Eigen::Index i = 0; i < dL.size(); ++i) {
      o << fmt::format("{}({:.6g})({:.6g})", i ? " + " : "", dL(i), db(i));
    }
    o << fmt::format(" = {:.6g} > 0.\n\n", ce.product);
    o << fmt::format(
        "Equivalently |gamma1+ - gamma2+|_(G^-1) / |gamma1- - gamma2-|_(G^-1) = "
        "{:.12g} > 1 (eq. 19 violated). Both laws are positively homogeneous, so "
        "the pair may be scaled by any positive factor.\n\n",
        ce.ratio);
  } else {
    o << "None: the law is monotone, no pair violates eq. 23.\n\n";
  }
  o << "## Robustness margin\n\n";
  if (r.margin == nullptr) {
    o << "Not computed (use --margin).\n\n";
  } else if (!r.margin->found) {
    o << fmt::format(
        "No verified restitution vector in [0, 1]^m {} was found ({} Ipopt solves, "
        "{} locally infeasible, {} unsuccessful). Ipopt is a local method: this is not a proof "
        "that none "
        "exists.\n\n",
        r.margin->direction == "to_non_monotone" ? "that breaks monotonicity"
                                                 : "that restores monotonicity",
        r.margin->ipopt_solves, r.margin->ipopt_infeasible, r.margin->ipopt_failures);
  } else {
    const auto& m = *r.margin;
    o << fmt::format(
        "{} restitution vector found: eps' = {}, at distance |eps' - eps|_2 = "
        "{:.8g}; the exact certificate at eps' gives L_S = {:.12g} (piece {}). "
        "{} Ipopt solves ({} locally infeasible, {} unsuccessful). Ipopt is local: the distance is "
        "an "
        "upper bound on the true margin.\n\n",
        m.direction == "to_non_monotone" ? "Nearest non-monotone" : "Nearest monotone",
        fmtVec(m.restitution), m.distance, m.L_S_at_restitution, m.piece, m.ipopt_solves,
        m.ipopt_infeasible, m.ipopt_failures);
  }
  o << "## Restitution sweep\n\n";
  if (r.sweep == nullptr) {
    o << "Not computed (use --sweep, two contacts only).\n\n";
  } else {
    o << fmt::format(
        "{} x {} grid of (eps1, eps2) in [0, 1]^2 by the exact certificate: {} of {} "
        "points monotone (white). Data: sweep.csv.\n\n![restitution sweep](sweep.png)\n\n",
        r.sweep->resolution, r.sweep->resolution, r.sweep->monotone_points,
        r.sweep->resolution * r.sweep->resolution);
  }
  o << "## How to read this report\n\n"
       "S maps pre- to post-impact constraint velocities (eq. 19), Z generalized velocities "
       "(eq. 20). The impact map is maximal monotone iff S is non-expansive in the G^-1 norm "
       "(Proposition 1), i.e. iff L_S <= 1. L_S is exact: S is piecewise linear, and its "
       "Lipschitz constant is the largest norm among its full-dimensional pieces (method: "
       "docs/certification.md). The sampled figures can only be below the exact ones; they "
       "approach them as the number of pairs grows.\n\n";
  o << fmt::format("impactkit {}, seed {}, {} samples.\n", kVersion, c.sampled.seed,
                   c.sampled.samples);
  return o.str();
}

void writeCertificationReport(const std::filesystem::path& dir, const CertificationReport& r) {
  check(r);
  analysis::writeFileAtomically(dir / "report.json", certificationReportJson(r));
  analysis::writeFileAtomically(dir / "report.md", certificationReportMarkdown(r));
}

std::vector<std::string> certificationFiles() {
  std::vector<std::string> files{"report.json", "report.md", "sweep.csv", "gnuplot.log"};
  for (auto& f : analysis::figureFiles("sweep")) files.push_back(std::move(f));
  return files;
}

}  // namespace impactkit::proofs_checks
