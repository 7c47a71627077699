#define BOOST_TEST_MODULE analysis.system_parameter
#include <boost/test/unit_test.hpp>

#include <string>

#include "impactkit/analysis/system_parameter.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;
using analysis::ParameterKind;
using analysis::parseSystemParameter;

namespace {

template <class F>
std::string fieldOf(F f) {
  try {
    f();
  } catch (const laws::InputError& e) {
    BOOST_TEST_MESSAGE(e.what());
    return e.field();
  }
  return "(no error)";
}

}  // namespace

BOOST_AUTO_TEST_CASE(names_parse_and_print_back) {
  for (const std::string name : {"omega", "amplitude", "restitution", "restitution[0]",
                                 "restitution[3]", "gap[1]", "damping"}) {
    BOOST_TEST_CONTEXT(name) {
      BOOST_TEST(parseSystemParameter(name).name() == name);
    }
  }
  const auto p = parseSystemParameter(" restitution [ 12 ] ");
  BOOST_TEST((p.kind == ParameterKind::Restitution));
  BOOST_TEST(p.index == 12);
  BOOST_TEST(parseSystemParameter("gap[0]").index == 0);
  BOOST_TEST(parseSystemParameter("omega").index == -1);
  for (const std::string bad : {"", "frequency", "gap", "gap[]", "gap[-1]", "gap[x]", "gap[1",
                                "omega[0]", "damping[2]", "restitution[1.5]"}) {
    BOOST_TEST_CONTEXT("'" << bad << "'") {
      BOOST_TEST(fieldOf([&] { (void)parseSystemParameter(bad); }) == "continuation.parameter");
    }
  }
}

BOOST_AUTO_TEST_CASE(get_and_set_on_the_impact_oscillator) {
  core::ImpactOscillatorParameters par;
  const core::SystemDescription d = core::impactOscillatorExample(par);
  auto value = [&](const std::string& n) {
    return analysis::systemParameterValue(parseSystemParameter(n), d);
  };
  BOOST_TEST(value("omega") == par.omega);
  BOOST_TEST(value("amplitude") == par.F);
  BOOST_TEST(value("restitution") == par.restitution);
  BOOST_TEST(value("restitution[0]") == par.restitution);
  BOOST_TEST(value("gap[0]") == par.g_r);
  BOOST_TEST(value("damping") == par.c);
  // Setting a parameter gives the example built with that parameter (an independent build).
  struct Case {
    std::string name;
    double value;
    core::ImpactOscillatorParameters expected;
  };
  std::vector<Case> cases;
  {
    auto e = par;
    e.omega = 2.7;
    cases.push_back({"omega", 2.7, e});
    e = par;
    e.F = 1.3;
    cases.push_back({"amplitude", 1.3, e});
    e = par;
    e.restitution = 0.4;
    cases.push_back({"restitution[0]", 0.4, e});
    cases.push_back({"restitution", 0.4, e});
    e = par;
    e.g_r = -0.2;
    cases.push_back({"gap[0]", -0.2, e});
    e = par;
    e.c = 0.05;
    cases.push_back({"damping", 0.05, e});
  }
  for (const auto& c : cases) {
    BOOST_TEST_CONTEXT(c.name) {
      const auto p = parseSystemParameter(c.name);
      const core::SystemDescription s = analysis::withSystemParameter(p, d, c.value);
      const core::SystemDescription ref = core::impactOscillatorExample(c.expected);
      BOOST_TEST(analysis::systemParameterValue(p, s) == c.value);
      BOOST_TEST(s.C.isApprox(ref.C, 1e-15));
      BOOST_TEST(s.g_r.isApprox(ref.g_r, 1e-15));
      BOOST_TEST(s.impact_law.restitution.isApprox(ref.impact_law.restitution, 1e-15));
      BOOST_REQUIRE(s.forcing.terms().size() == 1u);
      BOOST_TEST(s.forcing.terms()[0].omega == ref.forcing.terms()[0].omega);
      BOOST_TEST(s.forcing.terms()[0].amplitude.isApprox(ref.forcing.terms()[0].amplitude, 1e-15));
      // The original is untouched (a value type).
      BOOST_TEST(analysis::systemParameterValue(p, d) != c.value);
      // The system builds (validates).
      const core::LinearLagrangianSystem sys = analysis::systemAtParameter(p, d, c.value);
      BOOST_TEST(!sys.description().master.has_value());
    }
  }
}

BOOST_AUTO_TEST_CASE(the_beam_moves_forcing_and_gap_offset_together) {
  core::BeamParameters par;
  const core::SystemDescription d = core::beamExample(par);
  const auto omega = parseSystemParameter("omega");
  BOOST_TEST(analysis::systemParameterValue(omega, d) == par.omega);
  const auto s = analysis::withSystemParameter(omega, d, 8.0);
  BOOST_TEST(s.forcing.terms()[0].omega == 8.0);
  BOOST_TEST(s.gap_offset.terms()[0].omega == 8.0);
  BOOST_TEST(s.forcing.terms()[0].amplitude == d.forcing.terms()[0].amplitude);  // kept
  const auto amp = parseSystemParameter("amplitude");
  const double a0 = analysis::systemParameterValue(amp, d);
  const auto s2 = analysis::withSystemParameter(amp, d, 2.0 * a0);
  BOOST_TEST(s2.forcing.terms()[0].amplitude.isApprox(2.0 * d.forcing.terms()[0].amplitude, 1e-15));
  BOOST_TEST(
      s2.gap_offset.terms()[0].amplitude.isApprox(2.0 * d.gap_offset.terms()[0].amplitude, 1e-15));
  // The double mass: two contacts, both e = 0.8; damping is max |C_ij| = c1 + c2.
  const core::DoubleMassParameters dm;
  const core::SystemDescription two = core::doubleMassExample(dm);
  BOOST_TEST(analysis::systemParameterValue(parseSystemParameter("damping"), two) == dm.c1 + dm.c2);
  BOOST_TEST(analysis::systemParameterValue(parseSystemParameter("gap[1]"), two) == dm.g_r2);
  const auto e1 = analysis::withSystemParameter(parseSystemParameter("restitution[1]"), two, 0.3);
  BOOST_TEST(e1.impact_law.restitution(0) == dm.restitution);
  BOOST_TEST(e1.impact_law.restitution(1) == 0.3);
  BOOST_TEST(fieldOf([&] {
               (void)analysis::systemParameterValue(parseSystemParameter("restitution"), e1);
             }) == "continuation.parameter");
}

BOOST_AUTO_TEST_CASE(refusals) {
  const core::SystemDescription d = core::impactOscillatorExample();
  auto setField = [&](const std::string& n, double v) {
    return fieldOf([&] { (void)analysis::withSystemParameter(parseSystemParameter(n), d, v); });
  };
  BOOST_TEST(setField("restitution", 1.2) == "continuation.parameter");
  BOOST_TEST(setField("restitution[0]", -0.1) == "continuation.parameter");
  BOOST_TEST(setField("restitution[1]", 0.5) == "continuation.parameter");  // one contact
  BOOST_TEST(setField("gap[1]", 0.1) == "continuation.parameter");
  BOOST_TEST(setField("omega", 0.0) == "continuation.parameter");
  BOOST_TEST(setField("omega", -1.0) == "continuation.parameter");
  BOOST_TEST(setField("amplitude", 0.0) == "continuation.parameter");
  BOOST_TEST(setField("damping", -0.1) == "continuation.parameter");
  BOOST_TEST(setField("gap[0]", std::nan("")) == "continuation.parameter");
  BOOST_TEST(setField("restitution", 1.0) == "(no error)");
  BOOST_TEST(setField("restitution", 0.0) == "(no error)");
  // Two frequencies: omega is ambiguous; amplitude still scales both.
  core::SystemDescription two = d;
  two.forcing =
      core::HarmonicSignal(1, {core::Harmonic{Eigen::VectorXd::Constant(1, 1.0), 2.0, 0.0},
                               core::Harmonic{Eigen::VectorXd::Constant(1, 0.5), 4.0, 0.0},
                               core::Harmonic{Eigen::VectorXd::Constant(1, 0.2), 0.0, 0.0}});
  BOOST_TEST(fieldOf([&] {
               (void)analysis::systemParameterValue(parseSystemParameter("omega"), two);
             }) == "continuation.parameter");
  const auto s = analysis::withSystemParameter(parseSystemParameter("amplitude"), two, 3.0);
  BOOST_TEST(s.forcing.terms()[0].amplitude(0) == 3.0);
  BOOST_TEST(s.forcing.terms()[1].amplitude(0) == 1.5);
  BOOST_TEST(s.forcing.terms()[2].amplitude(0) == 0.2);  // the constant term is kept
  // One frequency with a constant term: omega moves the periodic term only.
  core::SystemDescription one = d;
  one.forcing =
      core::HarmonicSignal(1, {core::Harmonic{Eigen::VectorXd::Constant(1, 1.0), 2.0, 0.0},
                               core::Harmonic{Eigen::VectorXd::Constant(1, 0.2), 0.0, 0.0}});
  const auto s1 = analysis::withSystemParameter(parseSystemParameter("omega"), one, 3.0);
  BOOST_TEST(s1.forcing.terms()[0].omega == 3.0);
  BOOST_TEST(s1.forcing.terms()[1].omega == 0.0);
  // No forcing at all.
  core::ImpactOscillatorParameters unforced;
  unforced.F = 0.0;
  const auto u = core::impactOscillatorExample(unforced);
  BOOST_TEST(fieldOf([&] {
               (void)analysis::systemParameterValue(parseSystemParameter("omega"), u);
             }) == "continuation.parameter");
  BOOST_TEST(fieldOf([&] {
               (void)analysis::systemParameterValue(parseSystemParameter("amplitude"), u);
             }) == "continuation.parameter");
}
