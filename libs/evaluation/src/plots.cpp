#include "endoservo/evaluation/plots.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <sstream>

#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/gnuplot.hpp"

namespace fs = std::filesystem;

namespace endoservo::evaluation {

namespace {

// The figure's size in pixels: OTB's plots are about this shape.
constexpr int kWidthPx = 800;
constexpr int kHeightPx = 600;

std::ofstream openForWriting(const fs::path& file) {
  std::ofstream out(file);
  if (!out) throw WriteError(file.string(), 0, std::string("cannot create file: ") + std::strerror(errno));
  return out;
}

void checkShape(const Plot& plot) {
  if (plot.x.empty()) throw std::invalid_argument("plot '" + plot.title + "' has no x values");
  for (const auto& c : plot.curves) {
    if (c.y.size() != plot.x.size()) {
      throw std::invalid_argument("plot '" + plot.title + "': curve '" + c.label + "' has " +
                                  std::to_string(c.y.size()) + " values for " +
                                  std::to_string(plot.x.size()) + " x values");
    }
  }
}

// CSV cells must not break the columns: quote labels with commas or quotes.
std::string csvCell(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

}  // namespace

std::string gnuplotScript(const Plot& plot, const std::string& csv_name, const std::string& png_name) {
  checkShape(plot);
  std::ostringstream gp;
  gp << "# " << plot.title << ", drawn from " << csv_name << " (its header row gives the legend)\n"
     << "set terminal pngcairo size " << kWidthPx << "," << kHeightPx << " font 'DejaVu Sans,11'\n"
     << "set output " << gnuplotString(png_name) << "\n"
     << "set datafile separator ','\n"
     << "set title " << gnuplotString(plot.title) << "\n"
     << "set xlabel " << gnuplotString(plot.x_label) << "\n"
     << "set ylabel " << gnuplotString(plot.y_label) << "\n"
     << "set xrange [" << plot.x.front() << ":" << plot.x.back() << "]\n"
     << "set yrange [0:1.02]\nset ytics 0.1\nset grid\n"
     // OTB's legend: one line per tracker, its figure in brackets; outside, so it hides no curve.
     << "set key outside right top vertical Left reverse noenhanced title " << gnuplotString(plot.legend_title) << "\n"
     << "set border 3\nset tics nomirror\n";
  if (plot.curves.empty()) {
    gp << "plot " << gnuplotString(csv_name) << " using 1:(NaN) notitle\n";
    return gp.str();
  }
  gp << "plot";
  for (size_t i = 0; i < plot.curves.size(); ++i) {
    gp << (i ? ", \\\n    " : " ") << gnuplotString(csv_name) << " using 1:" << i + 2
       << " with lines linewidth 2 title columnheader(" << i + 2 << ")";
  }
  gp << "\n";
  return gp.str();
}

void writePlotPng(const fs::path& file, const Plot& plot) {
  fs::path csv = file;
  csv.replace_extension(".csv");
  writePlotCsv(csv, plot);
  fs::path script = file;
  script.replace_extension(".gp");
  runGnuplot(script, gnuplotScript(plot, csv.filename().string(), file.filename().string()));
}

void writePlotCsv(const fs::path& file, const Plot& plot) {
  checkShape(plot);
  std::ofstream out = openForWriting(file);
  out << csvCell(plot.x_label);
  for (const auto& c : plot.curves) out << ',' << csvCell(c.label);
  out << '\n';
  char buf[32];
  for (size_t i = 0; i < plot.x.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%g", plot.x[i]);
    out << buf;
    for (const auto& c : plot.curves) {
      std::snprintf(buf, sizeof buf, "%.6f", c.y[i]);
      out << ',' << buf;
    }
    out << '\n';
  }
  out.flush();
  if (!out) throw WriteError(file.string(), 0, "write failed");
}

namespace {
std::string bracketed(double value, const std::string& label) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "[%.3f] ", value);
  return buf + label;
}
}  // namespace

namespace {
// One curve per run, labelled "[figure] label" as in OTB's legends.
template <typename Figure, typename Curve>
void addRuns(Plot& plot, const std::vector<ScoredRun>& runs, Figure figure, Curve curve) {
  for (const auto& run : runs) {
    plot.curves.push_back({bracketed(figure(run.scores), run.label), curve(run.scores, plot.x)});
  }
}
}  // namespace

Plot precisionPlot(const std::vector<ScoredRun>& runs) {
  Plot plot{"Precision plot", "Location error threshold (px)", "Precision", precisionThresholdsPx(), {},
            "[precision at 20 px] run"};
  addRuns(plot, runs, [](const FrameScores& s) { return precisionAt(s, 20.0); }, precisionCurve);
  return plot;
}

Plot successPlot(const std::vector<ScoredRun>& runs) {
  Plot plot{"Success plot", "Overlap threshold", "Success rate", successThresholds(), {}, "[AUC] run"};
  addRuns(plot, runs, successAuc, successCurve);
  return plot;
}

std::vector<fs::path> writeOtbPlots(const fs::path& folder, const std::vector<ScoredRun>& runs,
                                    const std::string& file_prefix) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw WriteError(folder.string(), 0, "cannot create folder: " + ec.message());
  const Plot precision = precisionPlot(runs);
  const Plot success = successPlot(runs);
  const std::vector<fs::path> files = {
      folder / (file_prefix + "precision.png"), folder / (file_prefix + "precision.csv"),
      folder / (file_prefix + "success.png"), folder / (file_prefix + "success.csv")};
  writePlotPng(files[0], precision);  // and its CSV, files[1]
  writePlotPng(files[2], success);
  return files;
}

}  // namespace endoservo::evaluation
