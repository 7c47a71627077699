#pragma once
/// \file
/// \brief The keyword options every simulating call shares (simulate, observe, the studies that
/// run observers: montecarlo, ...): the CLI's RunOptions in snake_case, read by runKeywords
/// (runs.cpp).

#include <string>

#include <pybind11/pybind11.h>

#include "arrays.hpp"
#include "impactkit/analysis/run_setup.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"

namespace impactkit::python {

/// The options simulate and observe share (the CLI's RunOptions), read from `o`.
struct RunKeywords {
  double t_end = 0.0;
  core::SimulationOptions sim;
  analysis::IntegratorNames names;
  std::string out;
  bool figure = true;
  bool force = false;
  py::object progress = py::none();
};

/// Reads t_end (required), out, the integrator's options, force, no_figure and progress from `o`.
[[nodiscard]] RunKeywords runKeywords(KeywordOptions& o);

/// An on/off switch of the CLI (--gating-move): "on" | "off" | True | False; false if absent.
/// A bad string is an InputError at the library's `field` (mapped to the keyword).
[[nodiscard]] bool switchKeyword(KeywordOptions& o, const std::string& name,
                                 const std::string& field);
/// The window gate's parameters (gating_window, gating_floor, gating_memory, gating_reopen,
/// gating_move, gating_fill, gating_sync_v: the CLI's --gating-* flags) into `gate`, whose
/// values are the defaults; its kind is the caller's.
void gateKeywords(KeywordOptions& o, core::GatingOptions& gate);

/// An event log (observe's and measure's events): a path (CSV t,contact,kind[,gamma_minus,
/// gamma_plus]), a numpy structured array with fields t, contact, kind (str) [, gamma_minus,
/// gamma_plus], or a result with such an `events` attribute (measure's, simulate's).
/// InputError "events" otherwise or for a bad log.
[[nodiscard]] core::EventLog eventsArg(py::handle events, int contacts);
/// An event log as that structured array (t, contact, kind, gamma_minus, gamma_plus).
[[nodiscard]] py::array eventsArray(const core::EventLog& log);

}  // namespace impactkit::python
