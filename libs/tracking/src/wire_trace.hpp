#pragma once
// A walk along a wire's dark ridge: from a point on the wire and a heading, step a few px at a
// time to the darkest of a fan of directions around the heading, until the levels rise above
// the wire's (the wire's free end) or the walk reaches its length or the image's border. The
// fan is narrow, so at a crossing the walk goes on straight along its own wire, never off on
// the crossing lead; a clip beside the wire is never reached, being not joined to it.
//
// It reads only the pixels of the fan at each step (a few dozen), so a walk of several box
// lengths reads about a box area of pixels: the bounded search of the tip after a jump.
#include <array>

#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking::wire_trace {

struct Point {
  double x = 0.0, y = 0.0;
};

/// Steps of one walk at most (each kStepPx long): bounds the pixels a walk reads.
inline constexpr int kMaxSteps = 96;
inline constexpr double kStepPx = 2.0;

struct Trace {
  std::array<Point, kMaxSteps + 1> points{};  ///< the walk's points, [0] the start
  int count = 0;                               ///< points used
  bool free_end = false;   ///< ended where the wire ends inside the image (not at the border or the length)
  Point end;               ///< the last point on the wire
  double dir_x = 0.0, dir_y = 0.0;  ///< the heading at the end (unit)
  double length_px = 0.0;  ///< along the wire, start to end
  int pixels_read = 0;
};

/// Level (0 dark .. 255 bright; mirrored for a bright wire) averaged over the 5-point cross
/// around pixel (x, y), clipped to the image.
double crossLevel(const ImageView& frame, bool dark, int x, int y);

/// Walks from (x, y) heading (dx, dy) (any length, not zero) while the cross level stays at
/// most `threshold` (a gap of one or two steps is crossed: noise at low dose), for at most
/// `max_length_px`.
Trace walk(const ImageView& frame, bool dark, double x, double y, double dx, double dy,
           double threshold, double max_length_px);

/// The distance (px) from (x, y) to the nearest point of the trace.
double distanceTo(const Trace& trace, double x, double y);

}  // namespace endoservo::tracking::wire_trace
