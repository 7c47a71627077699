#include "impactkit/analysis/figure.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <system_error>

#include "impactkit/analysis/gnuplot.hpp"

namespace impactkit::analysis {

FigureLayout chooseLayout(int dofs, bool has_master, bool has_slave) {
  if (!has_slave) return FigureLayout::Master;
  if (!has_master) return FigureLayout::Slave;
  return dofs >= 3 ? FigureLayout::Beam : FigureLayout::DoubleMass;
}

namespace {

std::string gpQuote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

std::string figureScript(const ObserverRecorder& r, FigureLayout layout, const std::string& title,
                         const std::string& data_file) {
  const std::string data = gpQuote(data_file);
  std::string top, bottom, top_label, bottom_label;
  bool log_top = false;
  switch (layout) {
    case FigureLayout::DoubleMass:
      log_top = true;
      top_label = "V [J]";
      top = fmt::format("{} using 1:{} with lines lw 1.5 lc rgb '#1f4e9c' title 'V (eq. 47)'", data,
                        r.column("V"));
      bottom_label = "q_1 [m]";
      bottom = fmt::format(
          "{0} using 1:{1} with lines lw 1.2 lc rgb '#1f4e9c' title 'q_{{m,1}} (master)', "
          "{0} using 1:{2} with lines lw 1.2 dt 2 lc rgb '#c0392b' title 'q_{{s,1}} (slave)'",
          data, r.column("q_m1"), r.column("q_s1"));
      break;
    case FigureLayout::Beam: {
      log_top = true;
      top_label = "V, V_i [J]";
      top = fmt::format("{} using 1:{} with lines lw 1.8 lc rgb 'black' title 'V'", data,
                        r.column("V"));
      const char* colours[] = {"#1f4e9c", "#c0392b", "#27ae60"};
      for (int i = 1; i <= 3; ++i) {
        const std::string name = "V_" + std::to_string(i);
        const auto& cols = r.columns();
        if (std::find(cols.begin(), cols.end(), name) == cols.end()) break;
        top += fmt::format(", {} using 1:{} with lines lw 1 lc rgb '{}' title 'V_{}'", data,
                           r.column(name), colours[i - 1], i);
      }
      bottom_label = "displacement at the support [m]";
      bottom = fmt::format(
          "{0} using 1:{1} with lines lw 1.2 lc rgb '#1f4e9c' title 'master', "
          "{0} using 1:{2} with lines lw 1.2 dt 2 lc rgb '#c0392b' title 'slave'",
          data, r.column("g_m1"), r.column("g_s1"));
      break;
    }
    case FigureLayout::Master:
      top_label = "q_1 [m]";
      top = fmt::format("{} using 1:{} with lines lw 1.2 lc rgb '#1f4e9c' title 'q_{{m,1}}'", data,
                        r.column("q_m1"));
      bottom_label = "gap g_1 [m]";
      bottom = fmt::format("{} using 1:{} with lines lw 1.2 lc rgb '#1f4e9c' title 'g_{{m,1}}'",
                           data, r.column("g_m1"));
      break;
    case FigureLayout::Slave:
      top_label = "q_1 [m]";
      top = fmt::format("{} using 1:{} with lines lw 1.2 lc rgb '#c0392b' title 'q_{{s,1}}'", data,
                        r.column("q_s1"));
      bottom_label = "g_{s,1} [m]";
      bottom = fmt::format("{} using 1:{} with lines lw 1.2 lc rgb '#c0392b' title 'g_{{s,1}}'",
                           data, r.column("g_s1"));
      break;
  }
  std::string body;
  body += "set datafile separator ','\n";
  body += "set key top right\n";
  body += "set grid\n";
  body += "set multiplot layout 2,1 title " + gpQuote(title) + "\n";
  body += "set ylabel " + gpQuote(top_label) + "\n";
  if (log_top) body += "set logscale y\nset format y '10^{%L}'\n";
  body += "plot " + top + "\n";
  if (log_top) body += "unset logscale y\nset format y '%g'\n";
  body += "set xlabel 't [s]'\n";
  body += "set ylabel " + gpQuote(bottom_label) + "\n";
  body += "plot " + bottom + "\n";
  body += "unset multiplot\n";
  std::string script = "# impactkit figure: gnuplot figure.gp (in this directory)\n";
  script += "set terminal pngcairo size 1000,700 font 'Sans,10'\nset output 'figure.png'\n" + body;
  script +=
      "set terminal svg size 1000,700 dynamic font 'Sans,10'\nset output 'figure.svg'\n" + body;
  script += "set output\n";
  return script;
}

void renderFigure(const std::filesystem::path& dir, const ObserverRecorder& recorder,
                  FigureLayout layout, const std::string& title) {
  // gnuplot's own messages (e.g. about V = 0 on the log axis at t = 0) go to figure.log.
  runGnuplot(dir, "figure", figureScript(recorder, layout, title, "trajectory.csv"));
  std::error_code ec;  // an empty log is noise
  if (std::filesystem::file_size(dir / "figure.log", ec) == 0 && !ec) {
    std::filesystem::remove(dir / "figure.log", ec);
  }
}

}  // namespace impactkit::analysis
