#define BOOST_TEST_MODULE core.system_file
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/io/system_file.hpp"

using namespace impactkit::core;

namespace {

const std::string kDoubleMassYaml = R"(name: double-mass
M: [[2, 0], [0, 2]]
C: [[0.04, -0.02], [-0.02, 0.02]]
K: [[2, -1], [-1, 1]]
W: [[1, 0], [0, 1]]
g_r: [-1.6, -1.5]
forcing: {type: harmonic, amplitude: [0, 5], omega: 3, phase: 0}
impact_law: {type: poisson, restitution: [0.8, 0.8]}
master: {q0: [1.6, 1.8], u0: [1, 1]}
slave: {q0: [1.6, 1.6], u0: [2, 1.3]}
)";

// Expects parseSystemFile(text) to throw with a message containing every fragment.
void expectError(const std::string& text, std::initializer_list<std::string> fragments) {
  try {
    (void)parseSystemFile(text, "sys.yaml");
    BOOST_ERROR("expected SystemFileError for:\n" + text);
  } catch (const SystemFileError& e) {
    const std::string msg = e.what();
    BOOST_TEST(msg.find('\n') == std::string::npos, "one line: " << msg);
    for (const auto& f : fragments)
      BOOST_TEST(msg.find(f) != std::string::npos, "'" << f << "' in: " << msg);
  }
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  BOOST_REQUIRE(pos != std::string::npos);
  return text.replace(pos, from.size(), to);
}

}  // namespace

BOOST_AUTO_TEST_CASE(yaml_equals_builtin_example) {
  const auto d = parseSystemFile(kDoubleMassYaml, "inline");
  const auto e = doubleMassExample();
  BOOST_TEST(d.M.isApprox(e.M));
  BOOST_TEST(d.C.isApprox(e.C));
  BOOST_TEST(d.K.isApprox(e.K));
  BOOST_TEST(d.W.isApprox(e.W));
  BOOST_TEST(d.g_r.isApprox(e.g_r));
  BOOST_TEST(d.forcing.value(0.3).isApprox(e.forcing.value(0.3)));
  BOOST_TEST(d.impact_law.restitution.isApprox(e.impact_law.restitution));
  BOOST_TEST(d.master->q0.isApprox(e.master->q0));
  BOOST_TEST(d.slave->u0.isApprox(e.slave->u0));
}

BOOST_AUTO_TEST_CASE(json_is_valid_yaml) {
  const std::string json = R"({"M": [[1]], "C": [[0.1]], "K": [[4]], "W": [[1]], "g_r": [0.5],
    "forcing": [{"type": "harmonic", "amplitude": [1], "omega": 2},
                {"type": "harmonic", "amplitude": [0.5], "omega": 3, "phase": 1}],
    "impact_law": {"type": "newton", "restitution": [0.5]}})";
  const auto d = parseSystemFile(json, "inline.json");
  BOOST_TEST(d.forcing.terms().size() == 2u);
  BOOST_TEST((d.impact_law.kind == impactkit::laws::ImpactLawKind::Newton));
  BOOST_TEST(!d.master.has_value());
  BOOST_CHECK_NO_THROW(LinearLagrangianSystem{d});
}

BOOST_AUTO_TEST_CASE(shipped_example_files_load_and_match_builtins) {
  const std::filesystem::path dir =
      std::filesystem::path(IMPACTKIT_SOURCE_DIR) / "docs" / "examples";
  const auto dm = loadSystemFile(dir / "double-mass.yaml");
  BOOST_TEST(dm.K().isApprox(doubleMassExample().K));
  const auto beam = loadSystemFile(dir / "beam.yaml");
  const auto b = beamExample();
  BOOST_TEST(beam.K().isApprox(b.K, 1e-12));
  BOOST_TEST(beam.W().isApprox(b.W, 1e-12));
  BOOST_TEST(beam.forcing().value(0.1).isApprox(b.forcing.value(0.1), 1e-12));
  BOOST_TEST(beam.gapOffset().value(0.1).isApprox(b.gap_offset.value(0.1), 1e-12));
}

BOOST_AUTO_TEST_CASE(schema_errors_name_line_and_field) {
  expectError("M: [[1, 0], [0, 1]\n", {"sys.yaml:", "malformed"});
  expectError("- 1\n- 2\n", {"mapping"});
  expectError(kDoubleMassYaml + "mass: 3\n", {"sys.yaml:11:", "mass", "unknown key"});
  expectError(replaced(kDoubleMassYaml, "K: [[2, -1], [-1, 1]]\n", ""), {"K", "missing"});
  expectError(
      replaced(kDoubleMassYaml, "impact_law: {type: poisson, restitution: [0.8, 0.8]}\n", ""),
      {"impact_law", "missing"});
  expectError(replaced(kDoubleMassYaml, "[-1, 1]]", "[-1, x]]"),
              {"sys.yaml:4:", "K[1][1]", "'x' is not a number"});
  expectError(replaced(kDoubleMassYaml, "[-1, 1]]", "[-1, .nan]]"), {"K[1][1]", "not finite"});
  expectError(replaced(kDoubleMassYaml, "[[2, 0], [0, 2]]", "[[2, 0], [0]]"),
              {"M[1]", "row has 1 entries"});
  expectError(replaced(kDoubleMassYaml, "type: poisson", "type: hertz"),
              {"impact_law.type", "hertz"});
  expectError(replaced(kDoubleMassYaml, "type: harmonic", "type: square"),
              {"forcing.type", "square"});
  expectError(replaced(kDoubleMassYaml, "amplitude: [0, 5]", "amplitude: [0, 5, 1]"),
              {"forcing", "3 entries, expected 2"});
  expectError(replaced(kDoubleMassYaml, "u0: [1, 1]}", "u0: [1, 1], p0: [0]}"),
              {"master.p0", "unknown key"});
  expectError(
      replaced(kDoubleMassYaml, "master: {q0: [1.6, 1.8], u0: [1, 1]}", "master: {q0: [1.6, 1.8]}"),
      {"master.u0", "missing"});
}

BOOST_AUTO_TEST_CASE(validation_errors_carry_the_file_name) {
  const auto dir = std::filesystem::temp_directory_path() / "impactkit_test_system_file";
  std::filesystem::create_directories(dir);
  const auto path = dir / "bad.yaml";
  {
    std::ofstream out(path);
    out << replaced(kDoubleMassYaml, "[[2, -1], [-1, 1]]", "[[1, 2], [2, 1]]");
  }
  try {
    (void)loadSystemFile(path);
    BOOST_ERROR("expected an error");
  } catch (const SystemFileError& e) {
    BOOST_TEST(std::string(e.what()).find(path.string() + ": K: not positive definite") !=
                   std::string::npos,
               e.what());
  }
  BOOST_CHECK_THROW((void)readSystemFile(dir / "missing.yaml"), SystemFileError);
  std::filesystem::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(duplicate_keys_are_refused_with_both_lines) {
  // yaml-cpp keeps the first of two equal keys: the second K (line 11) would be ignored.
  expectError(kDoubleMassYaml + "K: [[3, -1], [-1, 1]]\n",
              {"sys.yaml:11:", "K: duplicate key (first at line 4)"});
  // In a nested mapping too.
  expectError(replaced(kDoubleMassYaml, "u0: [1, 1]}", "u0: [1, 1], q0: [0, 0]}"),
              {"sys.yaml:9:", "q0: duplicate key (first at line 9)"});
}

BOOST_AUTO_TEST_CASE(numbers_and_booleans_are_plain_scalars) {
  // A quoted number is a string (yaml-cpp would convert it): refused, naming the field.
  expectError(replaced(kDoubleMassYaml, "[[2, 0], [0, 2]]", "[[\"2\", 0], [0, 2]]"),
              {"sys.yaml:2:", "M[0][0]", "'2' is quoted or tagged"});
  expectError(replaced(kDoubleMassYaml, "omega: 3", "omega: '3'"), {"forcing.omega", "quoted"});
  // Booleans: plain true / false only (yaml-cpp also takes yes, on, y, True and "true").
  for (const std::string v : {"\"yes\"", "yes", "on", "True", "\"true\"", "1"}) {
    expectError(kDoubleMassYaml + "allow_undamped: " + v + "\n",
                {"sys.yaml:11:", "allow_undamped: expected true or false (plain, unquoted)"});
  }
  BOOST_TEST(parseSystemFile(kDoubleMassYaml + "allow_undamped: true\n", "s").allow_undamped);
  BOOST_TEST(!parseSystemFile(kDoubleMassYaml + "allow_undamped: false\n", "s").allow_undamped);
  // JSON numbers are plain scalars.
  BOOST_CHECK_NO_THROW((void)parseSystemFile(
      R"({"M": [[2, 0], [0, 2]], "C": [[0.04, -0.02], [-0.02, 0.02]], "K": [[2, -1], [-1, 1]],
          "W": [[1, 0], [0, 1]], "impact_law": {"type": "poisson", "restitution": [0.8, 0.8]},
          "allow_undamped": false})",
      "s.json"));
}

BOOST_AUTO_TEST_CASE(numbers_outside_the_double_range_say_so) {
  expectError(replaced(kDoubleMassYaml, "[-1, 1]]", "[-1, 1e400]]"),
              {"K[1][1]", "'1e400' overflows the double range"});
  expectError(replaced(kDoubleMassYaml, "[-1, 1]]", "[-1, -1e400]]"),
              {"K[1][1]", "overflows the double range"});
  expectError(replaced(kDoubleMassYaml, "[-1, 1]]", "[-1, 1e-400]]"),
              {"K[1][1]", "'1e-400' underflows the double range"});
  expectError(replaced(kDoubleMassYaml, "[-1, 1]]", "[-1, x]]"), {"'x' is not a number"});
}

BOOST_AUTO_TEST_CASE(only_regular_files_of_bounded_size_are_read) {
  const auto dir = std::filesystem::temp_directory_path() / "impactkit_test_system_file_limits";
  std::filesystem::create_directories(dir);
  auto message = [](const std::filesystem::path& p, std::uintmax_t limit) {
    try {
      (void)readSystemFile(p, limit);
    } catch (const SystemFileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // A directory, a device that never ends (read without a bound, it exhausts memory).
  BOOST_TEST(
      message(dir, kMaxSystemFileBytes).find("is a directory, not a regular file (system file)") !=
          std::string::npos,
      message(dir, kMaxSystemFileBytes));
  if (std::filesystem::exists("/dev/zero")) {
    const auto m = message("/dev/zero", kMaxSystemFileBytes);
    BOOST_TEST(m.find("/dev/zero: not a regular file") != std::string::npos, m);
  }
  const auto path = dir / "sys.yaml";
  {
    std::ofstream out(path);
    out << kDoubleMassYaml;
  }
  const auto size = std::filesystem::file_size(path);
  BOOST_CHECK_NO_THROW((void)readSystemFile(path, size));
  const auto m = message(path, size - 1);
  BOOST_TEST(m.find(std::to_string(size) + " bytes, above the limit of " +
                    std::to_string(size - 1) + " bytes") != std::string::npos,
             m);
  BOOST_TEST(m.find("refused before parsing") != std::string::npos, m);
  BOOST_TEST(kMaxSystemFileBytes == 32u * 1024u * 1024u);
  std::filesystem::remove_all(dir);
}
