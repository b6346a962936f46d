#pragma once
// The free end of a wire without a marker: a histogram (and a mean-shift on it) is blind along
// a uniform wire, where every place on the shaft scores like the tip. The tip is the free end,
// not any end of a line: at init it is the wire pixel in the box farthest, along the wire,
// from where the wire leaves the box (the shaft side); each frame the tracker finds the wire
// around the predicted tip, takes the exit whose direction matches the shaft side of the last
// frame, and the free end farthest along the wire from it, within the motion allowed. Ends on
// the window's border (a crossing wire or lead running on out of view) are never free ends.
//
// Pure functions on an ImageView, reading only the window they are given (clipped to the
// image).
#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking::wire_tip {

/// The box centre for a tip at (x, y) with the wire's local direction (dx, dy) at scale s.
inline void boxCentre(double x, double y, double dx, double dy, double along, double across,
                      double s, double& cx, double& cy) {
  cx = x + s * (along * dx - across * dy);
  cy = y + s * (along * dy + across * dx);
}

struct TipModel {
  bool present = false;
  bool dark = true;              ///< the wire is darker than its surroundings
  double contrast = 0.0;         ///< surroundings minus wire level at init, grey levels
  /// Box centre minus tip at scale 1, px, in the tip's own frame: along the wire towards the
  /// shaft, and across it (so the box turns with the tip).
  double offset_along = 0.0;
  double offset_across = 0.0;
  double exit_dx = 0.0;          ///< unit vector from the tip towards the shaft side at init
  double exit_dy = 0.0;
  double axis_dx = 0.0;          ///< local wire direction at the tip at init, towards the shaft
  double axis_dy = 0.0;
  double length_in_box_px = 0.0; ///< wire length inside the init box, px (along the wire)
  int wire_pixels = 0;           ///< pixels of the wire in the init box
};

/// Looks for a wire that enters `box` from exactly one side and ends inside it.
TipModel detect(const ImageView& frame, const Box& box, double ring_margin);

struct TipFix {
  bool found = false;
  double x = 0.0, y = 0.0;        ///< the free end, px
  double exit_dx = 0.0, exit_dy = 0.0;  ///< towards the shaft side now
  double axis_dx = 0.0, axis_dy = 0.0;  ///< local wire direction at the tip, towards the shaft
  double strength = 0.0;          ///< contrast now over the model's, capped at 1
  bool clamped = false;           ///< the end was beyond the allowed motion: the nearest allowed
};

/// Finds the free end around the predicted tip (px), in a square window of half side
/// `window_half_px`, no farther than `max_jump_px` from the prediction, with the shaft on the
/// side of (shaft_dx, shaft_dy).
TipFix follow(const ImageView& frame, const TipModel& model, double predicted_x,
              double predicted_y, double shaft_dx, double shaft_dy, double window_half_px,
              double max_jump_px);

}  // namespace endoservo::tracking::wire_tip
