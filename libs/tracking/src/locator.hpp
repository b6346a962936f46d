#pragma once
// How the tracker finds its target in each frame: one locator, chosen at init from what the
// init box holds (a tip marker, the free end of a wire, or anything else), each with its own
// status policy. Every locator starts from the histogram mean-shift's mode (mean_shift.hpp).
#include "endoservo/tracking/types.hpp"
#include "mean_shift.hpp"

namespace endoservo::tracking {

/// The tracked target between frames: its pose and its last displacement per frame (px),
/// which predicts where a marker or a tip is after a push.
struct TargetState {
  Pose pose;
  double vx_px = 0.0;
  double vy_px = 0.0;
};

/// Where a locator puts the target in one frame, and what it saw there.
struct LocatorResult {
  Pose pose;               ///< centre inside the image
  bool found = false;      ///< its own search found the target (a mode, the marker, the tip)
  double strength = 1.0;   ///< how marker- or tip-like the fix is, in [0, 1] (1: histogram)
  bool doubtful = false;   ///< scale check failed, marker jumped, or tip walk clamped
  int iterations = 0;      ///< mean-shift iterations
  /// How the fix was found, or why a candidate was refused (a string literal: no allocation).
  const char* why = "";
};

/// The mean-shift's step as a locator's result: its mode, scale check and iterations.
inline LocatorResult fromStep(const MeanShift::Step& st) {
  LocatorResult r;
  r.pose = st.pose;
  r.found = st.found;
  r.doubtful = st.scale_inconsistent;
  r.iterations = st.iterations;
  return r;
}

class Locator {
 public:
  virtual ~Locator() = default;
  /// At init, after the mean-shift's model: whether `box` (its centre inside the image) holds
  /// this locator's kind of target; it keeps what it needs of it.
  virtual bool init(const ImageView& frame, const Box& box) = 0;
  /// One frame from `last`.
  virtual LocatorResult locate(const ImageView& frame, const TargetState& last) = 0;
  /// The status policy: `similarity` is the histogram's at r.pose, `in_view` says enough of
  /// the box is inside the image and the motion does not carry it out.
  virtual TrackStatus status(const LocatorResult& r, double similarity, bool in_view) const = 0;
  /// After a loss, one frame of the search over the whole image (scan_order.hpp), nearest the
  /// last trusted pose first; `restart` on the loss's first frame.
  virtual MeanShift::Search reacquire(const ImageView& frame, const Pose& last, bool restart) = 0;
};

/// The histogram's wide search after a loss: reacquire_starts_per_frame mean-shift starts a
/// frame along `scan`, restarted around `last` on the loss's first frame.
inline MeanShift::Search histogramSearch(MeanShift& search, ScanOrder& scan,
                                         const TrackerParams& params, const ImageView& frame,
                                         const Pose& last, bool restart) {
  if (restart) search.restartScan(scan, last);
  return search.searchScan(frame, last, scan, params.reacquire_starts_per_frame);
}

}  // namespace endoservo::tracking
