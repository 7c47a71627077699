#define BOOST_TEST_MODULE cli.figures
#include <boost/test/unit_test.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "text_file.hpp"

// The figures of every command, end to end through the real executable:
//  - a system whose name and whose file path are shell and gnuplot code (quotes, backticks,
//    $(...), system(...), a newline, unicode) renders real PNGs and runs nothing;
//  - what each figure script plots (every modal V_i, V last, the coordinates the contacts act
//    on, the event strip, the Monte-Carlo and sweep details);
//  - a gnuplot that fails or is missing: one line on stderr, the data files complete.

using impactkit::test::lineCount;
using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {

fs::path root() {
  return fs::temp_directory_path() / ("impactkit_cli_figures_" + std::to_string(::getpid()));
}

fs::path scratch(const std::string& name) {
  const auto p = root() / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

using impactkit::test::readText;

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// One argument for the shell runCli uses: single-quoted, ' as '\''.
std::string shq(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

bool isPng(const fs::path& p) {
  const std::string head = readText(p).substr(0, 8);
  return head == std::string("\x89PNG\r\n\x1a\n", 8);
}

/// Every file whose name starts with MARK under dir (the hostile texts would create them).
std::vector<std::string> markers(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().rfind("MARK", 0) == 0) out.push_back(e.path().string());
  }
  return out;
}

// A YAML double-quoted name that is code to a shell and to gnuplot's double-quoted strings,
// with a newline, an apostrophe, enhanced-text characters and unicode (Latin, Greek, math: the
// fonts every machine has; gnuplot draws a glyph it has no font for as a box or not at all).
const std::string kHostileName =
    R"("evil\"; system(\"touch MARK_A\"); print \" `touch MARK_B` $(touch MARK_C) it's _x^2 {b})"
    R"( @&~ \u00e9 \u03b5 \u221a\nsecond line")";
/// docs/examples/<example>.yaml with its name replaced, written to a directory and file whose
/// names are code too.
fs::path hostileSystem(const fs::path& dir, const std::string& example) {
  const auto sub = dir / "d'q\"`touch MARK_D`$(touch MARK_E) \xc3\xa9";
  fs::create_directories(sub);
  const auto path = sub / "evil`touch MARK_F`$(touch MARK_G)'\".yaml";
  std::string text =
      readText(fs::path(IMPACTKIT_SOURCE_DIR) / "docs" / "examples" / (example + ".yaml"));
  text = std::regex_replace(text, std::regex("(^|\n)name: [^\n]*"), "$1name: " + kHostileName);
  writeText(path, text);
  return path;
}

/// A chain of f unit masses between springs (K tridiagonal), one stop on mass `stop` (1-based).
std::string chainYaml(int f, int stop, const std::string& name) {
  auto matrix = [f](auto entry) {
    std::string s = "[";
    for (int i = 0; i < f; ++i) {
      s += i ? ", [" : "[";
      for (int j = 0; j < f; ++j) s += (j ? ", " : "") + entry(i, j);
      s += "]";
    }
    return s + "]";
  };
  std::string y = "name: " + name + "\n";
  y += "M: " + matrix([](int i, int j) { return std::string(i == j ? "1" : "0"); }) + "\n";
  y += "C: " + matrix([](int i, int j) { return std::string(i == j ? "0.05" : "0"); }) + "\n";
  y += "K: " + matrix([](int i, int j) {
         return std::string(i == j ? "2" : (i - j == 1 || j - i == 1 ? "-1" : "0"));
       }) +
       "\n";
  std::string W = "[", q0 = "[", u0 = "[", s0 = "[", amp = "[";
  for (int i = 0; i < f; ++i) {
    W += std::string(i ? ", " : "") + (i + 1 == stop ? "[1]" : "[0]");
    q0 += std::string(i ? ", " : "") + (i + 1 == stop ? "0.2" : "0");
    u0 += std::string(i ? ", " : "") + "0";
    s0 += std::string(i ? ", " : "") + (i + 1 == stop ? "0.1" : "0.05");
    amp += std::string(i ? ", " : "") + (i + 1 == stop ? "1.5" : "0");
  }
  y += "W: " + W + "]\n";
  y += "g_r: [0.1]\n";
  y += "forcing: [{type: harmonic, amplitude: " + amp + "], omega: 1.2, phase: 0}]\n";
  y += "impact_law: {type: poisson, restitution: [0.8]}\n";
  y += "master: {q0: " + q0 + "], u0: " + u0 + "]}\n";
  y += "slave: {q0: " + s0 + "], u0: " + u0 + "]}\n";
  return y;
}

/// The text of the first `plot` command after the line that sets `ylabel_fragment`.
std::string plotAfter(const std::string& script, const std::string& ylabel_fragment) {
  const auto at = script.find(ylabel_fragment);
  if (at == std::string::npos) return "";
  const auto plot = script.find("\nplot ", at);
  if (plot == std::string::npos) return "";
  return script.substr(plot + 1, script.find('\n', plot + 1) - plot - 1);
}

/// Column names of trajectory.csv (its header).
std::vector<std::string> header(const fs::path& csv) {
  std::istringstream in(readText(csv));
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> out;
  std::istringstream cells(line);
  while (std::getline(cells, cell, ',')) out.push_back(cell);
  return out;
}

std::string usingColumn(const std::vector<std::string>& cols, const std::string& name) {
  for (std::size_t i = 0; i < cols.size(); ++i)
    if (cols[i] == name) return "using 1:" + std::to_string(i + 1) + " ";
  return "<no column " + name + ">";
}

/// Runs with PATH set to `path` (restored afterwards).
impactkit::test::CliResult runWithPath(const std::string& path, const std::string& args,
                                       const std::string& cwd = "") {
  const std::string old = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", path.c_str(), 1);
  auto r = runCli(args, cwd);
  ::setenv("PATH", old.c_str(), 1);
  return r;
}

}  // namespace

BOOST_AUTO_TEST_CASE(hostile_names_and_paths_run_nothing) {
  const auto dir = scratch("hostile");
  const auto coupled = hostileSystem(dir / "coupled", "coupled-nonmonotone");
  const auto beam = hostileSystem(dir / "beam", "beam");
  const auto out = dir / "out `touch MARK_H` $(touch MARK_I) 'x'";
  struct Case {
    std::string args;
    std::vector<std::string> pngs;
  };
  const std::vector<Case> cases = {
      {"certify --system " + shq(coupled.string()) + " --sweep --sweep-resolution 5 --out " +
           shq((out / "certify").string()),
       {"sweep.png"}},
      {"observe --system " + shq(coupled.string()) + " --t-end 5 --quiet --out " +
           shq((out / "observe").string()),
       {"figure.png"}},
      {"observe --system " + shq(beam.string()) + " --t-end 5 --quiet --out " +
           shq((out / "beam").string()),
       {"figure.png"}},
      {"simulate --system " + shq(coupled.string()) + " --t-end 5 --quiet --out " +
           shq((out / "simulate").string()),
       {"figure.png"}},
      {"montecarlo --system " + shq(coupled.string()) +
           " --trials 3 --threads 1 --t-end 3 --quiet --out " + shq((out / "montecarlo").string()),
       {"sync_times.png", "envelope.png"}},
      {"accuracy --system " + shq(coupled.string()) +
           " --t-end 2 --rtols 1e-6 --steps none --compare-events 3 --quiet --out " +
           shq((out / "accuracy").string()),
       {"accuracy.png"}},
  };
  const std::vector<std::string> subdirs = {"certify",  "observe",    "beam",
                                            "simulate", "montecarlo", "accuracy"};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto r = runCli(cases[k].args, dir.string());
    BOOST_TEST(r.exit_code == 0, cases[k].args << "\n" << r.err);
    for (const auto& png : cases[k].pngs) {
      const auto p = out / subdirs[k] / png;
      BOOST_TEST(fs::exists(p), p);
      if (fs::exists(p)) BOOST_TEST(isPng(p), p);
    }
    const auto found = markers(dir);
    BOOST_TEST(found.empty(), cases[k].args << ": created " << (found.empty() ? "" : found[0]));
    BOOST_TEST(markers(fs::current_path()).empty());
  }
  // The title is the name itself, whole (newline as a space), in a single-quoted literal.
  const std::string gp = readText(out / "observe" / "figure.gp");
  BOOST_TEST(gp.find("noenhanced") != std::string::npos);
  BOOST_TEST(gp.find('"' + std::string("evil")) == std::string::npos);  // never double-quoted
  BOOST_TEST(gp.find("`touch MARK_B`") != std::string::npos);           // present, inside '...'
  BOOST_TEST(gp.find("second line") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(beam_layout_shows_every_modal_energy_over_V) {
  const auto dir = scratch("chain5");
  writeText(dir / "chain5.yaml", chainYaml(5, 1, "five_dof chain"));
  const auto out = dir / "out";
  const auto r = runCli("observe --system " + shq((dir / "chain5.yaml").string()) +
                        " --t-end 30 --quiet --out " + shq(out.string()));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(isPng(out / "figure.png"));
  const auto cols = header(out / "trajectory.csv");
  const std::string gp = readText(out / "figure.gp");
  const std::string top = plotAfter(gp, "set ylabel 'V, V_i [J]'");
  BOOST_TEST_REQUIRE(!top.empty(), gp);
  std::size_t first_vi = std::string::npos;
  for (int i = 1; i <= 5; ++i) {
    const auto at = top.find(usingColumn(cols, "V_" + std::to_string(i)));
    BOOST_TEST(at != std::string::npos, "V_" << i << " in " << top);
    if (at != std::string::npos) first_vi = std::min(first_vi, at);
  }
  // V before every V_i (drawn under them: a V_i equal to V stays visible), as a wide grey band.
  const auto v = top.find(usingColumn(cols, "V"));
  BOOST_TEST(v != std::string::npos);
  BOOST_TEST(v < first_vi, top);
  BOOST_TEST(top.substr(v, first_vi - v).find("lw 6 lc rgb '#b8b8b8'") != std::string::npos, top);
  // The bottom panel says what it plots; the title is the system's name, not the file's.
  BOOST_TEST(gp.find("set ylabel 'gap g_1 at the stop [m] (g >= 0: open)'") != std::string::npos);
  BOOST_TEST(gp.find("'five_dof chain: observe' noenhanced") != std::string::npos, gp);
  // Every panel has its x label: set before the first plot, never unset.
  BOOST_TEST(gp.find("set xlabel 't [s]'") < gp.find("\nplot "));
  BOOST_TEST(gp.find("unset xlabel") == std::string::npos);
}

BOOST_AUTO_TEST_CASE(many_modes_are_capped_with_a_note) {
  const auto dir = scratch("chain12");
  writeText(dir / "chain12.yaml", chainYaml(12, 1, "chain12"));
  const auto out = dir / "out";
  const auto r = runCli("observe --system " + shq((dir / "chain12.yaml").string()) +
                        " --t-end 5 --quiet --out " + shq(out.string()));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto cols = header(out / "trajectory.csv");
  const std::string top = plotAfter(readText(out / "figure.gp"), "set ylabel 'V, V_i [J]'");
  BOOST_TEST(top.find(usingColumn(cols, "V_8")) != std::string::npos);
  BOOST_TEST(top.find(usingColumn(cols, "V_9")) == std::string::npos);
  BOOST_TEST(readText(out / "figure.gp").find("4 more modal energies V_i not shown") !=
             std::string::npos);
}

BOOST_AUTO_TEST_CASE(simulate_plots_the_coordinates_the_contacts_act_on) {
  const auto dir = scratch("stop_on_3");
  writeText(dir / "chain.yaml", chainYaml(3, 3, "stop on mass 3"));
  const auto out = dir / "out";
  const auto r = runCli("simulate --system " + shq((dir / "chain.yaml").string()) +
                        " --t-end 20 --quiet --out " + shq(out.string()));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(isPng(out / "figure.png"));
  const auto cols = header(out / "trajectory.csv");
  const std::string gp = readText(out / "figure.gp");
  BOOST_TEST(gp.find(usingColumn(cols, "q_m3")) != std::string::npos, gp);
  BOOST_TEST(gp.find(usingColumn(cols, "q_m1")) == std::string::npos, gp);
  BOOST_TEST(gp.find(usingColumn(cols, "g_m1")) != std::string::npos, gp);
  // Impacts and accumulation points on the time axis, from events.csv.
  BOOST_TEST(gp.find("'events.csv'") != std::string::npos);
  BOOST_TEST(gp.find("strcol(3) eq 'impact'") != std::string::npos);
  BOOST_TEST(gp.find("strcol(3) eq 'accumulation'") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(montecarlo_figure_details) {
  const auto dir = scratch("mc");
  const auto r = runCli(
      "montecarlo --example double-mass --trials 4 --threads 1 --t-end 40 "
      "--quiet --out " +
      shq(dir.string()));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const std::string gp = readText(dir / "figures.gp");
  BOOST_TEST(gp.find("%%") == std::string::npos);  // gnuplot prints a double % as it is
  BOOST_TEST(gp.find("5-95 % band") != std::string::npos);
  BOOST_TEST(gp.find("set boxwidth bin absolute") != std::string::npos);
  BOOST_TEST(isPng(dir / "sync_times.png"));
  BOOST_TEST(isPng(dir / "envelope.png"));
}

BOOST_AUTO_TEST_CASE(sweep_colours) {
  // Coupled and unequal: partly not monotone; monotone points white, as the colour bar says.
  const auto mixed = scratch("sweep_mixed");
  auto r = runCli(
      "certify --system " +
      shq((fs::path(IMPACTKIT_SOURCE_DIR) / "docs/examples/coupled-nonmonotone.yaml").string()) +
      " --sweep --sweep-resolution 6 --out " + shq(mixed.string()));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  std::string gp = readText(mixed / "sweep.gp");
  BOOST_TEST(gp.find("set palette defined (0 'white'") != std::string::npos, gp);
  BOOST_TEST(gp.find("#fff5eb") == std::string::npos);  // the cream of the old palette
  BOOST_TEST(isPng(mixed / "sweep.png"));
  // Decoupled (W = I, M diagonal): monotone everywhere; no 1..1.01 colour bar.
  const auto all = scratch("sweep_all");
  r = runCli("certify --example double-mass --sweep --sweep-resolution 6 --out " +
             shq(all.string()));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  gp = readText(all / "sweep.gp");
  BOOST_TEST(gp.find("set cbrange [1:1.01]") == std::string::npos, gp);
  BOOST_TEST(gp.find("unset colorbox") != std::string::npos, gp);
  BOOST_TEST(gp.find("monotone at all 36 grid points") != std::string::npos, gp);
  BOOST_TEST(isPng(all / "sweep.png"));
}

BOOST_AUTO_TEST_CASE(gnuplot_failure_is_one_line_and_the_data_stays) {
  const auto dir = scratch("failing");
  // A gnuplot that prints several lines, as the real one does on an error, and exits 1.
  const auto stub = dir / "stub";
  fs::create_directories(stub);
  writeText(stub / "gnuplot",
            "#!/bin/sh\necho 'first stub line' >&2\necho '\"figure.gp\" line 3: stub failure' "
            ">&2\necho 'third line' >&2\nexit 1\n");
  fs::permissions(stub / "gnuplot", fs::perms::owner_all);
  const std::string path = stub.string() + ":" + (std::getenv("PATH") ? std::getenv("PATH") : "");
  const auto empty = dir / "empty";  // no gnuplot at all
  fs::create_directories(empty);

  // The reference: the same run without a figure.
  const auto ref = dir / "ref";
  auto r = runCli("observe --example double-mass --t-end 20 --quiet --no-figure --out " +
                  shq(ref.string()));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  for (const auto& [label, p] :
       {std::pair<std::string, std::string>{"stub", path}, {"missing", empty.string()}}) {
    const auto out = dir / ("observe_" + label);
    fs::create_directories(out);  // a picture of an earlier run must not stay
    writeText(out / "figure.png", "stale");
    r = runWithPath(p,
                    "observe --example double-mass --t-end 20 --quiet --out " + shq(out.string()));
    BOOST_TEST(r.exit_code == 4, label);
    BOOST_TEST(lineCount(r.err) == 1, label << ": " << r.err);
    BOOST_TEST(r.err.find("gnuplot") != std::string::npos, r.err);
    BOOST_TEST(r.err.find((out / "figure.gp").string()) != std::string::npos, r.err);
    if (label == "stub") {
      BOOST_TEST(r.err.find("stub failure") != std::string::npos, r.err);  // gnuplot's own line
      BOOST_TEST(r.err.find("exit status 1") != std::string::npos, r.err);
    }
    BOOST_TEST(!fs::exists(out / "figure.png"));
    BOOST_TEST(readText(out / "trajectory.csv") == readText(ref / "trajectory.csv"));
    BOOST_TEST(readText(out / "events.csv") == readText(ref / "events.csv"));
    const auto j = nlohmann::json::parse(readText(out / "summary.json"));
    BOOST_TEST(j["status"].get<std::string>() == "complete");
  }

  // certify --sweep: the report is written before the picture.
  const auto cert = dir / "certify";
  r = runWithPath(
      path, "certify --system " +
                shq((fs::path(IMPACTKIT_SOURCE_DIR) / "docs/examples/coupled-nonmonotone.yaml")
                        .string()) +
                " --sweep --sweep-resolution 4 --out " + shq(cert.string()));
  BOOST_TEST(r.exit_code == 4);
  BOOST_TEST(lineCount(r.err) == 1, r.err);
  BOOST_TEST(r.err.find("sweep.gp") != std::string::npos, r.err);
  for (const char* f : {"report.json", "report.md", "sweep.csv"})
    BOOST_TEST(fs::exists(cert / f), f);

  // montecarlo: every data file and the report before the pictures.
  const auto mc = dir / "montecarlo";
  r = runWithPath(path,
                  "montecarlo --example double-mass --trials 3 --threads 1 --t-end 5 "
                  "--quiet --out " +
                      shq(mc.string()));
  BOOST_TEST(r.exit_code == 4);
  BOOST_TEST(lineCount(r.err) == 1, r.err);
  BOOST_TEST(r.err.find("figures.gp") != std::string::npos, r.err);
  for (const char* f : {"summary.json", "report.md", "trials.jsonl"})
    BOOST_TEST(fs::exists(mc / f), f);
}
