#pragma once
// The OTB metrics of Wu, Lim and Yang, "Online object tracking: a benchmark" (CVPR 2013), as
// the paper's Fig. 5 (precision plot) and Fig. 6 (success plot) use them:
//   centre location error  = Euclidean distance between the box centres, in pixels;
//   precision(t)           = share of frames whose centre error is <= t px;
//   success(t)             = share of frames whose overlap (IoU, the paper's Eq. 22) is > t;
//   AUC                    = mean of success(t) over t = 0, 0.05, ..., 1 (21 thresholds).
#include <optional>
#include <string>
#include <vector>

#include "endoservo/tracking/types.hpp"

namespace endoservo::evaluation {

/// Distance between the centres of two boxes, in pixels.
double centreErrorPx(const tracking::Box& a, const tracking::Box& b);
/// Intersection over union of two boxes (areas in pixels^2); 0 when they do not overlap or
/// when both are empty.
double intersectionOverUnion(const tracking::Box& a, const tracking::Box& b);

/// Per-frame scores of one tracked sequence against its ground truth.
struct FrameScores {
  std::vector<double> centre_error_px;
  std::vector<double> iou;
  size_t size() const { return iou.size(); }
};

/// Scores `tracked` against `truth` frame by frame. Both must have the same length; throws
/// std::invalid_argument otherwise (a programming error, not bad input).
FrameScores scoreFrames(const std::vector<tracking::Box>& tracked,
                        const std::vector<tracking::Box>& truth);

/// Share of frames with centre error <= threshold_px (0 for an empty sequence).
double precisionAt(const FrameScores& scores, double threshold_px);
/// Share of frames with IoU strictly > threshold (0 for an empty sequence).
double successAt(const FrameScores& scores, double threshold);

/// The OTB precision plot's thresholds: 0, 1, ..., 50 px.
std::vector<double> precisionThresholdsPx();
/// The OTB success plot's thresholds: 0, 0.05, ..., 1 (21 values, computed as i / 20 so 0.5
/// and 1 are exact).
std::vector<double> successThresholds();
std::vector<double> precisionCurve(const FrameScores& scores,
                                   const std::vector<double>& thresholds_px);
std::vector<double> successCurve(const FrameScores& scores, const std::vector<double>& thresholds);
/// Area under the success curve: mean of successCurve() over successThresholds().
double successAuc(const FrameScores& scores);

/// Median of a set of values (mean of the two middle ones for an even count; 0 when empty).
double median(std::vector<double> values);

/// The figures endoservo-track prints for one sequence.
struct Summary {
  double precision_at_5 = 0.0;
  /// Share of frames with centre error <= 1 mm; only when the pixel spacing is known.
  std::optional<double> precision_at_1_mm;
  double precision_at_20 = 0.0;
  double success_at_0_5 = 0.0;
  double auc = 0.0;
  double ms_per_frame = 0.0;  ///< median time of the tracker's update() alone
  size_t frames = 0;          ///< frames scored
};

/// Summary of one run: `update_ms` are the times of the update() calls (the initialising frame
/// has none), their median becomes ms_per_frame. With `pixel_spacing_mm` > 0 (mm per px of the
/// frames), precision_at_1_mm is the precision at 1 / pixel_spacing_mm px.
Summary summarise(const FrameScores& scores, const std::vector<double>& update_ms,
                  double pixel_spacing_mm = 0.0);
/// Mean of each figure over several sequences (frames: the total); precision_at_1_mm only when
/// every sequence has it.
Summary meanSummary(const std::vector<Summary>& summaries);

/// "precision@5=0.975 precision@20=1.000 success@0.5=0.942 auc=0.731 ms_per_frame=0.084", with
/// "precision@1mm=0.950" after precision@5 when the summary has it.
std::string formatSummaryLine(const Summary& summary);

}  // namespace endoservo::evaluation
