#pragma once
/// \file
/// \brief runInterruptibly: a long library call run from Python with the GIL released, Ctrl-C
/// honoured and a progress callback called (docs/python.md, "Interrupts and progress").
///
/// `fn(const std::atomic<bool>& stop, ProgressReport report)` runs in a worker std::thread
/// without the GIL; it must not touch Python objects. The calling thread (Python's main thread)
/// wakes every kPollInterval, re-takes the GIL, calls PyErr_CheckSignals() (Python's SIGINT
/// handler raises KeyboardInterrupt there) and then `progress(done, total)` with the latest
/// values the worker gave `report`. On KeyboardInterrupt, or any exception from the callback, it
/// sets `stop`, joins the worker and re-raises that exception; the library code polls `stop`
/// (analysis::RunRequest::stop, MonteCarloOptions' flag, ...) and leaves whole files (a run
/// directory's summary.json says "interrupted"). Else an exception the worker threw is
/// re-thrown in the caller (and translated by errors.cpp); otherwise fn's result is returned.
/// The callback is called once more with the final values when the worker ends normally.
///
/// For the studies (python/src/studies.cpp): wrap the library call in a lambda that hands
/// `stop` to the study's options and calls `report(done, total)` from its progress sink; keep
/// every Python object (arguments, results) out of the lambda: convert before, build after.

#include <pybind11/pybind11.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <type_traits>
#include <utility>

namespace impactkit::python {

/// How often the calling thread checks for signals and calls the progress callback.
inline constexpr std::chrono::milliseconds kPollInterval{50};

/// The worker's side of progress: the latest (done, total), thread-safe, cheap to call often
/// (the main thread reads it at most every kPollInterval). Copies share one state.
class ProgressReport {
 public:
  ProgressReport();
  /// Records progress: `done` out of `total` (units of the call: simulated seconds, trials, ...).
  void operator()(double done, double total) const;
  /// The last values recorded and whether any was.
  [[nodiscard]] std::optional<std::pair<double, double>> latest() const;
  /// A study's progress sink (on_progress: done, total as counts) recording here.
  [[nodiscard]] std::function<void(std::size_t, std::size_t)> sink() const {
    return [report = *this](std::size_t done, std::size_t total) {
      report(static_cast<double>(done), static_cast<double>(total));
    };
  }

 private:
  struct State;
  std::shared_ptr<State> state_;
};

using InterruptibleBody = std::function<void(const std::atomic<bool>& stop, ProgressReport report)>;

/// The non-template core of runInterruptibly (interruptible.cpp). Call with the GIL held.
void runInterruptiblyImpl(const InterruptibleBody& body, const pybind11::object& progress);

/// Runs fn(stop, report) as described in the file comment and returns its result. `progress`:
/// None, or a callable taking (done, total). Call with the GIL held (from a binding).
template <class Fn>
auto runInterruptibly(Fn&& fn, const pybind11::object& progress)
    -> std::invoke_result_t<Fn&, const std::atomic<bool>&, ProgressReport> {
  using Result = std::invoke_result_t<Fn&, const std::atomic<bool>&, ProgressReport>;
  if constexpr (std::is_void_v<Result>) {
    runInterruptiblyImpl(
        [&](const std::atomic<bool>& stop, ProgressReport report) { fn(stop, std::move(report)); },
        progress);
  } else {
    std::optional<Result> result;
    runInterruptiblyImpl(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          result.emplace(fn(stop, std::move(report)));
        },
        progress);
    return std::move(*result);
  }
}

}  // namespace impactkit::python
