// The paper's ASMS: mode, scale blending with the forward-backward check, status from the
// similarity.
#include "histogram_locator.hpp"

namespace endoservo::tracking {

LocatorResult HistogramLocator::locate(const ImageView& frame, const TargetState& last) {
  LocatorResult r = fromStep(search_.step(frame, last.pose, /*adapt_scale=*/true));
  search_.refine(frame, r.pose);
  return r;
}

TrackStatus HistogramLocator::status(const LocatorResult& r, double similarity,
                                     bool in_view) const {
  if (!r.found || similarity < params_.lost_similarity || !in_view) return TrackStatus::kLost;
  if (similarity < params_.low_confidence_similarity || r.doubtful) {
    return TrackStatus::kLowConfidence;
  }
  return TrackStatus::kTracking;
}

}  // namespace endoservo::tracking
