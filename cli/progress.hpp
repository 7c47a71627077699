#pragma once
// Progress of a long command on stderr, in one place for every command: the libraries report
// (done, total) through a callback and know nothing of terminals. On a terminal a bar redrawn
// at most every 200 ms, with the rate and an ETA; otherwise (a log file, a pipe) one line every
// 10 s; nothing with --quiet. Not part of any library's public API.

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <string>

namespace impactkit::cli {

class Progress {
 public:
  /// `label` starts the periodic lines ("montecarlo"), `unit` names what is counted ("trials").
  Progress(std::string label, std::string unit, bool quiet);
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ~Progress();

  /// The sink to hand to a library: (done, total). Calls must not overlap (the libraries
  /// serialise them); empty when quiet, so a library skips the reporting altogether.
  [[nodiscard]] std::function<void(std::size_t done, std::size_t total)> sink();

  void update(std::size_t done, std::size_t total);
  /// Ends the bar's line (a terminal); called by the destructor too.
  void finish();

 private:
  std::string label_, unit_;
  bool quiet_, tty_, drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace impactkit::cli
