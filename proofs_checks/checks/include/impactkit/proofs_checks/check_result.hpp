#pragma once
/// \file
/// \brief CheckResult: what one numerical check of a claim of the paper returns (the unit
/// `impactkit check` assembles into its report).

#include <map>
#include <string>

namespace impactkit::proofs_checks {

enum class CheckStatus { Pass, Fail, NotApplicable };

[[nodiscard]] inline const char* toString(CheckStatus s) {
  return s == CheckStatus::Pass ? "pass" : (s == CheckStatus::Fail ? "fail" : "not_applicable");
}

/// One check: its name, the claim in words (with the paper's reference), the status, the
/// figures a reviewer asks for (name -> value), and a one-paragraph message.
struct CheckResult {
  std::string name;
  std::string claim;
  CheckStatus status = CheckStatus::NotApplicable;
  std::map<std::string, double> figures;
  std::string message;
};

}  // namespace impactkit::proofs_checks
