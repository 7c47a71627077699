#include "impactkit/analysis/system_parameter.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <vector>

#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

namespace {

constexpr const char* kField = "continuation.parameter";

[[noreturn]] void fail(const std::string& message) {
  throw laws::InputError(kField, message);
}

bool periodic(const core::Harmonic& h) {
  return h.omega != 0.0 && h.amplitude.size() > 0 && h.amplitude.cwiseAbs().maxCoeff() > 0.0;
}

// The nonzero frequencies |omega_k| of the time-dependent terms of f and r.
std::vector<double> frequencies(const core::SystemDescription& s) {
  std::vector<double> w;
  for (const auto* sig : {&s.forcing, &s.gap_offset})
    for (const auto& h : sig->terms())
      if (periodic(h)) w.push_back(std::abs(h.omega));
  return w;
}

double largestAmplitude(const core::HarmonicSignal& s) {
  double a = 0.0;
  for (const auto& h : s.terms())
    if (periodic(h)) a = std::max(a, h.amplitude.cwiseAbs().maxCoeff());
  return a;
}

// Every time-dependent term rewritten by `change` (constant terms kept).
template <class Change>
core::HarmonicSignal rewrite(const core::HarmonicSignal& s, Change change) {
  std::vector<core::Harmonic> terms = s.terms();
  for (auto& h : terms)
    if (periodic(h)) change(h);
  return core::HarmonicSignal(s.dimension(), std::move(terms));
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::string SystemParameter::name() const {
  switch (kind) {
    case ParameterKind::Omega:
      return "omega";
    case ParameterKind::Amplitude:
      return "amplitude";
    case ParameterKind::Restitution:
      return index < 0 ? "restitution" : fmt::format("restitution[{}]", index);
    case ParameterKind::Gap:
      return fmt::format("gap[{}]", index);
    case ParameterKind::Damping:
      return "damping";
  }
  return "?";
}

std::string SystemParameter::unit() const {
  switch (kind) {
    case ParameterKind::Omega:
      return "rad/s";
    case ParameterKind::Amplitude:
      return "N";
    case ParameterKind::Restitution:
      return "";
    case ParameterKind::Gap:
      return "m";
    case ParameterKind::Damping:
      return "Ns/m";
  }
  return "";
}

std::string systemParameterNames() {
  return "omega, amplitude, restitution, restitution[i], gap[i], damping (i a 0-based contact "
         "index)";
}

SystemParameter parseSystemParameter(const std::string& text) {
  const std::string t = trim(text);
  const auto open = t.find('[');
  const std::string head = trim(t.substr(0, open));
  SystemParameter p;
  if (head == "omega")
    p.kind = ParameterKind::Omega;
  else if (head == "amplitude")
    p.kind = ParameterKind::Amplitude;
  else if (head == "restitution")
    p.kind = ParameterKind::Restitution;
  else if (head == "gap")
    p.kind = ParameterKind::Gap;
  else if (head == "damping")
    p.kind = ParameterKind::Damping;
  else
    fail(
        fmt::format("unknown parameter '{}'; the parameters are {}", text, systemParameterNames()));
  const bool indexed = p.kind == ParameterKind::Restitution || p.kind == ParameterKind::Gap;
  if (open == std::string::npos) {
    if (p.kind == ParameterKind::Gap)
      fail(fmt::format("'{}': gap needs a contact index, gap[i] (0-based)", text));
    return p;
  }
  if (!indexed) fail(fmt::format("'{}': {} takes no index", text, head));
  if (t.back() != ']') fail(fmt::format("'{}': expected {}[i] with a closing bracket", text, head));
  const std::string inner = trim(t.substr(open + 1, t.size() - open - 2));
  if (inner.empty() || inner.size() > 6 ||
      !std::all_of(inner.begin(), inner.end(), [](unsigned char c) { return std::isdigit(c); }))
    fail(fmt::format("'{}': the index must be a non-negative integer (0-based contact)", text));
  p.index = std::stoi(inner);
  return p;
}

void checkSystemParameter(const SystemParameter& p, const core::SystemDescription& s) {
  const int m = s.contacts();
  if ((p.kind == ParameterKind::Gap || p.kind == ParameterKind::Restitution) && p.index >= m)
    fail(fmt::format("{}: contact index {} out of range (the system has {} contact{}, 0..{})",
                     p.name(), p.index, m, m == 1 ? "" : "s", m - 1));
  if (p.kind == ParameterKind::Gap && p.index < 0) fail("gap needs a contact index, gap[i]");
  switch (p.kind) {
    case ParameterKind::Omega: {
      const auto w = frequencies(s);
      if (w.empty())
        fail(
            "omega: the system has no time-dependent forcing or gap offset (every frequency is 0)");
      for (double wk : w)
        if (wk != w.front())
          fail(fmt::format(
              "omega: the forcing and gap offset have several different frequencies ({} and {} "
              "rad/s): which to vary is ambiguous; give a system with one forcing frequency",
              w.front(), wk));
      break;
    }
    case ParameterKind::Amplitude:
      if (largestAmplitude(s.forcing) == 0.0 && largestAmplitude(s.gap_offset) == 0.0)
        fail("amplitude: the system has no time-dependent forcing or gap offset to scale");
      break;
    case ParameterKind::Restitution:
      if (m == 0) fail("restitution: the system has no contacts");
      if (p.index < 0) {
        const auto& e = s.impact_law.restitution;
        if (e.size() > 0 && (e.array() != e(0)).any())
          fail(fmt::format(
              "restitution: the contacts' coefficients differ (from {} to {}); name one contact, "
              "restitution[i]",
              e.minCoeff(), e.maxCoeff()));
      }
      break;
    case ParameterKind::Gap:
      break;
    case ParameterKind::Damping:
      if (s.C.size() == 0 || s.C.cwiseAbs().maxCoeff() == 0.0)
        fail("damping: the system has C = 0, no damping scale to vary");
      break;
  }
}

double systemParameterValue(const SystemParameter& p, const core::SystemDescription& s) {
  checkSystemParameter(p, s);
  switch (p.kind) {
    case ParameterKind::Omega:
      return frequencies(s).front();
    case ParameterKind::Amplitude: {
      const double a = largestAmplitude(s.forcing);
      return a > 0.0 ? a : largestAmplitude(s.gap_offset);
    }
    case ParameterKind::Restitution:
      return s.impact_law.restitution(std::max(p.index, 0));
    case ParameterKind::Gap:
      return s.g_r(p.index);
    case ParameterKind::Damping:
      return s.C.cwiseAbs().maxCoeff();
  }
  return 0.0;
}

void checkSystemParameterValue(const SystemParameter& p, double v) {
  if (!std::isfinite(v)) fail(fmt::format("{}: the value {} is not finite", p.name(), v));
  switch (p.kind) {
    case ParameterKind::Omega:
    case ParameterKind::Amplitude:
    case ParameterKind::Damping:
      if (!(v > 0.0)) fail(fmt::format("{}: the value {} is outside its range (> 0)", p.name(), v));
      break;
    case ParameterKind::Restitution:
      if (v < 0.0 || v > 1.0)
        fail(fmt::format("{}: the value {} is outside its range [0, 1]", p.name(), v));
      break;
    case ParameterKind::Gap:
      break;
  }
}

core::SystemDescription withSystemParameter(const SystemParameter& p,
                                            const core::SystemDescription& s, double v) {
  checkSystemParameter(p, s);
  checkSystemParameterValue(p, v);
  core::SystemDescription out = s;
  switch (p.kind) {
    case ParameterKind::Omega: {
      auto set = [v](core::Harmonic& h) { h.omega = h.omega < 0.0 ? -v : v; };
      out.forcing = rewrite(s.forcing, set);
      out.gap_offset = rewrite(s.gap_offset, set);
      break;
    }
    case ParameterKind::Amplitude: {
      const double factor = v / systemParameterValue(p, s);
      auto scale = [factor](core::Harmonic& h) { h.amplitude *= factor; };
      out.forcing = rewrite(s.forcing, scale);
      out.gap_offset = rewrite(s.gap_offset, scale);
      break;
    }
    case ParameterKind::Restitution:
      if (p.index < 0)
        out.impact_law.restitution.setConstant(v);
      else
        out.impact_law.restitution(p.index) = v;
      break;
    case ParameterKind::Gap:
      out.g_r(p.index) = v;
      break;
    case ParameterKind::Damping:
      out.C *= v / systemParameterValue(p, s);
      break;
  }
  return out;
}

core::LinearLagrangianSystem systemAtParameter(const SystemParameter& p,
                                               const core::SystemDescription& s, double v,
                                               bool drop_initial_states) {
  core::SystemDescription d = withSystemParameter(p, s, v);
  if (drop_initial_states) {
    d.master.reset();
    d.slave.reset();
  }
  return core::LinearLagrangianSystem(std::move(d));
}

}  // namespace impactkit::analysis
