#pragma once
// Precision and success plots like the paper's Fig. 5 and Fig. 6 (and OTB's): the curves as
// CSV, drawn into PNG files by gnuplot (endoservo/evaluation/gnuplot.hpp).
#include <filesystem>
#include <string>
#include <vector>

#include "endoservo/evaluation/metrics.hpp"

namespace endoservo::evaluation {

/// One curve of a plot: its legend label and one y value per x of the plot.
struct PlotCurve {
  std::string label;
  std::vector<double> y;
};

/// A whole plot: shared x values, axes labels, curves (y in [0, 1]).
struct Plot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<double> x;
  std::vector<PlotCurve> curves;
  std::string legend_title;  ///< above the legend: what the bracketed figure of each label is
};

/// The gnuplot script that draws `plot` from `csv_name` (as writePlotCsv writes it) into
/// `png_name`: axes with ticks, grid, title, and the legend outside the axes. Throws
/// std::invalid_argument if a curve's length differs from x's or x is empty.
std::string gnuplotScript(const Plot& plot, const std::string& csv_name, const std::string& png_name);
/// The plot as `file` (PNG, 800x600), drawn by gnuplot from the CSV written beside it (same
/// name, .csv), with the script kept beside them (.gp). Throws WriteError or PlotError.
void writePlotPng(const std::filesystem::path& file, const Plot& plot);
/// CSV: a header "<x_label>,<label 1>,<label 2>..." then one row per x; throws WriteError.
void writePlotCsv(const std::filesystem::path& file, const Plot& plot);

/// A labelled set of per-frame scores (one tracker on one sequence, or several pooled).
struct ScoredRun {
  std::string label;
  FrameScores scores;
};

/// The precision plot over precisionThresholdsPx(); legend labels "[p@20] label" as in OTB.
Plot precisionPlot(const std::vector<ScoredRun>& runs);
/// The success plot over successThresholds(); legend labels "[AUC] label" as in OTB.
Plot successPlot(const std::vector<ScoredRun>& runs);

/// Writes precision.png, precision.csv, success.png and success.csv into `folder` (created if
/// needed) and returns the four paths.
std::vector<std::filesystem::path> writeOtbPlots(const std::filesystem::path& folder,
                                                 const std::vector<ScoredRun>& runs,
                                                 const std::string& file_prefix = "");

}  // namespace endoservo::evaluation
