#include "endoservo/evaluation/plots.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "endoservo/evaluation/errors.hpp"

namespace fs = std::filesystem;

namespace endoservo::evaluation {

namespace {

// Layout of the figure, in pixels of the output image.
constexpr int kMarginLeftPx = 90;    // room for the y tick labels and the rotated y label
constexpr int kMarginRightPx = 30;
constexpr int kMarginTopPx = 50;     // room for the title
constexpr int kMarginBottomPx = 75;  // room for the x tick labels and the x label
constexpr int kTickLengthPx = 6;
constexpr int kYTicks = 5;           // 0, 0.2, ..., 1
constexpr int kXTicks = 5;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickFontScale = 0.5;
constexpr double kLabelFontScale = 0.6;
constexpr double kTitleFontScale = 0.7;
constexpr double kLegendFontScale = 0.5;

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kWhite(255, 255, 255);

// Distinct colours (BGR) for up to ten curves, then they repeat.
const cv::Scalar kPalette[] = {
    {200, 60, 20},  {20, 20, 220},  {30, 150, 30},  {0, 140, 255}, {160, 40, 160},
    {140, 140, 0},  {60, 60, 60},   {40, 100, 180}, {180, 120, 220}, {0, 200, 200},
};

std::string tickText(double v) {
  char buf[32];
  if (std::fabs(v - std::round(v)) < 1e-9) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.2g", v);
  }
  return buf;
}

void textCentred(cv::Mat& img, const std::string& text, cv::Point centre, double scale,
                 int thickness = 1) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  cv::putText(img, text, {centre.x - size.width / 2, centre.y + size.height / 2}, kFont, scale,
              kBlack, thickness, cv::LINE_AA);
}

// Text rotated by 90 degrees (reading bottom to top), centred on `centre`.
void textVertical(cv::Mat& img, const std::string& text, cv::Point centre, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, kFont, scale, 1, &baseline);
  cv::Mat horizontal(size.height + baseline + 4, size.width + 4, img.type(), kWhite);
  cv::putText(horizontal, text, {2, size.height + 2}, kFont, scale, kBlack, 1, cv::LINE_AA);
  cv::Mat vertical;
  cv::rotate(horizontal, vertical, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect where(centre.x - vertical.cols / 2, centre.y - vertical.rows / 2, vertical.cols,
                       vertical.rows);
  const cv::Rect clipped = where & cv::Rect(0, 0, img.cols, img.rows);
  if (clipped.area() == 0) return;
  vertical(cv::Rect(clipped.x - where.x, clipped.y - where.y, clipped.width, clipped.height))
      .copyTo(img(clipped));
}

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

// The legend's rectangle in the requested corner, or for kAuto in the corner where the fewest
// curve points (sampled along every segment) would be hidden.
template <typename ToPixel>
cv::Rect legendRect(const Plot& plot, const cv::Rect& area, cv::Size size, int pad, ToPixel toPixel) {
  auto at = [&](LegendCorner corner) {
    const bool right = corner == LegendCorner::kBottomRight || corner == LegendCorner::kTopRight;
    const bool bottom = corner == LegendCorner::kBottomRight || corner == LegendCorner::kBottomLeft;
    return cv::Rect(right ? area.x + area.width - size.width - pad : area.x + pad,
                    bottom ? area.y + area.height - size.height - pad : area.y + pad, size.width,
                    size.height);
  };
  if (plot.legend != LegendCorner::kAuto) return at(plot.legend);
  constexpr int kSamplesPerSegment = 20;
  LegendCorner best = LegendCorner::kBottomRight;
  int best_hidden = -1;
  for (LegendCorner corner : {LegendCorner::kBottomRight, LegendCorner::kBottomLeft,
                              LegendCorner::kTopRight, LegendCorner::kTopLeft}) {
    const cv::Rect r = at(corner);
    int hidden = 0;
    for (const auto& curve : plot.curves) {
      for (size_t i = 0; i + 1 < plot.x.size(); ++i) {
        const cv::Point2d a = toPixel(plot.x[i], curve.y[i]);
        const cv::Point2d b = toPixel(plot.x[i + 1], curve.y[i + 1]);
        for (int k = 0; k < kSamplesPerSegment; ++k) {
          const cv::Point2d p = a + (b - a) * (static_cast<double>(k) / kSamplesPerSegment);
          if (r.contains(cv::Point(static_cast<int>(p.x), static_cast<int>(p.y)))) ++hidden;
        }
      }
    }
    if (best_hidden < 0 || hidden < best_hidden) {
      best_hidden = hidden;
      best = corner;
    }
  }
  return at(best);
}

}  // namespace

cv::Mat renderPlot(const Plot& plot, int width_px, int height_px) {
  checkShape(plot);
  cv::Mat img(height_px, width_px, CV_8UC3, kWhite);
  const cv::Rect area(kMarginLeftPx, kMarginTopPx, width_px - kMarginLeftPx - kMarginRightPx,
                      height_px - kMarginTopPx - kMarginBottomPx);
  const double x_min = plot.x.front();
  const double x_max = plot.x.back() > x_min ? plot.x.back() : x_min + 1.0;
  auto toPixel = [&](double x, double y) {
    const double fx = (x - x_min) / (x_max - x_min);
    const double fy = std::clamp(y, 0.0, 1.0);
    return cv::Point2d(area.x + fx * area.width, area.y + (1.0 - fy) * area.height);
  };

  // Grid, ticks and tick labels.
  for (int i = 0; i <= kYTicks; ++i) {
    const double y = static_cast<double>(i) / kYTicks;
    const cv::Point p = toPixel(x_min, y);
    cv::line(img, p, {area.x + area.width, p.y}, kGrid, 1);
    cv::line(img, {p.x - kTickLengthPx, p.y}, p, kBlack, 1);
    textCentred(img, tickText(y), {p.x - kTickLengthPx - 18, p.y}, kTickFontScale);
  }
  for (int i = 0; i <= kXTicks; ++i) {
    const double x = x_min + (x_max - x_min) * i / kXTicks;
    const cv::Point p = toPixel(x, 0.0);
    cv::line(img, {p.x, area.y}, p, kGrid, 1);
    cv::line(img, p, {p.x, p.y + kTickLengthPx}, kBlack, 1);
    textCentred(img, tickText(x), {p.x, p.y + kTickLengthPx + 12}, kTickFontScale);
  }
  cv::rectangle(img, area, kBlack, 1);

  // Labels and title.
  textCentred(img, plot.x_label, {area.x + area.width / 2, height_px - kMarginBottomPx / 3},
              kLabelFontScale);
  textVertical(img, plot.y_label, {kMarginLeftPx / 4, area.y + area.height / 2}, kLabelFontScale);
  textCentred(img, plot.title, {width_px / 2, kMarginTopPx / 2}, kTitleFontScale, 2);

  // Curves.
  for (size_t c = 0; c < plot.curves.size(); ++c) {
    const cv::Scalar colour = kPalette[c % std::size(kPalette)];
    std::vector<cv::Point> points;
    for (size_t i = 0; i < plot.x.size(); ++i) points.push_back(toPixel(plot.x[i], plot.curves[c].y[i]));
    cv::polylines(img, points, false, colour, 2, cv::LINE_AA);
  }

  // Legend: one line sample and label per curve, in a framed box.
  if (!plot.curves.empty()) {
    constexpr int kRowPx = 22;
    constexpr int kSamplePx = 30;
    constexpr int kPadPx = 8;
    int label_width = 0;
    for (const auto& curve : plot.curves) {
      int baseline = 0;
      label_width = std::max(label_width,
                             cv::getTextSize(curve.label, kFont, kLegendFontScale, 1, &baseline).width);
    }
    const int box_w = kPadPx * 3 + kSamplePx + label_width;
    const int box_h = kPadPx * 2 + kRowPx * static_cast<int>(plot.curves.size());
    const cv::Rect box = legendRect(plot, area, {box_w, box_h}, kPadPx, toPixel);
    const int box_x = box.x;
    const int box_y = box.y;
    cv::rectangle(img, box, kWhite, cv::FILLED);
    cv::rectangle(img, box, kBlack, 1);
    for (size_t c = 0; c < plot.curves.size(); ++c) {
      const int row_y = box_y + kPadPx + kRowPx * static_cast<int>(c) + kRowPx / 2;
      const cv::Scalar colour = kPalette[c % std::size(kPalette)];
      cv::line(img, {box_x + kPadPx, row_y}, {box_x + kPadPx + kSamplePx, row_y}, colour, 2,
               cv::LINE_AA);
      cv::putText(img, plot.curves[c].label, {box_x + 2 * kPadPx + kSamplePx, row_y + 5}, kFont,
                  kLegendFontScale, kBlack, 1, cv::LINE_AA);
    }
  }
  return img;
}

void writePlotPng(const fs::path& file, const Plot& plot) {
  const cv::Mat img = renderPlot(plot);
  bool ok = false;
  try {
    ok = cv::imwrite(file.string(), img);
  } catch (const cv::Exception& e) {
    throw WriteError(file.string(), 0, std::string("cannot write PNG: ") + e.what());
  }
  if (!ok) throw WriteError(file.string(), 0, "cannot write PNG");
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
  Plot plot{"Precision plot", LegendCorner::kAuto, "Location error threshold (px)",
            "Precision", precisionThresholdsPx(), {}};
  addRuns(plot, runs, [](const FrameScores& s) { return precisionAt(s, 20.0); }, precisionCurve);
  return plot;
}

Plot successPlot(const std::vector<ScoredRun>& runs) {
  Plot plot{"Success plot", LegendCorner::kAuto, "Overlap threshold", "Success rate",
            successThresholds(), {}};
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
  writePlotPng(files[0], precision);
  writePlotCsv(files[1], precision);
  writePlotPng(files[2], success);
  writePlotCsv(files[3], success);
  return files;
}

}  // namespace endoservo::evaluation
