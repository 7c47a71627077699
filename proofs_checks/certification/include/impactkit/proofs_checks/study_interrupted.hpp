#pragma once
/// \file
/// \brief StudyInterrupted: what the certify study (Definition 3, Proposition 1) and the check
/// suite throw when their stop flag (a front end's Ctrl-C) was set, between samples, sweep
/// columns, margin starts or checks, before any report is written.

#include <atomic>

#include "impactkit/laws/errors.hpp"

namespace impactkit::proofs_checks {

/// The stop flag was set: the study ended early and wrote no report (report.json and report.md
/// are written atomically at the end, or not at all). A front end maps it to its interrupt
/// (the CLI's exit 128 + signo, Python's KeyboardInterrupt), never to a numerical failure.
class StudyInterrupted : public laws::NumericalError {
 public:
  using laws::NumericalError::NumericalError;
};

/// Throws StudyInterrupted("<what>: interrupted") when `stop` is set (null: never).
inline void throwIfStopped(const std::atomic<bool>* stop, const char* what) {
  if (stop != nullptr && stop->load(std::memory_order_relaxed))
    throw StudyInterrupted(std::string(what) + ": interrupted");
}

}  // namespace impactkit::proofs_checks
