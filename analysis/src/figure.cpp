#include "impactkit/analysis/figure.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <system_error>
#include <vector>

#include "impactkit/analysis/gnuplot.hpp"

namespace impactkit::analysis {

FigureLayout chooseLayout(int dofs, bool has_master, bool has_slave) {
  if (!has_slave) return FigureLayout::Master;
  if (!has_master) return FigureLayout::Slave;
  return dofs >= 3 ? FigureLayout::Beam : FigureLayout::DoubleMass;
}

std::vector<int> contactCoordinates(const core::LinearLagrangianSystem& system) {
  std::vector<int> out;
  const auto& W = system.W();
  for (Eigen::Index i = 0; i < W.rows(); ++i) {
    if ((W.row(i).array() != 0.0).any()) out.push_back(static_cast<int>(i) + 1);
  }
  return out;
}

namespace {

// Distinct colours for curves of one panel (V itself is black and drawn last).
constexpr const char* kColours[kMaxFigureCurves] = {"#1f4e9c", "#c0392b", "#27ae60", "#8e44ad",
                                                    "#e67e22", "#16a085", "#7f5f00", "#e84393"};

// Panels share the left and right edges (the key sits right of the plot), so that their time
// axes line up: top and bottom margins in screen coordinates per panel.
struct Panel {
  double bottom, top;
};
constexpr Panel kTop{0.57, 0.91}, kMiddle{0.25, 0.49}, kStrip{0.07, 0.17};

std::string panelMargins(Panel p) {
  return fmt::format("set tmargin at screen {}\nset bmargin at screen {}\n", p.top, p.bottom);
}

/// "a, b, c" of the first kMaxFigureCurves entries and the note for the rest.
struct Curves {
  std::string plot;
  std::string note;  ///< a label command when some were left out, else empty
};

/// One curve per index in `indices` of the columns "<stem><i>", coloured, master solid and slave
/// dashed; `what` names the quantity in the note of the ones left out.
Curves indexedCurves(const ObserverRecorder& r, const std::vector<int>& indices,
                     const std::string& stem, const std::string& key_stem, const char* dash,
                     const std::string& what) {
  Curves c;
  const std::size_t shown = std::min<std::size_t>(indices.size(), kMaxFigureCurves);
  for (std::size_t k = 0; k < shown; ++k) {
    const int i = indices[k];
    c.plot +=
        fmt::format("{}'trajectory.csv' using 1:{} with lines lw 1.2 {} lc rgb '{}' title '{}'",
                    k ? ", " : "", r.column(stem + std::to_string(i)), dash, kColours[k],
                    fmt::format(fmt::runtime(key_stem), i));
  }
  if (indices.size() > shown) {
    c.note = fmt::format(
        "set label 3 '{} more {} not shown (all are in trajectory.csv)' at graph 0.01, graph 0.06 "
        "front noenhanced\n",
        indices.size() - shown, what);
  }
  return c;
}

/// The strip under the panels: one row per contact j (labelled g_j, the gap it closes; row j is
/// contact j - 1 of events.csv), a tick at every impact and a triangle at every accumulation
/// point, read from events.csv (t,contact,kind,...).
std::string eventStrip(int contacts) {
  // The time axis of the panels above (GPVAL_X_*: the last plot's range), also when there are
  // few or no events.
  std::string s = panelMargins(kStrip);
  s += "set xrange [GPVAL_X_MIN:GPVAL_X_MAX]\n";
  s += "unset logscale y\nset format y '%g'\nunset label 3\n";
  s += fmt::format("set yrange [0.4:{}]\n", contacts + 0.6);
  if (contacts <= kMaxFigureCurves) {
    s += "set ytics (";
    for (int j = 1; j <= contacts; ++j)
      s += fmt::format("{}'g_{{{}}}' {}", j > 1 ? ", " : "", j, j);
    s += ")\n";
  } else {
    s += "set ytics autofreq\n";
  }
  s += "set ylabel 'events'\nset xlabel 't [s]'\nunset grid\nset grid xtics\n";
  s += "plot 'events.csv' skip 1 using 1:(strcol(3) eq 'impact' ? $2 + 0.65 : NaN):(0):(0.7) with "
       "vectors nohead lw 0.8 lc rgb '#1f4e9c' title 'impact', "
       "'' skip 1 using 1:(strcol(3) eq 'accumulation' ? $2 + 1 : NaN) with points pt 9 ps 1.4 lc "
       "rgb '#c0392b' title 'accumulation point'\n";
  s += "set grid\nset ytics autofreq\nset autoscale xy\n";
  return s;
}

}  // namespace

std::string figureScript(const core::LinearLagrangianSystem& system, const ObserverRecorder& r,
                         FigureLayout layout, const std::string& title) {
  const std::vector<int> coords = contactCoordinates(system);
  std::vector<int> contacts_1based;
  for (int j = 1; j <= system.contacts(); ++j) contacts_1based.push_back(j);
  // The coordinate contact 0 acts on most (q_1 for the double mass).
  Eigen::Index imax = 0;
  system.W().col(0).cwiseAbs().maxCoeff(&imax);
  const int contact0_coordinate = static_cast<int>(imax) + 1;
  std::string top, bottom, top_label, bottom_label, top_note, bottom_note;
  bool log_top = false;
  switch (layout) {
    case FigureLayout::DoubleMass: {
      log_top = true;
      top_label = "V [J]";
      top = fmt::format(
          "'trajectory.csv' using 1:{} with lines lw 2 lc rgb 'black' title 'V (eq. 47)'",
          r.column("V"));
      const int k = contact0_coordinate;
      bottom_label = fmt::format("q_{{{}}} [m]", k);
      bottom = fmt::format(
          "'trajectory.csv' using 1:{0} with lines lw 1.2 lc rgb '#1f4e9c' title 'q_{{m,{2}}} "
          "(master)', 'trajectory.csv' using 1:{1} with lines lw 1.2 dt 2 lc rgb '#c0392b' title "
          "'q_{{s,{2}}} (slave)'",
          r.column(fmt::format("q_m{}", k)), r.column(fmt::format("q_s{}", k)), k);
      break;
    }
    case FigureLayout::Beam: {
      log_top = true;
      top_label = "V, V_i [J]";
      std::vector<int> modes;
      for (int i = 1; i <= system.dofs(); ++i) modes.push_back(i);
      const Curves c = indexedCurves(r, modes, "V_", "V_{{{}}}", "", "modal energies V_i");
      // V first, as a wide grey band under the V_i: a mode that carries all of V (V_3 of the
      // beam, untouched by the impacts) stays visible on top of it.
      top = fmt::format(
                "'trajectory.csv' using 1:{} with lines lw 6 lc rgb '#b8b8b8' title 'V = "
                "sum V_i (eq. 47)', ",
                r.column("V")) +
            c.plot;
      top_note = c.note;
      bottom_label = "gap g_1 at the stop [m] (g >= 0: open)";
      bottom = fmt::format(
          "'trajectory.csv' using 1:{0} with lines lw 1.2 lc rgb '#1f4e9c' title 'g_1 master', "
          "'trajectory.csv' using 1:{1} with lines lw 1.2 dt 2 lc rgb '#c0392b' title 'g_1 slave'",
          r.column("g_m1"), r.column("g_s1"));
      break;
    }
    case FigureLayout::Master:
    case FigureLayout::Slave: {
      const bool master = layout == FigureLayout::Master;
      const std::string who = master ? "m" : "s";
      const char* dash = master ? "" : "dt 2";
      top_label = "coordinates the contacts act on [m]";
      const Curves q =
          indexedCurves(r, coords, "q_" + who, "q_{{" + who + ",{}}}", dash, "coordinates");
      top = q.plot;
      top_note = q.note;
      bottom_label = "gaps g_j [m] (g >= 0: open)";
      const Curves g =
          indexedCurves(r, contacts_1based, "g_" + who, "g_{{" + who + ",{}}}", dash, "gaps");
      bottom = g.plot;
      bottom_note = g.note;
      break;
    }
  }
  std::string body;
  body += "set encoding utf8\n";
  body += "set datafile separator ','\n";
  body += "set key at screen 0.81, graph 1 left top Left reverse\n";
  body += "set grid\n";
  body += "set lmargin at screen 0.08\nset rmargin at screen 0.8\n";
  // The title is user text (the system's name): a single-quoted literal, printed as it is.
  body += "set multiplot title " + gnuplotString(title) + " noenhanced\n";
  body += panelMargins(kTop);
  body += "set xlabel 't [s]'\n";
  body += "set ylabel " + gnuplotString(top_label) + "\n";
  if (log_top) body += "set logscale y\nset format y '10^{%L}'\n";
  body += top_note;
  body += "plot " + top + "\n";
  body += "unset label 3\n";
  if (log_top) body += "unset logscale y\nset format y '%g'\n";
  body += panelMargins(kMiddle);
  body += "set ylabel " + gnuplotString(bottom_label) + "\n";
  body += bottom_note;
  body += "plot " + bottom + "\n";
  body += eventStrip(system.contacts());
  body += "unset multiplot\n";
  std::string script =
      "# impactkit figure: gnuplot figure.gp (in this directory); reads trajectory.csv and "
      "events.csv\n";
  script += "set terminal pngcairo size 1000,800 font 'Sans,10'\nset output 'figure.png'\n" + body;
  script +=
      "set terminal svg size 1000,800 dynamic font 'Sans,10'\nset output 'figure.svg'\n" + body;
  script += "set output\n";
  return script;
}

void renderFigure(const std::filesystem::path& dir, const core::LinearLagrangianSystem& system,
                  const ObserverRecorder& recorder, FigureLayout layout, const std::string& title) {
  // A picture of an earlier run in this directory must not survive next to this run's data if
  // gnuplot fails now.
  std::error_code ec;
  for (const char* stale : {"figure.png", "figure.svg", "figure.log"})
    std::filesystem::remove(dir / stale, ec);
  // gnuplot's own messages (e.g. about V = 0 on the log axis at t = 0) go to figure.log.
  runGnuplot(dir, "figure", figureScript(system, recorder, layout, title));
  // an empty log is noise
  if (std::filesystem::file_size(dir / "figure.log", ec) == 0 && !ec) {
    std::filesystem::remove(dir / "figure.log", ec);
  }
}

}  // namespace impactkit::analysis
