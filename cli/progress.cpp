#include "progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <iostream>

namespace impactkit::cli {

Progress::Progress(std::string label, std::string unit, bool quiet)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      quiet_(quiet),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

Progress::~Progress() {
  finish();
}

std::function<void(std::size_t, std::size_t)> Progress::sink() {
  if (quiet_) return {};
  return [this](std::size_t done, std::size_t total) { update(done, total); };
}

void Progress::update(std::size_t done, std::size_t total) {
  if (quiet_ || total == 0) return;
  const auto now = std::chrono::steady_clock::now();
  const bool last = done >= total;
  if (tty_ ? (!last && drawn_ && now - last_ < std::chrono::milliseconds(200))
           : now - last_ < std::chrono::seconds(10)) {
    return;
  }
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const auto n = static_cast<double>(done);
  const double rate = elapsed > 0 ? n / elapsed : 0.0;
  const double eta = rate > 0 ? (static_cast<double>(total) - n) / rate : 0.0;
  if (tty_) {
    const int width = 30;
    const int filled = static_cast<int>(width * n / static_cast<double>(total));
    std::cerr << fmt::format("\r[{}{}] {}/{} {}, {:.1f}/s, ETA {:.0f} s ",
                             std::string(static_cast<std::size_t>(filled), '#'),
                             std::string(static_cast<std::size_t>(width - filled), '.'), done,
                             total, unit_, rate, eta)
              << std::flush;
    drawn_ = true;
  } else {
    std::cerr << fmt::format("{}: {}/{} {}, {:.1f}/s, ETA {:.0f} s\n", label_, done, total, unit_,
                             rate, eta);
  }
}

void Progress::finish() {
  if (tty_ && drawn_) std::cerr << "\n";
  drawn_ = false;
}

}  // namespace impactkit::cli
