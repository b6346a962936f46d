#include "endoservo/harness/run_plots.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/gnuplot.hpp"
#include "endoservo/harness/error.hpp"

namespace fs = std::filesystem;

namespace endoservo::harness {

namespace {

namespace ev = evaluation;

// The picture: wide enough for a minute's ticks every 5 s, tall enough for four panels and
// the strip of mark labels; the right part holds the legends.
constexpr int kWidthPx = 1400;
constexpr int kHeightPx = 1200;
constexpr double kPlotLeft = 0.07;    // screen fractions: the panels' left edge
constexpr double kPlotRight = 0.76;   // and right edge; the legends sit right of it
constexpr double kStripTop = 0.97;    // the strip of mark labels
constexpr double kStripBottom = 0.80;
constexpr double kPanelsBottom = 0.05;
constexpr double kPanelGap = 0.012;
// The longest label the strip holds, rotated, at its font size; marks.csv has the whole text.
constexpr size_t kMaxLabelChars = 32;

struct MarkStyle {
  const char* kind;    // marks.csv's kind column
  const char* legend;
  const char* colour;  // gnuplot rgb
  int dash;            // gnuplot dashtype
};

MarkStyle styleOf(MarkKind k) {
  switch (k) {
    case MarkKind::kHold: return {"hold", "stop: hold", "#e08000", 2};
    case MarkKind::kFault: return {"fault", "stop: fault", "#d00000", 1};
    case MarkKind::kEStop: return {"estop", "stop: e-stop", "#800080", 1};
    case MarkKind::kBifurcation: return {"bifurcation", "tip passes a bifurcation", "#0050d0", 3};
    case MarkKind::kArrival: return {"arrival", "arrival", "#008000", 1};
  }
  return {"?", "?", "#000000", 1};
}

std::string csvCell(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

std::ofstream create(const fs::path& file) {
  std::ofstream out(file);
  if (!out) throw ev::WriteError(file.string(), 0, std::string("cannot create file: ") + std::strerror(errno));
  return out;
}

void finish(std::ofstream& out, const fs::path& file) {
  out.flush();
  if (!out) throw ev::WriteError(file.string(), 0, "write failed");
}

void writeSamplesCsv(const fs::path& file, const std::vector<control::Sample>& samples, int64_t start_utime) {
  std::ofstream out = create(file);
  out << "t_s,state,target_error_px,force_n,push_mm_s,rotation_deg_s,push_position_mm,rotation_position_deg\n";
  char row[256];
  for (const control::Sample& s : samples) {
    const double error = s.target_error_px >= 0 ? s.target_error_px : NAN;  // no target or tip yet
    std::snprintf(row, sizeof row, "%.4f,%s,%.3f,%.4f,%.4f,%.3f,%.4f,%.3f\n", (s.utime - start_utime) * 1e-6,
                  supervisor::toString(s.state), error, s.force_n, s.push_mm_s, s.rotation_deg_s,
                  s.push_position_mm, s.rotation_position_deg);
    out << row;
  }
  finish(out, file);
}

void writeMarksCsv(const fs::path& file, const std::vector<PlotMark>& marks) {
  std::ofstream out = create(file);
  out << "t_s,kind,label,detail\n";
  for (const PlotMark& m : marks) {
    out << m.t_s << ',' << styleOf(m.kind).kind << ',' << csvCell(m.label) << ',' << csvCell(m.detail) << '\n';
  }
  finish(out, file);
}

// Vertical lines across every panel (arrows in graph coordinates persist through the
// multiplot) and the labels, set for the strip only.
std::string markLines(const std::vector<PlotMark>& marks) {
  std::ostringstream gp;
  for (const PlotMark& m : marks) {
    const MarkStyle st = styleOf(m.kind);
    gp << "set arrow from " << m.t_s << ", graph 0 to " << m.t_s << ", graph 1 nohead front lw 1.5 lc rgb '"
       << st.colour << "' dt " << st.dash << "\n";
  }
  return gp.str();
}

std::string markLabels(const std::vector<PlotMark>& marks) {
  std::ostringstream gp;
  for (const PlotMark& m : marks) {
    char at[64];
    std::snprintf(at, sizeof at, "%.3f", m.t_s);
    std::string text = m.label;
    if (text.size() > kMaxLabelChars) text = text.substr(0, kMaxLabelChars - 3) + "...";
    gp << "set label " << ev::gnuplotString(text) << " at " << at
       << ", graph 0.02 rotate by 90 left noenhanced font ',9' tc rgb '" << styleOf(m.kind).colour << "'\n";
  }
  return gp.str();
}

// The strip above the panels: no data, the marks' labels, and the marks' legend.
std::string stripPanel(const std::vector<PlotMark>& marks) {
  std::ostringstream gp;
  gp << "set tmargin at screen " << kStripTop << "; set bmargin at screen " << kStripBottom << "\n"
     << "set title 'main job: stops, bifurcation passages and arrival (vertical lines through every panel)'\n"
     << "unset ytics; set yrange [0:1]; set format x ''; unset ylabel\n"
     << markLabels(marks) << "plot NaN notitle";
  for (MarkKind k : {MarkKind::kHold, MarkKind::kFault, MarkKind::kEStop, MarkKind::kBifurcation, MarkKind::kArrival}) {
    const MarkStyle st = styleOf(k);
    gp << ", NaN with lines lw 1.5 lc rgb '" << st.colour << "' dt " << st.dash << " title '" << st.legend << "'";
  }
  gp << "\nunset label; unset title; set ytics; set autoscale y\n";
  return gp.str();
}

// Panel `index` of `count` below the strip, with its y label and plot command.
std::string panel(int index, int count, const std::string& ylabel, const std::string& plot, bool last) {
  const double height = (kStripBottom - kPanelsBottom) / count;
  const double top = kStripBottom - index * height - (index ? kPanelGap : 0.0);
  const double bottom = kStripBottom - (index + 1) * height;
  std::ostringstream gp;
  gp << "set tmargin at screen " << top << "; set bmargin at screen " << bottom << "\n"
     << "set ylabel " << ev::gnuplotString(ylabel) << "\n"
     << (last ? "set format x '%g'; set xlabel 'time since the start (s)'\n" : "set format x ''; unset xlabel\n")
     << plot << "\n";
  return gp.str();
}

std::string script(const std::vector<PlotMark>& marks, const supervisor::Limits& limits, double t_end_s) {
  char limit_lines[512];
  std::snprintf(limit_lines, sizeof limit_lines,
                ", %.3f with lines lw 1.5 dt 2 lc rgb '#e08000' title 'warning %.2f N: slower above', "
                "%.3f with lines lw 1.5 lc rgb '#d00000' title 'hard limit %.2f N: fault'",
                limits.force_warning_n, limits.force_warning_n, limits.force_hard_limit_n, limits.force_hard_limit_n);
  const std::string data = "'samples.csv'";
  std::ostringstream gp;
  gp << "# The main job's plots: gnuplot plots.gp (in this folder) draws plots.png again.\n"
     << "set terminal pngcairo size " << kWidthPx << "," << kHeightPx << " font 'DejaVu Sans,11'\n"
     << "set output 'plots.png'\nset datafile separator ','\nset datafile missing 'nan'\n"
     << "set multiplot\nset lmargin at screen " << kPlotLeft << "; set rmargin at screen " << kPlotRight << "\n"
     // Each panel's legend beside it, right of the data, at the panel's top.
     << "set key at screen " << kPlotRight + 0.015 << ", graph 1 left top Left reverse noenhanced\n"
     << "set grid\nset xrange [0:" << t_end_s << "]\nset mxtics 5\n"
     << markLines(marks) << stripPanel(marks)
     << panel(0, 4, "tip to target (px)",
              "plot " + data + " using 1:3 with lines lw 1.5 lc rgb '#1f5fa0' title 'tracked tip to target'", false)
     << panel(1, 4, "proximal force (N)",
              "plot " + data + " using 1:4 with lines lw 1 lc rgb '#303030' title 'measured force'" + limit_lines,
              false)
     << panel(2, 4, "push (mm/s)",
              "plot " + data + " using 1:5 with lines lw 1.5 lc rgb '#1f5fa0' title 'commanded push', 0 with lines lc rgb '#909090' notitle",
              false)
     << panel(3, 4, "rotation (deg/s)",
              "plot " + data + " using 1:6 with lines lw 1.5 lc rgb '#208020' title 'commanded rotation', 0 with lines lc rgb '#909090' notitle",
              true)
     << "unset multiplot\n";
  return gp.str();
}

}  // namespace

void SegmentWatch::observe(double t_s, const std::string& segment_name) {
  if (!segment_.empty() && segment_name != segment_) {
    const std::string passage = segment_ + " -> " + segment_name;
    passages_.push_back({t_s, MarkKind::kBifurcation, passage, "the true tip went from " + passage});
  }
  segment_ = segment_name;
}

std::vector<PlotMark> stopMarks(const std::vector<control::Event>& events, int64_t start_utime) {
  std::vector<PlotMark> marks;
  for (const control::Event& e : events) {
    const supervisor::Transition& tr = e.transition;
    const double t_s = (e.utime - start_utime) * 1e-6;
    const std::string reason = supervisor::toString(tr.reason);
    const std::string detail = tr.text.empty() ? reason : tr.text;
    if (tr.reason == supervisor::Reason::kArrived) {
      marks.push_back({t_s, MarkKind::kArrival, "arrived", detail});
    } else if (tr.to == supervisor::State::kHold && tr.from != supervisor::State::kHold) {
      marks.push_back({t_s, MarkKind::kHold, "hold: " + reason, detail});
    } else if (tr.to == supervisor::State::kFault && tr.from != supervisor::State::kFault) {
      marks.push_back({t_s, MarkKind::kFault, "fault: " + reason, detail});
    } else if (tr.to == supervisor::State::kEStop && tr.from != supervisor::State::kEStop) {
      marks.push_back({t_s, MarkKind::kEStop, "e-stop: " + reason, detail});
    }
  }
  return marks;
}

void writeRunPlots(const fs::path& folder, const std::vector<control::Sample>& samples,
                   const std::vector<PlotMark>& marks, const supervisor::Limits& limits, int64_t start_utime) {
  if (samples.empty()) throw HarnessError("plots: no samples to draw into " + folder.string());
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw ev::WriteError(folder.string(), 0, "cannot create folder: " + ec.message());
  writeSamplesCsv(folder / "samples.csv", samples, start_utime);
  std::vector<PlotMark> in_order = marks;
  std::stable_sort(in_order.begin(), in_order.end(), [](const PlotMark& a, const PlotMark& b) { return a.t_s < b.t_s; });
  writeMarksCsv(folder / "marks.csv", in_order);
  const double t_end_s = std::max(1.0, (samples.back().utime - start_utime) * 1e-6);
  ev::runGnuplot(folder / "plots.gp", script(in_order, limits, t_end_s));
}

}  // namespace endoservo::harness
