#pragma once
// Precision and success plots like the paper's Fig. 5 and Fig. 6 (and OTB's), drawn with
// OpenCV into PNG files, and the same curves as CSV for any other plotting tool.
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/evaluation/metrics.hpp"

namespace endoservo::evaluation {

/// One curve of a plot: its legend label and one y value per x of the plot.
struct PlotCurve {
  std::string label;
  std::vector<double> y;
};

/// Where the legend goes. kAuto picks the inner corner of the axes that the curves cross least
/// (precision curves rise and usually leave the bottom right free, success curves fall and
/// usually leave the bottom left free, but a poor tracker's curves do not).
enum class LegendCorner { kAuto, kBottomRight, kBottomLeft, kTopRight, kTopLeft };

/// A whole plot: shared x values, axes labels, curves (y in [0, 1]).
struct Plot {
  std::string title;
  LegendCorner legend = LegendCorner::kAuto;
  std::string x_label;
  std::string y_label;
  std::vector<double> x;
  std::vector<PlotCurve> curves;
};

/// Draws the plot (axes, ticks, tick labels, axis labels, title, legend) on a white image.
/// Throws std::invalid_argument if a curve's length differs from x's or x is empty.
cv::Mat renderPlot(const Plot& plot, int width_px = 800, int height_px = 600);
/// renderPlot() into a PNG file; throws WriteError when it cannot be written.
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
