#pragma once
// A wire tip with a radio-opaque marker (marker.hpp): the histogram's mode of a box much
// larger than the marker is pulled along the shaft and the vessel walls, so each frame the
// locator centres on the marker blob instead, from the mode and from the motion's prediction,
// searches wider when the blob there is weak or doubtful (a fast push), and takes the status
// from how marker-like the blob is.
#include "locator.hpp"
#include "marker.hpp"

namespace endoservo::tracking {

class MarkerLocator : public Locator {
 public:
  MarkerLocator(const TrackerParams& params, MeanShift& search)
      : params_(params), search_(search) {}
  /// Whether the box holds a compact blob darker (or brighter) than anything around it.
  bool init(const ImageView& frame, const Box& box) override;
  LocatorResult locate(const ImageView& frame, const TargetState& last) override;
  /// Lost without a blob or out of view; low confidence for a weak blob or a jump.
  TrackStatus status(const LocatorResult& r, double similarity, bool in_view) const override;
  /// The marker in windows of about a box around the last trusted place and the next cells of
  /// the scan over the image: the most marker-like blob of a jump's strength.
  MeanShift::Search reacquire(const ImageView& frame, const Pose& last, bool restart) override;

 private:
  double windowPx(double s) const;
  marker::MarkerFix centre(const ImageView& frame, double s, double x, double y,
                           double radius) const;
  marker::MarkerFix search(const ImageView& frame, double s, double x, double y, double radius,
                           const marker::MarkerFix* exclude = nullptr) const;
  /// Whether `f`, centred from the prediction (px, py), is a strong blob standing alone there.
  bool standaloneAt(const marker::MarkerFix& f, double px, double py, double window_px) const;
  marker::MarkerFix fromModeOrPrediction(const ImageView& frame, const Pose& mode,
                                         const Pose& last, const marker::MarkerFix& predicted,
                                         double px, double py) const;
  marker::MarkerFix heldAtPrediction(const ImageView& frame, double s, double px, double py,
                                     const marker::MarkerFix& fix, const char*& why) const;
  marker::MarkerFix aheadOnWire(const ImageView& frame, double s, const Pose& last, double vx,
                                double vy) const;
  marker::MarkerFix checkForJump(const ImageView& frame, double s, const Pose& last, double px,
                                 double py, const marker::MarkerFix& fix, bool& jumped,
                                 const char*& why) const;

  /// The wire leaving the marker: its direction from the marker (unit) and the level below
  /// which a pixel (5-point mean) is on it.
  struct Shaft {
    bool known = false;
    double dx = 0.0, dy = 0.0;
    double threshold = 0.0;
    /// No wire on the far side: the blob ends its wire, as a tip does (a clip on a lead, or a
    /// lead's crossing, has the lead on both sides).
    bool ends_wire = false;
  };
  Shaft shaftAt(const ImageView& frame, double mx, double my) const;
  void lookForShaft(const ImageView& frame, double mx, double my, double vx, double vy);
  bool onWireFromLastTip(const ImageView& frame, const Pose& last, double x, double y) const;

  TrackerParams params_;
  MeanShift& search_;
  marker::MarkerModel model_;
  Shaft shaft_;  ///< as last seen on a confident frame
  ScanOrder scan_;  ///< the search after a loss
};

}  // namespace endoservo::tracking
