/// \file
/// \brief The worker thread, signal polling and progress calls of runInterruptibly.

#include "interruptible.hpp"

#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

namespace impactkit::python {

namespace py = pybind11;

struct ProgressReport::State {
  mutable std::mutex mutex;
  std::optional<std::pair<double, double>> latest;
};

ProgressReport::ProgressReport() : state_(std::make_shared<State>()) {}

void ProgressReport::operator()(double done, double total) const {
  const std::lock_guard<std::mutex> lock(state_->mutex);
  state_->latest = std::make_pair(done, total);
}

std::optional<std::pair<double, double>> ProgressReport::latest() const {
  const std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->latest;
}

void runInterruptiblyImpl(const InterruptibleBody& body, const py::object& progress) {
  std::atomic<bool> stop{false};
  ProgressReport report;
  std::mutex mutex;
  std::condition_variable finished_cv;
  bool finished = false;
  std::exception_ptr worker_error;
  std::exception_ptr caller_error;  // KeyboardInterrupt, or the callback's exception

  auto callProgress = [&] {
    if (progress.is_none()) return;
    if (const auto values = report.latest()) progress(values->first, values->second);
  };

  std::thread worker([&] {
    try {
      body(stop, report);
    } catch (...) {
      worker_error = std::current_exception();
    }
    {
      const std::lock_guard<std::mutex> lock(mutex);
      finished = true;
    }
    finished_cv.notify_all();
  });
  for (;;) {
    bool done = false;
    {
      const py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(mutex);
      done = finished_cv.wait_for(lock, kPollInterval, [&] { return finished; });
    }
    if (done) break;
    if (caller_error) continue;  // stopping: wait for the worker to leave its files whole
    try {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      callProgress();
    } catch (...) {
      caller_error = std::current_exception();
      stop.store(true);
    }
  }
  worker.join();
  if (caller_error) std::rethrow_exception(caller_error);
  if (worker_error) std::rethrow_exception(worker_error);
  callProgress();
  // A signal that arrived in the last interval: raised now rather than after the next call.
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
}

}  // namespace impactkit::python
