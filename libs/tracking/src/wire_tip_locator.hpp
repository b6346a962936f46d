#pragma once
// The free end of a wire without a marker (wire_tip.hpp): every piece of the shaft scores like
// the tip to a histogram, so each frame the locator walks along the wire from the motion's
// prediction to its free end, and keeps the box at the init offset from it, turned with the
// wire. The scale is kept: the wire runs on out of the box, so the target always looks larger
// than its box to the scale estimate.
#include "locator.hpp"
#include "wire_tip.hpp"

namespace endoservo::tracking {

class WireTipLocator : public Locator {
 public:
  WireTipLocator(const TrackerParams& params, MeanShift& search)
      : params_(params), search_(search) {}
  /// Whether a wire enters the box from one side and ends inside it.
  bool init(const ImageView& frame, const Box& box) override;
  LocatorResult locate(const ImageView& frame, const TargetState& last) override;
  /// Lost without a free end or out of view; low confidence when the end was beyond the
  /// allowed motion, faint, or the box's histogram is below low_confidence_similarity.
  TrackStatus status(const LocatorResult& r, double similarity, bool in_view) const override;
  MeanShift::Search reacquire(const ImageView& frame, const Pose& last, bool restart) override {
    return histogramSearch(search_, scan_, params_, frame, last, restart);
  }

 private:
  wire_tip::TipFix follow(const ImageView& frame, Pose& box, double px, double py, double v_px);
  /// The shaft side and the wire's direction at the tip as the init box showed them.
  void startFromModel();

  TrackerParams params_;
  MeanShift& search_;
  ScanOrder scan_;  ///< the search after a loss
  wire_tip::TipModel model_;
  double shaft_dx_ = 0.0, shaft_dy_ = 0.0;  ///< unit vector from the tip towards the shaft side
  double axis_dx_ = 0.0, axis_dy_ = 0.0;    ///< local wire direction at the tip, towards the shaft
};

}  // namespace endoservo::tracking
