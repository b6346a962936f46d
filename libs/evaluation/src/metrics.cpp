#include "endoservo/evaluation/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace endoservo::evaluation {

namespace {
// OTB's plots: precision up to 50 px in 1 px steps, success in 20 steps of 0.05.
constexpr int kPrecisionMaxThresholdPx = 50;
constexpr int kSuccessSteps = 20;

template <typename Predicate>
double shareOf(const std::vector<double>& values, Predicate pred) {
  if (values.empty()) return 0.0;
  const auto n = std::count_if(values.begin(), values.end(), pred);
  return static_cast<double>(n) / static_cast<double>(values.size());
}
}  // namespace

double centreErrorPx(const tracking::Box& a, const tracking::Box& b) {
  return std::hypot(a.cx - b.cx, a.cy - b.cy);
}

double intersectionOverUnion(const tracking::Box& a, const tracking::Box& b) {
  const double ix = std::min(a.left() + a.width, b.left() + b.width) - std::max(a.left(), b.left());
  const double iy = std::min(a.top() + a.height, b.top() + b.height) - std::max(a.top(), b.top());
  const double intersection = (ix > 0.0 && iy > 0.0) ? ix * iy : 0.0;
  const double uni = a.width * a.height + b.width * b.height - intersection;
  return uni > 0.0 ? intersection / uni : 0.0;
}

FrameScores scoreFrames(const std::vector<tracking::Box>& tracked,
                        const std::vector<tracking::Box>& truth) {
  if (tracked.size() != truth.size()) {
    throw std::invalid_argument("scoreFrames: " + std::to_string(tracked.size()) +
                                " tracked boxes for " + std::to_string(truth.size()) +
                                " ground-truth boxes");
  }
  FrameScores s;
  s.centre_error_px.reserve(truth.size());
  s.iou.reserve(truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    s.centre_error_px.push_back(centreErrorPx(tracked[i], truth[i]));
    s.iou.push_back(intersectionOverUnion(tracked[i], truth[i]));
  }
  return s;
}

double precisionAt(const FrameScores& scores, double threshold_px) {
  return shareOf(scores.centre_error_px, [&](double e) { return e <= threshold_px; });
}

double successAt(const FrameScores& scores, double threshold) {
  return shareOf(scores.iou, [&](double o) { return o > threshold; });
}

std::vector<double> precisionThresholdsPx() {
  std::vector<double> t;
  for (int i = 0; i <= kPrecisionMaxThresholdPx; ++i) t.push_back(i);
  return t;
}

std::vector<double> successThresholds() {
  std::vector<double> t;
  for (int i = 0; i <= kSuccessSteps; ++i) t.push_back(static_cast<double>(i) / kSuccessSteps);
  return t;
}

std::vector<double> precisionCurve(const FrameScores& scores,
                                   const std::vector<double>& thresholds_px) {
  std::vector<double> curve;
  curve.reserve(thresholds_px.size());
  for (double t : thresholds_px) curve.push_back(precisionAt(scores, t));
  return curve;
}

std::vector<double> successCurve(const FrameScores& scores, const std::vector<double>& thresholds) {
  std::vector<double> curve;
  curve.reserve(thresholds.size());
  for (double t : thresholds) curve.push_back(successAt(scores, t));
  return curve;
}

double successAuc(const FrameScores& scores) {
  const auto curve = successCurve(scores, successThresholds());
  double sum = 0.0;
  for (double v : curve) sum += v;
  return sum / static_cast<double>(curve.size());
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + mid);
  return 0.5 * (lower + upper);
}

Summary summarise(const FrameScores& scores, const std::vector<double>& update_ms,
                  double pixel_spacing_mm) {
  Summary s;
  s.precision_at_5 = precisionAt(scores, 5.0);
  if (pixel_spacing_mm > 0.0) s.precision_at_1_mm = precisionAt(scores, 1.0 / pixel_spacing_mm);
  s.precision_at_20 = precisionAt(scores, 20.0);
  s.success_at_0_5 = successAt(scores, 0.5);
  s.auc = successAuc(scores);
  s.ms_per_frame = median(update_ms);
  s.frames = scores.size();
  return s;
}

Summary meanSummary(const std::vector<Summary>& summaries) {
  Summary m;
  if (summaries.empty()) return m;
  bool all_in_mm = true;
  double sum_1_mm = 0.0;
  for (const auto& s : summaries) {
    all_in_mm = all_in_mm && s.precision_at_1_mm.has_value();
    sum_1_mm += s.precision_at_1_mm.value_or(0.0);
    m.precision_at_5 += s.precision_at_5;
    m.precision_at_20 += s.precision_at_20;
    m.success_at_0_5 += s.success_at_0_5;
    m.auc += s.auc;
    m.ms_per_frame += s.ms_per_frame;
    m.frames += s.frames;
  }
  const double n = static_cast<double>(summaries.size());
  m.precision_at_5 /= n;
  m.precision_at_20 /= n;
  m.success_at_0_5 /= n;
  m.auc /= n;
  m.ms_per_frame /= n;
  if (all_in_mm) m.precision_at_1_mm = sum_1_mm / n;
  return m;
}

std::string formatSummaryLine(const Summary& s) {
  char in_mm[32] = "";
  if (s.precision_at_1_mm) std::snprintf(in_mm, sizeof in_mm, " precision@1mm=%.3f", *s.precision_at_1_mm);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "precision@5=%.3f%s precision@20=%.3f success@0.5=%.3f auc=%.3f ms_per_frame=%.4f",
                s.precision_at_5, in_mm, s.precision_at_20, s.success_at_0_5, s.auc, s.ms_per_frame);
  return buf;
}

}  // namespace endoservo::evaluation
