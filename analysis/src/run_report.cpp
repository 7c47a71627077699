#include "impactkit/analysis/run_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "impactkit/analysis/atomic_file.hpp"
#include "provenance.hpp"
#include "run_report_json.hpp"

namespace impactkit::analysis {

namespace {

std::string key(double t) {
  return fmt::format("{:g}", t);
}

nlohmann::json finiteOrNull(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json();
}

}  // namespace

nlohmann::json summaryValue(const core::LinearLagrangianSystem& system,
                            const core::SimulationResult& result, const ObserverSummary& summary,
                            const core::SimulationOptions& options, const RunReport& report) {
  nlohmann::json j;
  j["command"] = report.command;
  j["system"] = report.system;
  j["t_end"] = result.t_end;
  if (summary.has_error) {
    j["V0"] = summary.V0;
    j["V_end"] = summary.V_end;
    nlohmann::json Vat = nlohmann::json::object();
    for (const auto& [t, V] : summary.V_at) Vat[key(t)] = V;
    j["V_at"] = Vat;
    j["V_i_end"] = vectorJson(summary.Vi_end);
    j["max_V_increase"] = summary.max_V_increase;
    j["max_V_increase_relative"] = summary.V0 > 0.0 ? summary.max_V_increase / summary.V0 : 0.0;
    j["max_V_increase_t"] =
        summary.max_V_increase > 0.0 ? nlohmann::json(summary.max_V_increase_t) : nlohmann::json();
    j["max_modal_sum_error"] = summary.max_modal_sum_error;
    j["sync_time"] = summary.sync_time ? nlohmann::json(*summary.sync_time) : nlohmann::json();
    j["sync_fraction"] = summary.sync_fraction;
  }
  const auto impacts = result.log.countPerContact(core::EventKind::Impact);
  j["impacts_per_contact"] = impacts;
  j["closures_per_contact"] = result.log.countPerContact(core::EventKind::Close);
  nlohmann::json acc = nlohmann::json::array();
  for (const auto& a : result.accumulations) {
    acc.push_back({{"t", a.t_cut},
                   {"t_limit", a.t_limit},
                   {"contact", a.contact},
                   {"impacts", a.impacts},
                   {"gamma_minus", a.gamma_minus},
                   {"discarded_energy", a.discarded_energy}});
  }
  j["accumulations"] = acc;
  auto states = [&](const char* name, const std::map<double, Eigen::VectorXd>& m) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [t, x] : m) o[key(t)] = vectorJson(x);
    j[name] = o;
  };
  if (summary.has_master) {
    j["q_m_end"] = vectorJson(result.final_state.q_m);
    j["u_m_end"] = vectorJson(result.final_state.u_m);
    states("q_m_at", summary.q_m_at);
    states("u_m_at", summary.u_m_at);
  }
  if (summary.has_slave) {
    j["q_s_end"] = vectorJson(result.final_state.q_s);
    j["u_s_end"] = vectorJson(result.final_state.u_s);
    states("q_s_at", summary.q_s_at);
    states("u_s_at", summary.u_s_at);
    nlohmann::json s;
    s["law"] = report.slave_law;
    s["events_from_file"] = report.events_from_file;
    s["impacts"] = result.slave.impacts;
    s["clutch_sticks"] = result.slave.clutch_sticks;
    s["inadmissible_impacts"] = result.slave.inadmissible_impacts;
    s["first_inadmissible_t"] = result.slave.inadmissible_impacts > 0
                                    ? nlohmann::json(result.slave.first_inadmissible_t)
                                    : nlohmann::json();
    s["worst_inadmissible_gamma_plus"] = result.slave.worst_inadmissible_gamma;
    s["latency_compensation"] = report.latency_compensation;
    nlohmann::json gate = {{"kind", core::toString(report.gating.kind)}};
    if (report.gating.kind != core::GatingKind::None) {
      gate["ratio"] = report.gating.ratio;
      gate["floor"] = report.gating.floor;
      gate["memory"] = report.gating.memory;
      gate["accepted"] = result.slave.gate_accepted;
      gate["rejected"] = result.slave.gate_rejected;
      gate["reopen_after"] = report.gating.reopen_after;
      gate["reopened"] = result.slave.gate_reopened;
      gate["move"] = report.gating.move;
      gate["fill"] = report.gating.fill;
      gate["sync_v"] = report.gating.sync_v;
      gate["moved"] = result.slave.gate_moved;
      gate["filled"] = result.slave.gate_filled;
      gate["move_dropped"] = result.slave.gate_move_dropped;
    }
    s["gating"] = gate;
    j["slave"] = s;
  }
  nlohmann::json first = nlohmann::json::array();
  for (const auto& e : result.log.events()) {
    if (first.size() >= 50) break;
    if (e.kind == core::EventKind::Impact) first.push_back({{"t", e.t}, {"contact", e.contact}});
  }
  j["first_impacts"] = first;
  j["cvode"] = {{"steps", result.cvode.steps},
                {"rhs_evaluations", result.cvode.rhs_evaluations},
                {"root_evaluations", result.cvode.root_evaluations},
                {"jacobian_evaluations", result.cvode.jacobian_evaluations},
                {"reinitialisations", result.cvode.reinitialisations}};
  j["max_position_projection"] = result.max_position_projection;
  j["max_velocity_projection"] = result.max_velocity_projection;
  j["events"] = result.log.size();
  j["options"] = {{"integrator", core::toString(options.integrator.kind)},
                  {"method", core::toString(options.integrator.method)},
                  {"rtol", options.integrator.rtol},
                  {"atol", options.integrator.atol},
                  {"max_step", options.integrator.max_step},
                  {"dt_output", options.dt_output},
                  {"gap_tolerance", options.gap_tolerance},
                  {"zeno_velocity_tolerance", options.zeno_velocity_tolerance},
                  {"max_events_per_second", options.max_events_per_second}};
  if (options.integrator.kind == core::IntegratorKind::TimeStep) {
    const auto& ts = options.integrator.time_stepping;
    j["options"]["time_stepping"] = {
        {"scheme", core::toString(ts.scheme)}, {"step", ts.step}, {"theta", ts.theta}};
  }
  j["wall_time_s"] = report.wall_time_s;
  j["simulated_seconds_per_wall_second"] =
      report.wall_time_s > 0.0 ? finiteOrNull(result.t_end / report.wall_time_s) : nlohmann::json();
  (void)system;
  return j;
}

std::string summaryJson(const core::LinearLagrangianSystem& system,
                        const core::SimulationResult& result, const ObserverSummary& summary,
                        const core::SimulationOptions& options, const RunReport& report) {
  return summaryValue(system, result, summary, options, report).dump(2) + "\n";
}

std::string gateCsv(const core::SlaveReport& slave) {
  std::ostringstream os;
  os.precision(17);
  os << "t,contact,gap,window,decision\n";
  for (const auto& d : slave.gate) {
    os << d.t << ',' << d.contact << ',' << d.gap << ',';
    if (std::isinf(d.window)) {
      os << "inf";
    } else {
      os << d.window;
    }
    if (d.action != core::GateAction::None) {
      os << ',' << core::toString(d.action) << '\n';
    } else {
      os << ',' << (d.accepted ? "accepted" : "rejected") << '\n';
    }
  }
  return os.str();
}

void writeRunReport(const std::filesystem::path& dir, const core::LinearLagrangianSystem& system,
                    const core::SimulationResult& result, const ObserverSummary& summary,
                    const core::SimulationOptions& options, const RunReport& report) {
  writeFileAtomically(dir / "events.csv", result.log.toCsv());
  writeFileAtomically(dir / "summary.json", summaryJson(system, result, summary, options, report));
}

}  // namespace impactkit::analysis
