#pragma once
// The paper's ASMS alone: the histogram mean-shift's mode with its scale, for targets that
// are neither a tip marker nor the free end of a wire (natural scenes, a ball, a car).
#include "locator.hpp"

namespace endoservo::tracking {

class HistogramLocator : public Locator {
 public:
  HistogramLocator(const TrackerParams& params, MeanShift& search)
      : params_(params), search_(search) {}
  /// Any target: the histogram tells it from its surroundings or nothing does.
  bool init(const ImageView&, const Box&) override { return true; }
  LocatorResult locate(const ImageView& frame, const TargetState& last) override;
  /// Lost below lost_similarity or out of view; low confidence below
  /// low_confidence_similarity or when the forward-backward scale check failed.
  TrackStatus status(const LocatorResult& r, double similarity, bool in_view) const override;
  MeanShift::Search reacquire(const ImageView& frame, const Pose& last, bool restart) override {
    return histogramSearch(search_, scan_, params_, frame, last, restart);
  }

 private:
  TrackerParams params_;
  MeanShift& search_;
  ScanOrder scan_;  ///< the search after a loss
};

}  // namespace endoservo::tracking
