#pragma once
/// \file
/// \brief The certification report: DIR/report.json for programs and DIR/report.md for a
/// person (system, G and its coupling, law and domain, each method's figure, the verdict, the
/// counterexample written out, the margin, the sweep picture, version and seed).

#include <filesystem>
#include <string>
#include <vector>

#include "impactkit/proofs_checks/certification.hpp"
#include "impactkit/proofs_checks/restitution_sweep.hpp"
#include "impactkit/proofs_checks/robustness_margin.hpp"

namespace impactkit::proofs_checks {

/// What a report shows; margin and sweep are optional (nullptr: not computed).
struct CertificationReport {
  std::string system_name;
  const CertificationProblem* problem = nullptr;
  const Certification* certification = nullptr;
  const RobustnessMargin* margin = nullptr;
  const RestitutionSweep* sweep = nullptr;
};

/// "monotone" | "not_monotone".
[[nodiscard]] std::string verdictString(const Certification& certification);

[[nodiscard]] std::string certificationReportJson(const CertificationReport& report);
[[nodiscard]] std::string certificationReportMarkdown(const CertificationReport& report);

/// Writes DIR/report.json and DIR/report.md, each atomically (analysis::writeFileAtomically).
/// Throws std::invalid_argument if the report lacks its problem or certification.
/// Every file `certify` may write in its directory (report.*, sweep.*, gnuplot.log), for
/// analysis::prepareOutputDirectory.
[[nodiscard]] std::vector<std::string> certificationFiles();

void writeCertificationReport(const std::filesystem::path& dir, const CertificationReport& report);

}  // namespace impactkit::proofs_checks
